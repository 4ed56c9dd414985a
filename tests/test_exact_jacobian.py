"""The exact Jacobian of the RK4 period map (difference="exact") and the scalable ring model."""

import numpy as np
import pytest
import rotortrim
from rotortrim.errors import InputError
from rotortrim.jacobian import jacobian_full

X0 = np.array([0.025, 0.01, 0.015, 0.009, 0.06, 0.07])
TH = np.array([0.04, -0.026, 0.01])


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


def test_exact_resolves_tiny_hover_multipliers():
    """Hover, γ = 40, 64 steps: the RK4 map's multipliers R(hλ)^N are 0.234 and ~1e-13."""
    gamma, steps, P = 40.0, 64, 1.1025
    m = rotortrim.models.flap(mu=0.0, gamma=gamma)
    f = rotortrim.floquet(m, controls=[0.1, 0, 0], steps_per_period=steps)
    g16, h = gamma / 16, 2 * np.pi / steps
    want = []
    for sg in (1, -1):
        z = (-g16 + sg * np.sqrt(complex(g16**2 - P))) * h
        want.append((1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) ** steps)
    want = sorted(want, key=abs, reverse=True)
    assert abs(want[1]) < 1e-12
    # exact to round-off in Φ (‖Φ‖ ≈ 0.3): ~1e-16 absolute, i.e. the 1e-13 multiplier to 1e-3
    for got, w in zip(f.multipliers, want):
        assert abs(got - w) <= 1e-15 + 1e-12 * abs(w)
    # central differences lose it: their round-off error (here 5e-13) exceeds the multiplier
    fd = rotortrim.floquet(m, controls=[0.1, 0, 0], steps_per_period=steps, difference="central")
    assert abs(fd.multipliers[1] - want[1]) > abs(want[1])


def test_difference_validation_and_user_models():
    m = rotortrim.models.flap()
    assert m._core.has_exact_jacobian
    with pytest.raises(InputError, match="difference must be"):
        rotortrim.jacobian(m, [0, 0], [0, 0, 0], difference="complex-step")
    with pytest.raises(InputError, match="difference must be"):
        rotortrim.trim(m, difference="bogus")


def test_trim_exact_and_central_agree():
    m = rotortrim.models.flap_lag_torsion()
    a = rotortrim.trim(m, difference="exact", tol=1e-9)
    b = rotortrim.trim(m, difference="central", tol=1e-9)
    n = rotortrim.trim(m, method="newton", tol=1e-10)
    assert a.converged and b.converged and n.converged
    assert np.max(np.abs(a.controls - n.controls)) < 1e-7
    assert np.max(np.abs(b.controls - n.controls)) < 1e-7
    assert np.allclose(np.sort(np.abs(a.floquet.multipliers)),
                       np.sort(np.abs(b.floquet.multipliers)), atol=1e-8)


@pytest.mark.parametrize("n", [10, 200])
def test_ring_is_trimmed_by_the_autopilot_with_unit_weights(n):
    m = rotortrim.models.get("ring", n=n)
    assert (m.n_states, m.n_controls, m.n_constraints) == (n, 3, 3)
    r = rotortrim.trim(m)
    assert r.converged and r.iterations < 60
    assert r.floquet.spectral_radius < 0.6
    x, g = rotortrim.period_map(m, r.x0, r.controls)
    assert np.max(np.abs(g - m.targets)) < 1e-6 and np.max(np.abs(x - r.x0)) < 1e-6


def test_ring_rejects_odd_n():
    with pytest.raises(rotortrim.RotortrimError, match="even integer"):
        rotortrim.models.get("ring", n=11)
