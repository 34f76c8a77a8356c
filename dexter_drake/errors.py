"""The package's error root.

Every error dexter_drake raises for bad input or a run that cannot go on (a malformed control law,
scenario, model or command-line value; a batch whose scheduler or workers fail; a detector that
cannot be calibrated) subclasses :class:`DexterDrakeError`, so a caller such as the command line
can catch them all with one clause. Each also keeps its own standard base (``ValueError`` or
``RuntimeError``). Standard library only: importing it loads nothing heavy.
"""

from __future__ import annotations


class DexterDrakeError(Exception):
    """The root of the package's errors: the message is one line naming what is wrong."""
