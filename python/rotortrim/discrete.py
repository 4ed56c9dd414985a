"""The discrete model of the paper's Eq. (11) and the monodromy matrix, from a Jacobian."""

from __future__ import annotations

import numpy as np

from . import _core
from ._validate import any_matrix, positive_int


def discrete_model(J, n_states: int):
    """(A, B) of the paper's Eq. (11): A = [[J_xx + I, 0], [J_Θx, I]], B = [[J_xΘ], [J_ΘΘ]]."""
    J = any_matrix(J, "Jacobian")
    return _core.discrete_model(J, positive_int(n_states, "n_states", minimum=0))


def monodromy(J, n_states: int) -> np.ndarray:
    """Φ = J_xx + I: the monodromy matrix ∂x(τ)/∂x0 of one sampling interval."""
    J = any_matrix(J, "Jacobian")
    return _core.monodromy(J, positive_int(n_states, "n_states"))


def state_model(J, n_states: int):
    """(Φ, Γ) = (J_xx + I, J_xΘ): the sampled state equation Δx_{k+1} = Φ Δx_k + Γ ΔΘ_k, the
    discrete model of a stabilization (the constraint rows of J, if any, left out)."""
    J = any_matrix(J, "Jacobian")
    n = positive_int(n_states, "n_states")
    return monodromy(J, n), np.ascontiguousarray(J[:n, n:])
