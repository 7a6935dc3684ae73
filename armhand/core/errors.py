"""Errors raised for bad input, shared by every armhand package.

Every user-facing check raises :class:`InputError`, whose message names the offending field and what
was expected, so that the command line can print it as one line (``armhand: error: <message>``)
instead of a traceback from deep inside numpy.
"""

from __future__ import annotations

__all__ = ["ArmhandError", "InputError", "SolverError"]


class ArmhandError(Exception):
    """Base class of all errors raised on purpose by armhand."""


class InputError(ArmhandError, ValueError):
    """Bad input: the message names the field and what was expected.

    Args:
        field: name of the offending input (e.g. ``"normals"``, ``"q[3]"``, ``"--robot"``).
        problem: what is wrong and what was expected.
    """

    def __init__(self, field: str, problem: str) -> None:
        self.field = field
        self.problem = problem
        super().__init__(f"{field}: {problem}")


class SolverError(ArmhandError, RuntimeError):
    """A solver could not run at all (as opposed to running and reporting a failure status)."""
