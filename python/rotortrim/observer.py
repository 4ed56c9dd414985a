"""Measurements Y = C Z and the discrete observers that estimate Z from them.

Two estimators, both with error dynamics governed by A − L C A:

``"current"`` (default) — the current estimator

    Z̄_k = A Ẑ_{k−1} + B ΔΘ_{k−1},    Ẑ_k = Z̄_k + L (Y_k − C Z̄_k),

whose error E_k = Z_k − Ẑ_k obeys E_k = (A − LCA) E_{k−1} exactly for the linear discrete model.

``"paper"`` — the paper's Eq. (15), Ẑ_k = (A − LCA) Ẑ_{k−1} + L Y_k, which leaves out the input
term (I − LC) B ΔΘ_{k−1}; offered for comparison.
"""

from __future__ import annotations

import numpy as np

from ._validate import any_matrix
from .errors import DimensionError, InputError

#: The estimators: "current" (the estimate uses the newest measurement) and "paper" (Eq. (15)).
OBSERVERS = ("current", "paper")


def check_observer(kind) -> str:
    """``kind`` if it is one of :data:`OBSERVERS`; an InputError otherwise."""
    if kind not in OBSERVERS:
        raise InputError(f"observer must be 'current' or 'paper', not {kind!r}")
    return kind


def measurement_matrix(measure, z_names: list[str], n_states: int):
    """C for ``measure``: None/"all" → None (everything measured), "trim-errors" → [0 | I],
    a list of component names → the selection rows, or a (p × n_z) matrix."""
    nz = len(z_names)
    if measure is None or (isinstance(measure, str) and measure == "all"):
        return None, "all"
    if isinstance(measure, str) and measure == "trim-errors":
        c = nz - n_states
        if c == 0:
            raise InputError("measure='trim-errors' needs a model with trim constraints")
        return np.hstack([np.zeros((c, n_states)), np.eye(c)]), "trim-errors"
    if isinstance(measure, str):
        measure = [s.strip() for s in measure.split(",") if s.strip()]
    if isinstance(measure, (list, tuple)) and all(isinstance(s, str) for s in measure):
        unknown = [s for s in measure if s not in z_names]
        if unknown or not measure:
            raise InputError(
                f"unknown measured quantity {unknown or measure}; choose from: {', '.join(z_names)}"
            )
        C = np.zeros((len(measure), nz))
        for i, s in enumerate(measure):
            C[i, z_names.index(s)] = 1.0
        return C, ",".join(measure)
    C = any_matrix(measure, "C matrix")
    if C.shape[1] != nz:
        raise DimensionError(
            f"incompatible dimensions of C matrix; expected ({C.shape[0]}, {nz}) but found {C.shape}"
        )
    return C, "matrix"


class Estimator:
    """Ẑ from Y = C Z, one sample at a time."""

    def __init__(self, A, B, C, L, kind: str = "current"):
        check_observer(kind)
        self.A, self.B, self.C, self.L, self.kind = A, B, C, L, kind
        self.z = np.zeros(A.shape[0])
        self.Ac = A - L @ C @ A

    def start(self, z: np.ndarray) -> np.ndarray:
        """Start from a known Z (e.g. the one the Jacobian's base run measured in full)."""
        self.z = np.array(z, dtype=float)
        return self.z

    def retune(self, A, B, L) -> None:
        """New discrete model and gain (after a re-linearization); the estimate is kept."""
        self.A, self.B, self.L = A, B, L
        self.Ac = A - L @ self.C @ A

    def update(self, y: np.ndarray, dtheta_prev: np.ndarray) -> np.ndarray:
        if self.kind == "current":
            zbar = self.A @ self.z + self.B @ dtheta_prev
            self.z = zbar + self.L @ (y - self.C @ zbar)
        else:
            self.z = self.Ac @ self.z + self.L @ y
        return self.z
