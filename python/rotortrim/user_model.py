"""Deprecated home of the user-model constructors: they live in :mod:`rotortrim.model` now."""

from .model import NUMBA_SIGNATURE, check_cfunc, from_numba, from_python

__all__ = ["from_python", "from_numba", "check_cfunc", "NUMBA_SIGNATURE"]
