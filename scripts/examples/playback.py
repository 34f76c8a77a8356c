"""Record a simulation in Drake's Meshcat and save it as one self-contained HTML page.

R2 = φ_rom ◁ φ_kc ◁ φ_obs (Eq. 10) from the start posture, for 3 s.

    python scripts/examples/playback.py [--out playback.html]
"""

import argparse

from pydrake.systems.analysis import Simulator

from dexter_drake.app.playback import Recorder, start_meshcat
from dexter_drake.control.law import R2
from dexter_drake.dexter.control import STANDARD_PRIMITIVES
from dexter_drake.dexter.controlled_station import build_controlled_station

parser = argparse.ArgumentParser()
parser.add_argument("--out", default="playback.html")
parser.add_argument("--duration", type=float, default=3.0)
args = parser.parse_args()

meshcat = start_meshcat()
controlled = build_controlled_station({"R2": R2}, STANDARD_PRIMITIVES, meshcat=meshcat)
context = controlled.create_context()
recorder = Recorder(meshcat, controlled.station.visualizer)
recorder.start()
Simulator(controlled.diagram, context).AdvanceTo(args.duration)
print("wrote", recorder.save(args.out))
