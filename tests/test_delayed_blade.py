"""Issue 12 case c: the delayed-inflow flap blade of examples/05_delayed_inflow_blade.py (a
user-written simulation with its own RK4 and history buffer) against the harmonic-balance
reference of tools/delayed_blade_harmonic_balance.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _helpers import assert_same_periods, load_script, restored_periods
from rotortrim.blackbox import trim_black_box
from rotortrim.simulator import Simulator, check_simulator

ex = load_script("delayed_inflow_blade", "examples/05_delayed_inflow_blade.py")
hb = load_script("delayed_blade_harmonic_balance", "tools/delayed_blade_harmonic_balance.py")


def test_example_and_reference_share_the_parameters():
    assert ex.DEFAULTS == hb.DEFAULTS
    np.testing.assert_array_equal(ex.TARGETS, hb.TARGETS)


@pytest.mark.parametrize("k_lambda", [0.5, 0.8])
def test_harmonic_balance_orbit_satisfies_the_delay_equation(k_lambda, rng):
    """The Fourier series, summed at random ψ, makes the residual of the DDE vanish (checks the
    assembly of L and of the forcing term by term, with the delay evaluated as β(ψ − τ))."""
    p = {**hb.DEFAULTS, "k_lambda": k_lambda}
    theta = rng.normal(scale=0.1, size=3)
    b = hb.periodic_orbit(theta, k_lambda=k_lambda)
    K = (len(b) - 1) // 2
    k = np.arange(-K, K + 1)
    psi = rng.uniform(0, 2 * math.pi, 7)
    e = np.exp(1j * np.multiply.outer(psi, k))
    beta, dbeta, ddbeta = (e @ b).real, (e @ (1j * k * b)).real, (e @ (-(k**2) * b)).real
    delayed = (np.exp(1j * np.multiply.outer(psi - p["tau"], k)) @ b).real
    g8, mu, s, c = p["gamma"] / 8, p["mu"], np.sin(psi), np.cos(psi)
    th = theta[0] + theta[1] * s + theta[2] * c
    lam = p["lam0"] + k_lambda * delayed
    residual = (ddbeta + g8 * (1 + 4 / 3 * mu * s) * dbeta
                + (p["P"] + g8 * (4 / 3 * mu * c + mu**2 * np.sin(2 * psi))) * beta
                - g8 * (th * (1 + 8 / 3 * mu * s + 2 * mu**2 * s**2) - lam * (4 / 3 + 2 * mu * s)))
    assert np.abs(residual).max() < 1e-13
    # The means by quadrature of the series equal the closed-form ones.
    grid = np.linspace(0, 2 * math.pi, 64, endpoint=False)
    bg, _ = hb.evaluate(b, grid)
    np.testing.assert_allclose([bg.mean(), (2 * bg * np.cos(grid)).mean(), (2 * bg * np.sin(grid)).mean()],
                               hb.constraint_means(b), atol=1e-15)


def test_harmonic_balance_is_converged_in_the_harmonics():
    for k_lambda in (0.5, 0.8):
        np.testing.assert_allclose(hb.trim(harmonics=12, k_lambda=k_lambda),
                                   hb.trim(harmonics=30, k_lambda=k_lambda), atol=1e-15)


def test_stable_blade_flown_with_the_reference_trim_meets_the_constraints():
    """k_λ = 0.5, from rest: after the transient, the time-domain means of the RK4 simulator equal
    the targets and the end-of-period state is the harmonic-balance orbit at ψ = 0."""
    theta = hb.trim(k_lambda=0.5)
    sim = ex.DelayedInflowBlade(0.5)
    for _ in range(120):
        g, y = sim.advance(theta)
    assert np.abs(g - sim.targets).max() < 1e-8
    beta, dbeta = hb.evaluate(hb.periodic_orbit(theta, k_lambda=0.5), 0.0)
    np.testing.assert_allclose(y, [beta, dbeta], atol=1e-8)


@pytest.mark.parametrize("k_lambda", [0.5, 0.8])
def test_one_period_on_the_reference_orbit(k_lambda):
    """Started on the harmonic-balance orbit (history included), one period of the simulator meets
    the targets and returns to the orbit, to the RK4 error, which falls as h⁴ (the Hermite
    interpolation of the delayed midpoint values keeps the scheme fourth order). This is the
    check that works for the unstable k_λ = 0.8 too."""
    theta = hb.trim(k_lambda=k_lambda)
    b = hb.periodic_orbit(theta, k_lambda=k_lambda)
    errors = []
    for n in (32, 64, 256):
        sim = ex.DelayedInflowBlade(k_lambda, n, history=lambda psi: hb.evaluate(b, psi))
        g, y = sim.advance(theta)
        errors.append(max(np.abs(g - sim.targets).max(), np.abs(y - hb.evaluate(b, 0.0)).max()))
    assert errors[-1] < 1e-9
    assert 10 < errors[0] / errors[1] < 24, errors


def test_multipliers_stable_and_unstable():
    """The discretized delay equation's one-period map and the exact characteristic exponent
    (Newton on the Hill-type nonlinear eigenproblem) agree; k_λ = 0.5 is stable, 0.8 not."""
    for k_lambda, stable in ((0.5, True), (0.8, False)):
        rho = ex.discrete_multipliers(k_lambda, 128)
        sigma, residual = hb.characteristic_exponent(np.log(rho[0]) / (2 * math.pi), k_lambda=k_lambda)
        assert residual < 1e-12
        assert abs(np.exp(2 * math.pi * sigma) - rho[0]) < 1e-5
        assert (abs(rho[0]) < 1) == stable, (k_lambda, abs(rho[0]))


def test_unstable_blade_diverges_from_the_orbit_at_the_multiplier_rate():
    """k_λ = 0.8: a small error in the history grows by about |ρ| per period."""
    theta = hb.trim(k_lambda=0.8)
    b = hb.periodic_orbit(theta, k_lambda=0.8)
    sim = ex.DelayedInflowBlade(0.8, 64, history=lambda psi: np.add(hb.evaluate(b, psi), (1e-4, 0.0)))
    dev = []
    for _ in range(60):
        _, y = sim.advance(theta)
        dev.append(abs(y[0] - hb.evaluate(b, 0.0)[0]))
    rho = abs(ex.discrete_multipliers(0.8, 64)[0])
    rate = (max(dev[40:]) / max(dev[:20])) ** (1 / 40)
    assert 1 < rate and abs(rate - rho) < 0.01, (rate, rho)


def test_save_restore_repeats_exactly():
    sim = ex.DelayedInflowBlade(0.8, 64)
    theta = np.array([0.2, -0.1, 0.02])
    sim.advance(theta)
    assert_same_periods(*restored_periods(sim, theta, detour=2 * theta))


def test_interface_attributes_and_bad_input():
    sim = ex.DelayedInflowBlade(outputs=["beta"])
    assert isinstance(sim, Simulator) and check_simulator(sim) is sim
    assert sim.period == 2 * math.pi and len(sim.control_names) == 3
    assert len(sim.constraint_names) == len(sim.targets) == 3 and sim.output_names == ["beta"]
    g, y = sim.advance([0.1, 0.0, 0.0])
    assert g.shape == (3,) and y.shape == (1,)
    with pytest.raises(ValueError, match="steps_per_period"):
        ex.DelayedInflowBlade(steps_per_period=30)
    with pytest.raises(ValueError, match="unknown output"):
        ex.DelayedInflowBlade(outputs=["zeta"])
    with pytest.raises(ValueError, match="unknown parameter"):
        ex.DelayedInflowBlade(Gamma=5.0)


@pytest.mark.parametrize("k_lambda", [0.5, 0.8])
def test_black_box_trim_matches_harmonic_balance(k_lambda):
    """The library's trim through the Simulator interface alone (issue 12 case c) gives the
    harmonic-balance controls within 1e-6 rad, and the multipliers it identifies are the
    dominant ones of the discretized delay equation. (The trim's ``tol`` bounds the trim errors,
    rad of β; the controls' error is a few times that, so 1e-6 rad on Θ needs tol below 1e-6.)"""
    res = trim_black_box(ex.DelayedInflowBlade(k_lambda), tol=1e-8)
    assert res.converged
    np.testing.assert_allclose(res.controls, hb.trim(k_lambda=k_lambda), atol=1e-6)
    found = res.identification.multipliers
    for rho in ex.discrete_multipliers(k_lambda, 256)[:2]:
        assert np.abs(found - rho).min() < 1e-3, (rho, found)
