"""Discrete Riccati design: :func:`dare`, :func:`dlqr`, :func:`observer_gain`, :func:`place`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core
from ._validate import any_matrix, matrix, weight


def _square(A, what="A matrix"):
    A = any_matrix(A, what)
    n = A.shape[0]
    if A.shape != (n, n):
        raise _dim(what, (n, n), A.shape)
    if n == 0:
        from .errors import DimensionError

        raise DimensionError(f"incompatible dimensions of {what}; expected (n, n) with n ≥ 1 "
                             f"but found {A.shape}")
    return A


def _ab(A, B):
    A = _square(A)
    n = A.shape[0]
    B = any_matrix(B, "B matrix")
    if B.shape[0] != n:
        raise _dim("B matrix", (n, B.shape[1]), B.shape)
    return A, B


def _dim(what, expected, found):
    from .errors import DimensionError

    return DimensionError(
        f"incompatible dimensions of {what}; expected {tuple(expected)} but found {tuple(found)}"
    )


@dataclass
class LQR:
    """A discrete LQR design: ``u = −G z``."""

    G: np.ndarray  # (m, n)
    P: np.ndarray  # (n, n) stabilizing DARE solution
    closed_loop_eigenvalues: np.ndarray  # eig(A − BG)
    residual: float  # ‖Res(P)‖_F / max(1, ‖P‖_F)
    iterations: int

    def __iter__(self):  # G, P, E = dlqr(...)
        return iter((self.G, self.P, self.closed_loop_eigenvalues))


def dare(A, B, Q=None, R=None) -> np.ndarray:
    """Solve the discrete algebraic Riccati equation

        P = AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q

    for its stabilizing solution. B may be rectangular (any m), A singular.

    Parameters
    ----------
    A : (n, n) array
    B : (n, m) array
    Q : (n, n) array, symmetric positive semi-definite; default identity
    R : (m, m) array, symmetric positive definite; default identity

    Returns
    -------
    P : (n, n) array

    Raises
    ------
    DimensionError, InputError
        Wrong shapes, NaN, Q not PSD, R not PD.
    RiccatiError
        (A, B) not stabilizable, or no stabilizing solution.
    """
    return dlqr(A, B, Q, R).P


def dlqr(A, B, Q=None, R=None) -> LQR:
    """The discrete LQR gain G = (R + BᵀPB)⁻¹BᵀPA minimizing Σ zᵀQz + uᵀRu for
    z_{k+1} = A z_k + B u_k, u = −G z (MATLAB's ``dlqr``; the paper's "ndlqr" for any B).

    Returns an :class:`LQR` (unpacks as ``G, P, closed_loop_eigenvalues``)."""
    A, B = _ab(A, B)
    n, m = B.shape
    Q = weight(Q, n, "Q", definite=False)
    R = weight(R, m, "R", definite=True)
    P, G, E, res, it = _core.dare(A, B, Q, R)
    return LQR(G, P, E, res, it)


@dataclass
class ObserverGain:
    L: np.ndarray  # (n, p)
    P: np.ndarray
    error_eigenvalues: np.ndarray  # eig(A − L C A)
    residual: float


def observer_gain(A, C, Q=None, R=None) -> ObserverGain:
    """The observer gain L that makes eig(A − L C A) small: the dual LQR problem on
    (Aᵀ, (CA)ᵀ) with weights Q (n × n) and R (p × p), L = Gᵀ.

    The estimation error of the current estimator obeys E_k = (A − LCA) E_{k−1}.
    Raises :class:`RiccatiError` when (A, CA) is not detectable."""
    A = _square(A)
    n = A.shape[0]
    C = any_matrix(C, "C matrix")
    p = C.shape[0]
    C = matrix(C, (p, n), "C matrix")
    Q = weight(Q, n, "observer Q", definite=False)
    R = weight(R, p, "observer R", definite=True)
    L, P, E, res = _core.observer_gain(A, C, Q, R)
    return ObserverGain(L, P, E, res)


def place(A, B, poles) -> np.ndarray:
    """A gain G with eig(A − BG) = ``poles`` by Ackermann's formula on B·v (v = normalized
    ones). Offered for comparison: unlike the Riccati gain it does not limit the size of G."""
    A, B = _ab(A, B)
    poles = np.asarray(poles, dtype=complex).ravel()
    return _core.place_poles(A, B, poles)
