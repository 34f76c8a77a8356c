"""`dexter-drake diagram`: write the graphviz diagram of a control law (a law string or one of the
named laws R1, R2, R3, cg) into --out and print the paths written."""

from __future__ import annotations

from dexter_drake.app.commands.common import file_stem, output_dir


def run(args) -> None:
    from dexter_drake.app.diagrams import write_law_diagram
    from dexter_drake.control.law.language import LAWS, parse_law

    if args.name is not None:
        file_stem(args.name, "--name")  # nothing is written outside --out
    law = LAWS[args.law] if args.law in LAWS else parse_law(args.law)
    out = output_dir(args.out)
    for path in write_law_diagram(law, out, args.name):
        print(path)
