"""The auto-pilot whose gains follow the orbit (issue 11): the prescribed rate, the strategies,
the honest cost, the trust region, and stabilization to a chosen equilibrium."""

import json

import numpy as np
import pytest
import rotortrim
from rotortrim.design import Design
from rotortrim.paper import UNSTABLE


@pytest.fixture(scope="module")
def case3():
    return rotortrim.models.flap_lag_torsion(**UNSTABLE)


@pytest.fixture(scope="module")
def case3_newton(case3):
    return rotortrim.trim(case3, method="newton", tol=1e-11)


@pytest.mark.parametrize("rate", [1.0, 0.9, 0.7, 0.5])
def test_the_rate_puts_every_closed_loop_eigenvalue_inside_it(rate, rng):
    """DARE on (A/α, B/α): eig(A − BG) inside |z| < α, for an unstable random system."""
    n, m, c = 6, 3, 3
    J = rng.normal(scale=0.6, size=(n + c, n + m))
    d = Design(n, rate=rate)
    d.update(J)
    rho = np.max(np.abs(np.linalg.eigvals(d.A - d.B @ d.G)))
    assert rho < rate * (1 + 1e-9)
    if rate == 1.0:  # the paper's design, unchanged
        np.testing.assert_allclose(d.G, rotortrim.dlqr(d.A, d.B).G, rtol=1e-12, atol=1e-14)


def test_an_observer_rate_bounds_the_estimation_error_dynamics(rng):
    n, c = 6, 3
    J = rng.normal(scale=0.6, size=(n + c, n + 3))
    C = np.hstack([np.zeros((c, n)), np.eye(c)])
    d = Design(n, C=C, observer_rate=0.8)
    d.update(J)
    assert np.max(np.abs(np.linalg.eigvals(d.estimator.Ac))) < 0.8 * (1 + 1e-9)


@pytest.mark.parametrize("bad", [0.0, -0.5, 1.5, np.nan])
def test_a_rate_outside_the_unit_interval_is_refused(bad):
    with pytest.raises(rotortrim.InputError, match="rate must be in"):
        rotortrim.trim(rotortrim.models.flap(), rate=bad)


@pytest.mark.parametrize("measure, bound", [("all", 45), ("trim-errors", 60)])
def test_scheduled_gains_trim_the_unstable_rotor_from_zero(case3, case3_newton, measure, bound):
    """Case 3 (the paper's unstable rotor) from Θ = 0, x0 = 0 to 1e-6: the paper's single
    design does not get there (docs/paper_cases.md); the scheduled auto-pilot does."""
    res = rotortrim.trim(case3, measure=measure, strategy="scheduled", tol=1e-6,
                         max_periods=200, floquet=False)
    assert res.converged
    assert res.periods_flown <= bound
    assert res.periods_jacobian == 0  # each period's exact Jacobian rides the flown period
    assert res.designs == res.periods_flown - 1  # one design per period, none after the last
    np.testing.assert_allclose(res.controls, case3_newton.controls, atol=1e-6)


def test_the_paper_design_still_fails_case_3(case3):
    """The default stays the paper's auto-pilot, whose case-3 shortfall is documented."""
    with pytest.raises(rotortrim.SimulationDiverged) as info:
        rotortrim.trim(case3, measure="all", max_periods=100)
    assert info.value.result.extra["diverged_in_period"] > 10
    assert "in period" in str(info.value) and "period 0" not in str(info.value)


@pytest.mark.parametrize("strategy", ["paper", "scheduled", "secant"])
@pytest.mark.parametrize("measure", ["all", "trim-errors"])
def test_cases_1_and_2_reach_1e3_within_20_periods_with_every_strategy(strategy, measure):
    res = rotortrim.trim(rotortrim.models.flap_lag_torsion(), measure=measure, strategy=strategy,
                         tol=1e-6, floquet=False)
    assert res.converged and res.periods_to(1e-3) <= 20


def test_the_cost_is_counted_from_what_was_run():
    flap = rotortrim.models.flap(lam=0.03, beta0_target=0.05)
    n, m = flap.n_states, flap.n_controls
    exact = rotortrim.trim(flap, floquet=False)
    assert exact.periods_jacobian == 0 and exact.designs == 1  # the base run is period 1
    central = rotortrim.trim(flap, difference="central", floquet=False)
    assert central.periods_jacobian == 2 * (n + m)
    relin = rotortrim.trim(flap, difference="central", relinearize=5, floquet=False)
    k = relin.extra["relinearizations"]
    assert k == (relin.periods_flown - 1) // 5
    assert relin.periods_jacobian == 2 * (n + m) + k * (2 * (n + m) + 1)
    assert relin.designs == 1 + k
    d = json.loads(relin.to_json())
    for key in ("periods_flown", "periods_jacobian", "designs", "seconds"):
        assert key in d
    assert d["periods_simulated"] == d["periods_flown"] + d["periods_jacobian"] + \
        d["periods_floquet"]
    assert 0 < d["seconds"] < 60


def test_a_model_without_the_exact_derivative_falls_back_to_the_secant():
    ex = rotortrim.models.flap(lam=0.03, beta0_target=0.05)

    def rhs(t, x, th):
        return ex.rhs(t, x, th)

    def g(t, x, th):
        return ex.constraint_integrands(t, x, th)

    user = rotortrim.Model.from_python(rhs, constraints=g, n_states=2, n_controls=3,
                                       period=2 * np.pi, targets=ex.targets)
    res = rotortrim.trim(user, strategy="scheduled", floquet=False)
    assert res.converged and res.extra["strategy"] == "secant"
    assert res.extra["strategy_asked"] == "scheduled"
    ref = rotortrim.trim(ex, method="newton", tol=1e-10, floquet=False)
    np.testing.assert_allclose(res.controls, ref.controls, atol=1e-5)


def test_the_trust_region_bounds_every_control_change(case3):
    res = rotortrim.trim(case3, strategy="scheduled", max_step=0.02, max_periods=30,
                         floquet=False)
    steps = np.abs(np.diff(res.control_history, axis=0)).max(axis=1)
    assert steps.max() <= 0.02 * (1 + 1e-12)
    assert res.extra["steps_clipped"] > 0


def test_unknown_strategy_is_refused():
    with pytest.raises(rotortrim.InputError, match="strategy must be one of"):
        rotortrim.trim(rotortrim.models.flap(), strategy="fast")


# ------------------------------------------------------------- stabilize to an equilibrium
@pytest.fixture(scope="module")
def gr():
    return rotortrim.models.ground_resonance()


def _last_period_mean(res, name):
    t = res.t
    last = t >= t[-1] - res.interval * (1 - 1e-9)
    return float(np.mean(res.state(name)[last]))


def test_hold_brings_the_body_back_upright(gr):
    """Feedback on Δx settles leaning (the paper's behaviour, the default); holding the mean
    roll at zero returns the body upright with the roll moment back to zero."""
    leaning = rotortrim.stabilize(gr, measure=["pitch", "roll"])
    assert leaning.converged
    assert abs(np.degrees(_last_period_mean(leaning, "roll"))) > 1.0
    moment = abs(leaning.control_history[-1, 0])
    assert moment > 10e3  # tens of kN·m
    held = rotortrim.stabilize(gr, measure=["pitch", "roll"], hold={"roll": 0.0}, periods=200)
    assert held.converged
    assert abs(np.degrees(_last_period_mean(held, "roll"))) < 0.01
    assert abs(held.control_history[-1, 0]) < 0.01 * moment
    assert abs(held.extra["hold_errors"][-1][0]) < 1e-8


def test_hold_names_what_is_wrong(gr):
    with pytest.raises(rotortrim.InputError, match="'bogus' is not a state"):
        rotortrim.stabilize(gr, hold={"bogus": 0.0}, periods=2)
    with pytest.raises(rotortrim.InputError, match="hold must be a dict"):
        rotortrim.stabilize(gr, hold=["roll"], periods=2)
