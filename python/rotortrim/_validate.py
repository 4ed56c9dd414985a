"""Validation at the Python edge: shapes, dtypes, finiteness, definiteness."""

from __future__ import annotations

import math

import numpy as np

from .errors import DimensionError, InputError


def as_float(value, what: str) -> np.ndarray:
    """``value`` as a float array; strings, complex numbers and ragged lists are rejected
    (NumPy would parse the strings and drop the imaginary parts)."""
    if isinstance(value, (str, bytes)):
        raise InputError(f"{what} must be numeric; found the string {value!r}")
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{what} must be numeric: {exc}") from None
    if arr.dtype.kind == "c":
        raise InputError(f"{what} must be real; found complex values")
    if arr.dtype.kind not in "biufO":
        raise InputError(f"{what} must be numeric; found dtype {arr.dtype}")
    try:
        return arr.astype(float, copy=False)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{what} must be numeric: {exc}") from None


def vector(value, n: int, what: str) -> np.ndarray:
    """A finite float vector of length ``n``."""
    arr = as_float(value, what)
    if arr.ndim == 0 and n == 1:
        arr = arr.reshape(1)
    if arr.shape != (n,):
        raise DimensionError(
            f"incompatible dimensions of {what}; expected ({n},) but found {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise InputError(f"invalid value for {what}: contains NaN or infinity")
    return np.ascontiguousarray(arr)


def matrix(value, shape: tuple[int, int], what: str) -> np.ndarray:
    """A finite float matrix of the given shape."""
    arr = as_float(value, what)
    if arr.shape != tuple(shape):
        raise DimensionError(
            f"incompatible dimensions of {what}; expected {tuple(shape)} but found {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise InputError(f"invalid value for {what}: contains NaN or infinity")
    return np.ascontiguousarray(arr)


def any_matrix(value, what: str) -> np.ndarray:
    """A finite 2-D float matrix of any shape."""
    arr = as_float(value, what)
    if arr.ndim != 2:
        raise DimensionError(f"{what} must be 2-D; found shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"invalid value for {what}: contains NaN or infinity")
    return np.ascontiguousarray(arr)


def weight(value, n: int, what: str, *, definite: bool) -> np.ndarray:
    """A symmetric weight matrix (n × n): positive definite if ``definite`` else semi-definite.

    ``None`` gives the identity; a scalar or a vector gives a (diagonal) multiple of it.
    """
    if value is None:
        return np.eye(n)
    if _diagonal_weight_ok(value, n, definite):
        return value
    arr = as_float(value, f"{what} matrix")
    if arr.ndim == 0:
        arr = float(arr) * np.eye(n)
    elif arr.ndim == 1 and arr.shape == (n,):
        arr = np.diag(arr)
    arr = matrix(arr, (n, n), f"{what} matrix")
    if n == 0:
        return arr
    scale = max(1.0, float(np.abs(arr).max()))
    # the same test as np.allclose(arr, arr.T, rtol=1e-10, atol=1e-12·scale), without its cost
    if np.any(np.abs(arr - arr.T) > 1e-12 * scale + 1e-10 * np.abs(arr.T)):
        raise InputError(f"invalid value for {what} matrix: it is not symmetric")
    diag = np.diagonal(arr)
    # a diagonal weight (the usual case) has its eigenvalues on the diagonal
    eig = diag if np.count_nonzero(arr) == np.count_nonzero(diag) else np.linalg.eigvalsh(arr)
    # definiteness relative to the matrix's own size (a weight of any units; the core's Cholesky
    # test has no absolute floor either)
    if definite and eig.min() <= 1e-14 * float(np.abs(arr).max()):
        raise InputError(
            f"invalid value for {what} matrix: it is not positive definite "
            f"(smallest eigenvalue {eig.min():.3e})"
        )
    if not definite and eig.min() < -1e-10 * scale:
        raise InputError(
            f"invalid value for {what} matrix: it is not positive semi-definite "
            f"(smallest eigenvalue {eig.min():.3e})"
        )
    return arr


#: The largest count (steps, periods, threads, …) rotortrim takes: the core counts in 64 bits,
#: and more than 2³¹ steps or periods would run for days.
MAX_COUNT = 2**31 - 1


def _diagonal_weight_ok(value, n: int, definite: bool) -> bool:
    """Whether ``value`` is a C-contiguous float64 (n × n) *diagonal* array that :func:`weight`
    accepts: the common case, decided in ~2 µs (the full checks take ~14 µs, a DARE at n = 4 less
    than 10 µs). ``False`` sends it through the full checks, which also word any error."""
    if not (type(value) is np.ndarray and value.dtype == _F64 and value.shape == (n, n) and n > 0
            and value.flags.c_contiguous):
        return False
    diag = value.diagonal().tolist()
    # diagonal: as many non-zeros as on the diagonal (NaN counts as non-zero)
    if np.count_nonzero(value) != n - diag.count(0.0):
        return False
    if not math.isfinite(sum(diag)):  # NaN or ±inf on the diagonal (or an overflow: full checks)
        return False
    lo, hi = min(diag), max(diag)
    # a diagonal matrix is symmetric and its eigenvalues are its diagonal; scale as in weight
    scale = max(1.0, -lo, hi)
    return lo > 1e-14 * scale if definite else lo >= -1e-10 * scale


_F64 = np.dtype(np.float64)


def positive_int(value, what: str, *, minimum: int = 1) -> int:
    """An integer with ``minimum`` ≤ value ≤ :data:`MAX_COUNT`."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{what} must be an integer; found {value!r}")
    if value < minimum:
        raise InputError(f"{what} must be at least {minimum}; found {value}")
    if value > MAX_COUNT:
        raise InputError(f"{what} = {value} is too large (at most {MAX_COUNT})")
    return int(value)


def positive_float(value, what: str) -> float:
    """A finite float > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a number; found {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise InputError(f"{what} must be finite and positive; found {value!r}")
    return v
