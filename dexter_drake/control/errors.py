"""The control library's errors: every one a `DexterDrakeError` and a `ValueError`.

A primitive, limit, composer or law refuses bad input (an unknown joint, a frame no commanded
joint moves, a gain that is not positive, weights of the wrong length) with a `ControlError`
whose message is one line naming the problem, so a caller can catch the library's errors with
one clause (``except DexterDrakeError``) and code written against ``ValueError`` still works.
`LawError` (the law language and registry) is one of them.
"""

from __future__ import annotations

from dexter_drake.errors import DexterDrakeError


class ControlError(DexterDrakeError, ValueError):
    """Bad input to the control library: the message is one line naming what is wrong."""
