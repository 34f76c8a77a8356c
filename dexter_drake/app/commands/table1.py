"""`dexter-drake table1`: Table I, pixels per period measured on rendered images vs f*T/Z vs the
paper, and the MoL per depth."""

from __future__ import annotations

import json


def run(args) -> None:
    from dexter_drake.app.report import print_table1
    from dexter_drake.experiments.table1 import table1

    report = table1()
    if args.json:
        print(json.dumps(report, indent=2))
        return
    print_table1(report)
