"""The exceptions of rotortrim: one base class, each also a builtin exception.

=========================  ==========================================  ===========================
class                      raised when                                 also a
=========================  ==========================================  ===========================
``RotortrimError``         base of all below                           ``Exception``
``InputError``             a value is NaN, infinite or out of range    ``ValueError``
``DimensionError``         an array has the wrong shape                ``ValueError``
``ParameterError``         an unknown model or parameter name          ``ValueError``
``LinearAlgebraError``     a singular matrix, an eigen-solver failure  ``numpy.linalg.LinAlgError``
``RiccatiError``           no stabilizing DARE solution                ``numpy.linalg.LinAlgError``
``SimulationDiverged``     a state became non-finite or left its bound ``FloatingPointError``
``TrimNotConverged``       a trim ran out of periods (when asked)      ``RuntimeError``
``StabilizationFailed``    a black-box loop's outputs keep growing     ``RuntimeError``
=========================  ==========================================  ===========================
"""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np


class RotortrimError(Exception):
    """Base class of every error rotortrim raises on purpose."""


class InputError(RotortrimError, ValueError):
    """A value that is not finite, or outside its allowed range."""


class DimensionError(InputError):
    """An array of the wrong shape; the message names the expected and the found shape."""


class ParameterError(InputError):
    """An unknown model name or parameter name; the message lists the valid ones."""


class LinearAlgebraError(RotortrimError, np.linalg.LinAlgError):
    """A linear-algebra kernel failed (singular matrix, eigen-solver did not converge)."""


class RiccatiError(LinearAlgebraError):
    """The Riccati equation has no stabilizing solution: (A, B) not stabilizable, (A, CA) not
    detectable, or the iteration failed."""


class SimulationDiverged(RotortrimError, FloatingPointError):
    """The simulation produced a non-finite state or one beyond the model's bound.

    When raised by a trim or a stabilization, ``.result`` holds the history up to the period
    that diverged (nothing computed is lost)."""

    def __init__(self, message: str, result=None):
        super().__init__(message)
        self.result = result


class StabilizationFailed(RotortrimError, RuntimeError):
    """A stabilization from outputs could not hold the system: its measured increments keep
    growing after the re-identifications (a growing mode the controls do not reach, or one the
    realization misses); ``.result`` holds the history."""

    def __init__(self, message: str, result=None):
        super().__init__(message)
        self.result = result


class TrimNotConverged(RotortrimError, RuntimeError):
    """A trim did not meet its tolerance within ``max_periods``; ``.result`` holds its history."""

    def __init__(self, message: str, result=None):
        super().__init__(message)
        self.result = result


class OutputError(RotortrimError, OSError):
    """A result could not be written or an input file read (missing or read-only folder, full
    disk, missing file); the message names the path and the cause."""


#: The exit codes of the ``rotortrim`` command line.
EXIT_OK = 0
EXIT_NOT_CONVERGED = 1  # a trim did not converge; some cases of a sweep failed
EXIT_BAD_INPUT = 2  # an unknown model or parameter, NaN, a malformed option
EXIT_DIVERGED = 3  # the simulation blew up (the history up to it is written)
EXIT_FILE = 4  # a file could not be read or written
EXIT_INTERRUPTED = 130


@contextmanager
def noting(note: str):
    """Add ``note`` (e.g. the period of a trim) to any exception passing through."""
    try:
        yield
    except Exception as exc:
        if hasattr(exc, "add_note"):  # Python ≥ 3.11
            exc.add_note(note)
        raise


__all__ = [
    "RotortrimError",
    "InputError",
    "DimensionError",
    "ParameterError",
    "LinearAlgebraError",
    "RiccatiError",
    "SimulationDiverged",
    "TrimNotConverged",
    "StabilizationFailed",
]
