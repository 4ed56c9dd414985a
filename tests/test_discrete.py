"""Step 3, the discrete model: Eq. (11), Z_{n+1} = A Z_n + B ΔΘ_n with the monodromy in A,
against the nonlinear simulation and on any Jacobian."""

from __future__ import annotations

import numpy as np
import rotortrim
from _helpers import SETTINGS, arrays, outcome, shapes
from hypothesis import given
from hypothesis import strategies as st


def test_discrete_model_predicts_the_period_map(flap):
    """Z_{n+1} = A Z_n + B ΔΘ_n (Eq. 11) predicts the nonlinear simulation's next Z."""
    x0, th0 = np.array([0.01, -0.02]), np.array([0.12, -0.05, 0.01])
    J = rotortrim.jacobian(flap, x0, th0)
    A, B = rotortrim.discrete_model(J, 2)
    d = flap.targets
    np.testing.assert_allclose(A[:2, :2], J[:2, :2] + np.eye(2))  # the monodromy, not J_xx
    np.testing.assert_array_equal(A[2:, 2:], np.eye(3))
    np.testing.assert_array_equal(A[:2, 2:], 0)
    x1, g1 = rotortrim.period_map(flap, x0, th0)
    Z1 = np.concatenate([x1 - x0, g1 - d])
    for scale in (1e-2, 1e-3):
        dth = scale * np.array([1.0, -0.5, 0.3])
        x2, g2 = rotortrim.period_map(flap, x1, th0 + dth)
        Z2 = np.concatenate([x2 - x1, g2 - d])
        np.testing.assert_allclose(A @ Z1 + B @ dth, Z2, atol=1e-9)


@SETTINGS
@given(J=arrays(shapes()), n=st.integers(0, 6))
def test_discrete_model_on_anything(J, n):
    out = outcome(rotortrim.discrete_model, J, n)
    if out is not None:
        A, B = out
        assert A.shape[0] == A.shape[1] == J.shape[0] and B.shape == (J.shape[0], J.shape[1] - n)
