"""Regenerate diagrams/: the Graphviz diagrams of R1, R2, R3 and φ_cg (paper Eqs. 9–12).

    python scripts/generate_diagrams.py [--out diagrams]

tests/test_diagrams.py checks that the committed .dot files are what this writes.
"""

import argparse
from pathlib import Path

from dexter_drake.app.diagrams import paper_laws, write_law_diagram

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "diagrams"))
args = parser.parse_args()
Path(args.out).mkdir(parents=True, exist_ok=True)
for name, law in paper_laws().items():
    for path in write_law_diagram(law, Path(args.out), stem=name):
        print(f"{name:3s} {law}  ->  {path}")
