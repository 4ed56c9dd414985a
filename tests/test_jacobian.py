"""Step 2, the Jacobian of the period map: finite differences (central, forward) and the exact
RK4 tangent, their agreement, the parallel and serial paths, and the `difference` rule."""

from __future__ import annotations

import numpy as np
import pytest
import rotortrim
from _helpers import SETTINGS, any_float, arrays, outcome, shapes
from hypothesis import given
from hypothesis import strategies as st
from rotortrim.errors import InputError
from rotortrim.jacobian import jacobian_full

FLAP = rotortrim.models.flap()
X0 = np.array([0.025, 0.01, 0.015, 0.009, 0.06, 0.07])
TH = np.array([0.04, -0.026, 0.01])


def test_jacobian_parallel_serial_threads_agree(flap):
    x0, th = np.array([0.02, 0.01]), np.array([0.1, -0.01, 0.02])
    J = rotortrim.jacobian(flap, x0, th)
    assert J.shape == (5, 5)
    np.testing.assert_array_equal(J, rotortrim.jacobian(flap, x0, th, parallel=False))
    np.testing.assert_array_equal(J, rotortrim.jacobian(flap, x0, th, threads=1))
    Jf = rotortrim.jacobian(flap, x0, th, difference="forward")
    assert np.abs(J - Jf).max() < 1e-6


def test_jacobian_matches_secant_of_period_map(flap):
    """Columns of J against a wide secant of the (linear) map: flap is affine in x0 and Θ."""
    x0, th = np.array([0.02, 0.01]), np.array([0.1, -0.01, 0.02])
    J = rotortrim.jacobian(flap, x0, th)
    v = np.concatenate([x0, th])
    d = flap.targets
    for j in range(5):
        dv = np.zeros(5)
        dv[j] = 0.1
        xa, ga = rotortrim.period_map(flap, (v + dv)[:2], (v + dv)[2:])
        xb, gb = rotortrim.period_map(flap, v[:2], v[2:])
        Fa = np.concatenate([xa - (v + dv)[:2], ga - d])
        Fb = np.concatenate([xb - v[:2], gb - d])
        np.testing.assert_allclose(J[:, j], (Fa - Fb) / 0.1, atol=1e-8)


@pytest.mark.parametrize("constraints", ["coning", "thrust"])
def test_exact_agrees_with_central_differences(constraints):
    m = rotortrim.models.flap_lag_torsion(constraints=constraints)
    ex = rotortrim.jacobian(m, X0, TH, difference="exact")
    ce = rotortrim.jacobian(m, X0, TH, difference="central")
    assert np.max(np.abs(ex - ce)) < 1e-8


def test_exact_is_the_derivative_of_the_affine_discrete_map():
    """flap's RK4 map is affine in [x0; Θ]: a unit-step difference is exact up to round-off."""
    m = rotortrim.models.flap(mu=0.35)
    x0, th = np.array([0.01, -0.02]), np.array([0.1, 0.01, -0.02])
    J = rotortrim.jacobian(m, x0, th, difference="exact")
    F0 = jacobian_full(m, x0, th, difference="exact").F
    for j in range(5):
        v = np.concatenate([x0, th])
        v[j] += 1.0
        Fj = jacobian_full(m, v[:2], v[2:], difference="exact").F
        assert np.max(np.abs((Fj - F0) - J[:, j])) < 1e-13


def test_difference_validation_and_user_models():
    m = rotortrim.models.flap()
    assert m._core.has_exact_jacobian
    with pytest.raises(InputError, match="difference must be"):
        rotortrim.jacobian(m, [0, 0], [0, 0, 0], difference="complex-step")
    with pytest.raises(InputError, match="difference must be"):
        rotortrim.trim(m, difference="bogus")


@SETTINGS
@given(x0=arrays(shapes(1, 3)), controls=arrays(shapes(1, 4)),
       difference=st.sampled_from(["central", "forward", "sideways"]),
       rel_step=st.none() | any_float, parallel=st.booleans())
def test_jacobian_on_anything(x0, controls, difference, rel_step, parallel):
    J = outcome(rotortrim.jacobian, FLAP, x0, controls, difference=difference,
                rel_step=rel_step, parallel=parallel, steps_per_period=32)
    if J is not None:
        assert J.shape == (5, 5) and np.all(np.isfinite(J))
