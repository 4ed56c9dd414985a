"""Step 4b, the observer: the gain as the dual Riccati problem, the current estimator's error
dynamics (and the paper's Eq. (15)), both kinds in a trim, and typed errors."""

from __future__ import annotations

import numpy as np
import pytest
import rotortrim
from _helpers import FLAP_PAPER, SETTINGS, arrays, outcome, shapes, square
from hypothesis import given
from hypothesis import strategies as st
from rotortrim.observer import Estimator

FLAP = FLAP_PAPER


def test_current_observer_error_dynamics_exact(rng):
    """For the linear discrete system, the current estimator's error obeys E_k = (A − LCA)E_{k−1}
    exactly; the paper's Eq. (15) leaves out (I − LC)BΔΘ and does not."""
    flap = rotortrim.models.flap(**FLAP)
    J = rotortrim.jacobian(flap, np.zeros(2), np.zeros(3))
    A, B = rotortrim.discrete_model(J, 2)
    C = np.hstack([np.zeros((3, 2)), np.eye(3)])
    L = rotortrim.observer_gain(A, C).L
    Acl = A - L @ C @ A
    assert np.max(np.abs(np.linalg.eigvals(Acl))) < 1
    for kind, exact in (("current", True), ("paper", False)):
        est = Estimator(A, B, C, L, kind)
        z = rng.normal(size=5)
        est.update(C @ z, np.zeros(3))
        e_prev = z - est.z
        worst = 0.0
        for _ in range(10):
            dth_new = rng.normal(size=3) * 0.1
            z = A @ z + B @ dth_new
            est.update(C @ z, dth_new)
            e = z - est.z
            worst = max(worst, np.abs(e - Acl @ e_prev).max())
            e_prev = e
        assert (worst < 1e-12) == exact, (kind, worst)


def test_observer_kinds_both_trim(flap):
    for kind in ("current", "paper"):
        res = rotortrim.trim(flap, measure="trim-errors", observer=kind, max_periods=200)
        assert res.converged, kind
        assert res.observer == kind


def test_observer_gain_is_the_dual_problem(rng):
    n, p = 9, 3
    A = rng.normal(size=(n, n)) * 1.1 / np.sqrt(n)
    C = np.hstack([np.zeros((p, n - p)), np.eye(p)])
    ob = rotortrim.observer_gain(A, C)
    dual = rotortrim.dlqr(A.T, (C @ A).T)
    np.testing.assert_allclose(ob.L, dual.G.T, atol=1e-12)
    err = np.linalg.eigvals(A - ob.L @ C @ A)
    assert np.max(np.abs(err)) < 1
    np.testing.assert_allclose(np.sort_complex(err), np.sort_complex(ob.error_eigenvalues),
                               atol=1e-8)


def test_observer_undetectable_is_typed_error():
    A = np.diag([1.4, 0.5])
    C = np.array([[0.0, 1.0]])
    with pytest.raises(rotortrim.RiccatiError, match="observer"):
        rotortrim.observer_gain(A, C)


@SETTINGS
@given(A=square(), C=arrays(shapes()), Q=st.none() | arrays(shapes()))
def test_observer_gain_on_anything(A, C, Q):
    ob = outcome(rotortrim.observer_gain, A, C, Q)
    if ob is not None:
        assert np.all(np.isfinite(ob.L))
        assert np.max(np.abs(ob.error_eigenvalues)) < 1.0
