"""The engine end to end on the `flap` model: the discrete model, the observers, Floquet closed
forms, the auto-pilot against Newton shooting, stabilization, and the result formats."""

import json

import numpy as np
import pytest
import rotortrim
from rotortrim.observer import Estimator

FLAP = dict(lam=0.03, beta0_target=0.05)


@pytest.fixture(scope="module")
def flap():
    return rotortrim.models.flap(**FLAP)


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


@pytest.mark.parametrize("measure", ["all", "trim-errors"])
def test_autopilot_trims_from_zero_like_the_paper(flap, measure):
    res = rotortrim.trim(flap, measure=measure, tol=1e-8, max_periods=200)
    assert res.converged
    assert res.periods_to(1e-3) <= 25  # "about 20 periods" with unit weights
    assert np.max(np.abs(res.trim_errors[-1])) < 1e-8
    assert res.floquet.stable
    newton = rotortrim.trim(flap, method="newton", tol=1e-12)
    assert newton.converged and newton.iterations <= 4
    np.testing.assert_allclose(res.controls, newton.controls, atol=1e-6)
    np.testing.assert_allclose(res.x0, newton.x0, atol=1e-6)
    # the orbit is periodic and meets the constraints
    x1, g = rotortrim.period_map(flap, newton.x0, newton.controls)
    np.testing.assert_allclose(x1, newton.x0, atol=1e-11)
    np.testing.assert_allclose(g, flap.targets, atol=1e-11)


def test_observer_kinds_both_trim(flap):
    for kind in ("current", "paper"):
        res = rotortrim.trim(flap, measure="trim-errors", observer=kind, max_periods=200)
        assert res.converged, kind
        assert res.observer == kind


def test_trim_result_json(flap, tmp_path):
    res = rotortrim.trim(flap)
    d = json.loads(res.to_json(tmp_path / "t.json"))
    for key in ("converged", "iterations", "controls", "x0", "trim_errors", "periodicity",
                "control_history", "floquet"):
        assert key in d
    assert len(d["trim_errors"]) == d["iterations"] == len(d["periodicity"])
    mults = d["floquet"]["multipliers"]
    mod = [np.hypot(*z) for z in mults]
    assert mod == sorted(mod, reverse=True)
    assert all(len(z) == 2 for z in mults)
    fig = res.plot(tmp_path / "t.png")
    assert (tmp_path / "t.png").stat().st_size > 10_000
    assert len(fig.axes) == 3  # trim errors, controls, convergence on a log scale


def test_not_converged_is_reported(flap):
    res = rotortrim.trim(flap, max_periods=3)
    assert not res.converged and res.iterations == 3 and len(res.trim_errors) == 3
    with pytest.raises(rotortrim.TrimNotConverged) as exc:
        rotortrim.trim(flap, max_periods=3, raise_on_failure=True)
    assert exc.value.result.iterations == 3


def test_stabilize_unstable_linear_periodic_system():
    """The flapping blade at μ = 1 with a Lock number of 50 has a parametric (Mathieu-type) flap
    instability: a real multiplier outside the unit circle. Stabilize it with the pitch inputs
    held constant over each revolution."""
    m = rotortrim.models.get("flap", gamma=50.0, mu=1.0)
    open_loop = rotortrim.floquet(m)
    assert open_loop.spectral_radius > 1.0
    x0 = np.array([0.05, 0.0])
    free = rotortrim.stabilize(m, x0=x0, periods=15, control=False)
    ctl = rotortrim.stabilize(m, x0=x0, periods=15)
    assert free.periodicity[-1] > free.periodicity[0]
    assert ctl.converged and ctl.periodicity[-1] < 1e-8
    assert ctl.spectral_radius_closed < 1
    # the control is held constant over each period: a staircase
    per = len(ctl.t) // 15
    assert np.all(np.diff(ctl.u[1:per, 0]) == 0)


def test_bad_inputs_raise_typed_errors(flap):
    with pytest.raises(rotortrim.ParameterError, match="unknown parameter 'bogus'.*valid parameters: gamma"):
        rotortrim.models.flap(bogus=1.0)
    with pytest.raises(rotortrim.InputError, match="'mu'.*not finite"):
        rotortrim.models.flap(mu=float("nan"))
    with pytest.raises(rotortrim.InputError, match="'gamma'.*physical range"):
        rotortrim.models.flap(gamma=-1.0)
    with pytest.raises(rotortrim.ParameterError, match="unknown model 'nope'"):
        rotortrim.models.get("nope")
    with pytest.raises(rotortrim.DimensionError, match=r"Q matrix; expected \(5, 5\) but found \(5, 3\)"):
        rotortrim.trim(flap, Q=np.eye(5)[:, :3])
    with pytest.raises(rotortrim.DimensionError, match="x0"):
        rotortrim.period_map(flap, np.zeros(3), np.zeros(3))
    with pytest.raises(rotortrim.InputError, match="NaN"):
        rotortrim.period_map(flap, [np.nan, 0], np.zeros(3))
    with pytest.raises(rotortrim.InputError, match="samples_per_period"):
        rotortrim.period_map(flap, np.zeros(2), np.zeros(3), samples_per_period=2)
    with pytest.raises(rotortrim.RiccatiError, match="not stabilizable"):
        # the trim errors cannot be moved if the controls do not reach the blade (γ = 0)
        rotortrim.trim(rotortrim.models.flap(gamma=0.0))


def test_divergence_is_a_typed_error():
    m = rotortrim.models.get("flap", P=0.0, gamma=0.0, beta0_target=0.0)
    with pytest.raises(rotortrim.SimulationDiverged, match="exceeds the bound") as exc:
        rotortrim.period_map(m, [0.0, 1e6], np.zeros(3))
    assert isinstance(exc.value, FloatingPointError)


def test_rust_panic_is_an_exception_not_an_abort():
    from rotortrim import _core

    with pytest.raises(rotortrim.RotortrimError, match="internal error"):
        _core._panic_for_test()
