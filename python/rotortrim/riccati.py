"""Discrete Riccati design: :func:`dare`, :func:`dlqr`, :func:`observer_gain`, :func:`place`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core
from ._validate import any_matrix, matrix, weight
from .errors import DimensionError, InputError, RiccatiError


def _square(A, what="A matrix"):
    A = any_matrix(A, what)
    n = A.shape[0]
    if A.shape != (n, n):
        raise _dim(what, (n, n), A.shape)
    if n == 0:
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
    return DimensionError(
        f"incompatible dimensions of {what}; expected {tuple(expected)} but found {tuple(found)}"
    )


def _state_space(A, B, Q, R):
    """``dlqr(sys, Q, R)`` as python-control has it: a state-space object (python-control's
    ``StateSpace``, SciPy's ``signal.StateSpace``/``dlti``) in place of (A, B) shifts the
    weights left. Arrays pass through."""
    if hasattr(A, "A") and hasattr(A, "B") and not isinstance(A, np.ndarray):
        return np.asarray(A.A, dtype=float), np.asarray(A.B, dtype=float), B, Q
    return A, B, Q, R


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


def dare(A, B=None, Q=None, R=None) -> np.ndarray:
    """Solve the discrete algebraic Riccati equation

        P = AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q

    for its stabilizing solution. B may be rectangular (any m), A singular.

    Parameters
    ----------
    A : (n, n) array, or a state-space object
        A python-control ``StateSpace`` or SciPy ``signal.StateSpace`` gives A and B; the
        weights then follow it: ``dare(sys, Q, R)``.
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


def dlqr(A, B=None, Q=None, R=None) -> LQR:
    """The discrete LQR gain G = (R + BᵀPB)⁻¹BᵀPA minimizing Σ zᵀQz + uᵀRu for
    z_{k+1} = A z_k + B u_k, u = −G z (MATLAB's ``dlqr``; the paper's "ndlqr" for any B).

    Returns an :class:`LQR` (unpacks as ``G, P, closed_loop_eigenvalues``). Like
    python-control's, it also takes a state-space object: ``dlqr(sys, Q, R)``."""
    A, B, Q, R = _state_space(A, B, Q, R)
    if B is None:
        raise DimensionError("dlqr needs B (or a state-space object in place of A and B)")
    if _plain(A) and _plain(B) and A.shape[0] == A.shape[1] == B.shape[0] > 0 and B.shape[1] > 0:
        # float64 arrays of the right shapes: the finiteness of A and B is left to the core, which
        # checks every entry; on an error the full checks run first, so that it is worded (and
        # chosen) as before
        n, m = B.shape
        try:
            P, G, E, res, it = _core.dare(A, B, weight(Q, n, "Q", definite=False),
                                          weight(R, m, "R", definite=True))
        except InputError:  # as the full checks would have worded it: A and B first
            _ab(A, B)
            raise
        return LQR(G, P, E, res, it)
    A, B = _ab(A, B)
    n, m = B.shape
    Q = weight(Q, n, "Q", definite=False)
    R = weight(R, m, "R", definite=True)
    P, G, E, res, it = _core.dare(A, B, Q, R)
    return LQR(G, P, E, res, it)


def _plain(X) -> bool:
    """A 2-D float64 ndarray (no subclass): what the core takes as it is."""
    return type(X) is np.ndarray and X.dtype == np.float64 and X.ndim == 2


@dataclass
class ObserverGain:
    L: np.ndarray  # (n, p)
    P: np.ndarray
    error_eigenvalues: np.ndarray  # eig(A − L C A)
    residual: float


def observer_gain(A, C, Q=None, R=None, *, names=None) -> ObserverGain:
    """The observer gain L that makes eig(A − L C A) small: the dual LQR problem on
    (Aᵀ, (CA)ᵀ) with weights Q (n × n) and R (p × p), L = Gᵀ.

    The estimation error of the current estimator obeys E_k = (A − LCA) E_{k−1}.
    Raises :class:`RiccatiError` when (A, CA) is not detectable, naming the modes that the
    measured quantities cannot see (``names``: the components of the state, for the message)."""
    try:
        if _plain(A) and _plain(C) and A.shape[0] == A.shape[1] == C.shape[1] > 0 and C.shape[0] > 0:
            # as in dlqr: the core checks the entries; on an error the full checks word it
            n, p = C.shape[1], C.shape[0]
            try:
                L, P, E, res = _core.observer_gain(A, C, weight(Q, n, "observer Q", definite=False),
                                                   weight(R, p, "observer R", definite=True))
            except InputError:
                _square(A)
                matrix(any_matrix(C, "C matrix"), (p, n), "C matrix")
                raise
        else:
            A = _square(A)
            n = A.shape[0]
            C = any_matrix(C, "C matrix")
            p = C.shape[0]
            C = matrix(C, (p, n), "C matrix")
            Q = weight(Q, n, "observer Q", definite=False)
            R = weight(R, p, "observer R", definite=True)
            L, P, E, res = _core.observer_gain(A, C, Q, R)
    except RiccatiError as exc:
        blind = unseen_modes(A, C)
        if not blind:
            raise
        raise RiccatiError(_unseen_message(blind, names)) from exc
    return ObserverGain(L, P, E, res)


def unseen_modes(A, C, *, tol: float = 1e-8):
    """The modes of A that do not decay (|λ| ≥ 1 − tol) and that C A cannot see (the PBH test of
    detectability on (A, CA)): [(λ, eigenvector)], largest |λ| first."""
    lam, V = np.linalg.eig(A)
    CA = C @ A
    CA = CA / max(float(np.abs(CA).max(initial=0.0)), 1e-300)  # the ratio below is scale-free;
    # unscaled, the squares of an extreme CA (entries near 1e154) overflow
    out = []
    for k in np.argsort(-np.abs(lam)):
        v = V[:, k] / np.linalg.norm(V[:, k])
        seen = np.linalg.norm(CA @ v) / max(np.linalg.norm(CA, 2), 1e-300)
        if abs(lam[k]) >= 1 - tol and seen < 1e-8:
            out.append((complex(lam[k]), v))
    return out


def _unseen_message(blind, names) -> str:
    parts = []
    for lam, v in blind[:4]:
        order = np.argsort(-np.abs(v))[:3]
        where = ", ".join(
            (names[i] if names is not None and i < len(names) else f"z[{i}]") for i in order
            if abs(v[i]) > 1e-3)
        parts.append(f"λ = {lam.real:.6g}{lam.imag:+.6g}i (|λ| = {abs(lam):.6g}; it moves "
                     f"{where})")
    more = f" and {len(blind) - 4} more" if len(blind) > 4 else ""
    return ("the observer cannot be designed: the measured quantities do not see the mode(s) "
            + "; ".join(parts) + more + ", which do not decay ((A, CA) is not detectable); "
            "measure a quantity that these modes move")


def place(A, B, poles) -> np.ndarray:
    """A gain G with eig(A − BG) = ``poles`` by Ackermann's formula on B·v (v = normalized
    ones). Offered for comparison: unlike the Riccati gain it does not limit the size of G."""
    A, B = _ab(A, B)
    poles = np.asarray(poles, dtype=complex).ravel()
    return _core.place_poles(A, B, poles)
