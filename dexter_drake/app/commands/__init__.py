"""The ``dexter-drake`` commands, one module per command.

Each module's ``run(args)`` takes the parsed arguments (``app.cli.build_parser``), loads what the
command needs, runs it and prints the result; it returns the exit code, or None for 0. A module
imports Drake, numba, matplotlib and the station only inside ``run``, so that parsing, ``--help``
and the commands that do not use them start without loading them.
"""

__all__ = ["common", "diagram", "fig10", "fig2", "fig4", "fig5", "fig6", "fusion", "hold", "inspect",
           "reach", "read", "sweep", "table1"]
