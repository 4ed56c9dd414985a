"""Floquet analysis: the monodromy's multipliers against the flap's hover closed form and
Liouville's formula (built-in and user models), the exact tangent on tiny multipliers, and
floquet_of_monodromy on any matrix."""

from __future__ import annotations

import math

import numpy as np
import pytest
import rotortrim
from _helpers import C_M, SETTINGS, arrays, mathieu, mixed_float, outcome, shapes
from hypothesis import given
from rotortrim import Model


@pytest.mark.parametrize("steps", [256, 512])
def test_flap_hover_closed_form(steps):
    m = rotortrim.models.flap(mu=0.0)
    g, P = 5.0, 1.05**2
    lam = -g / 16 + 1j * np.sqrt(P - (g / 16) ** 2)
    assert abs(lam - (-0.3125 + 1.00242j)) < 1e-5
    fl = rotortrim.floquet(m, steps_per_period=steps)
    expected = np.exp(2 * np.pi * np.array([lam, lam.conjugate()]))
    np.testing.assert_allclose(np.sort_complex(fl.multipliers), np.sort_complex(expected),
                               rtol=2e-7)
    np.testing.assert_allclose(fl.damping, g / 16, rtol=1e-6)
    # the principal frequency differs from √(P − (γ/16)²) by a whole multiple of 2π/T = 1/rev
    k = (np.abs(lam.imag) - np.abs(fl.frequencies)) / fl.frequency_ambiguity
    np.testing.assert_allclose(k, np.round(k), atol=1e-6)


@pytest.mark.parametrize("mu", [0.0, 0.2, 0.4, 0.7, 1.0])
def test_flap_liouville(mu):
    """det Φ = exp(∮ tr ∂f/∂x dψ) = exp(−2πγ/8) for every μ (the sinψ term integrates to 0), to
    the integrator's accuracy: the error falls as h⁴."""
    exact = np.exp(-2 * np.pi * 5 / 8)
    errs = []
    for steps in (128, 256):
        fl = rotortrim.floquet(rotortrim.models.flap(mu=mu), steps_per_period=steps)
        np.testing.assert_allclose(np.prod(fl.multipliers).real, np.linalg.det(fl.monodromy),
                                   rtol=1e-10)
        errs.append(abs(np.linalg.det(fl.monodromy) / exact - 1))
    assert errs[1] < 1e-7
    assert errs[0] / errs[1] > 12  # fourth order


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


def test_floquet_of_user_model_obeys_liouville():
    m = Model.from_python(mathieu, n_states=2, n_controls=1, period=math.pi,
                          steps_per_period=400)
    fl = rotortrim.floquet(m)
    # det Φ = exp(∫ tr A dt) = exp(−c T).
    assert abs(np.prod(fl.multipliers).real - math.exp(-C_M * math.pi)) < 1e-8
    assert fl.spectral_radius > 1.05  # inside the first tongue: unstable


@SETTINGS
@given(phi=arrays(shapes()), interval=mixed_float)
def test_floquet_of_monodromy_on_anything(phi, interval):
    fl = outcome(rotortrim.floquet_of_monodromy, phi, interval)
    if fl is not None:
        assert fl.multipliers.shape == (phi.shape[0],)
        assert np.all(np.isfinite(fl.multipliers))
