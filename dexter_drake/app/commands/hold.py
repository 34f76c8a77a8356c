"""`dexter-drake hold`: build Dexter from a scenario, hold its posture for --duration s simulated,
print the model and each arm's flange drift (mm) and kappa_m."""

from __future__ import annotations

import json

from dexter_drake.app.commands.common import positive


def run(args) -> None:
    from dexter_drake.app.report import print_hold
    from dexter_drake.dexter.scenario import Scenario, load_scenario
    from dexter_drake.experiments.hold import hold_posture

    positive(args, "duration")
    scenario = load_scenario(args.scenario) if args.scenario else Scenario()
    report = hold_posture(scenario, duration=args.duration)
    if args.json:
        print(json.dumps(report.to_dict(), indent=2))
        return
    print_hold(report)
