"""Hardening: every bad input raises its typed error naming the offending thing; errors in user
code come back as themselves; divergence, non-convergence, panics and Ctrl-C are handled; and the
property tests: any parameters of a built-in model, anything a user's rhs returns, give a result
or a typed error."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import rotortrim
from _helpers import SETTINGS, arrays, mixed_float, outcome, shapes
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from rotortrim import (
    DimensionError,
    InputError,
    Model,
    ParameterError,
    RiccatiError,
    RotortrimError,
    SimulationDiverged,
    TrimNotConverged,
)
from rotortrim.user_model import NUMBA_SIGNATURE as SIG

try:
    import numba
except ImportError:  # numba is an optional extra
    numba = None
needs_numba = pytest.mark.skipif(numba is None, reason="numba not installed")

FLAP = rotortrim.models.flap()


def osc(t, x, th):
    return np.array([x[1], th[0] - x[0]])


def user(rhs=osc, **kw):
    opts = dict(n_states=2, n_controls=1, period=1.0, steps_per_period=16)
    opts.update(kw)
    return Model.from_python(rhs, **opts)


def notes(exc) -> str:
    return " | ".join(getattr(exc, "__notes__", []))


# ---------------------------------------------------------------- errors raised in user code
class UserError(Exception):
    pass


def raises_after(t0):
    def rhs(t, x, th):
        if t > t0:
            raise UserError(f"bad state at t={t}")
        return osc(t, x, th)
    return rhs


@pytest.mark.parametrize("vectorized", [False, True])
@pytest.mark.parametrize("call", ["period_map", "jacobian", "trajectory", "floquet"])
def test_user_exception_propagates_as_itself(call, vectorized):
    m = user(raises_after(0.5), vectorized=vectorized, name="mine")
    args = {"floquet": ((m,), {}), "period_map": ((m, [1, 0], [0]), {}),
            "jacobian": ((m, [1, 0], [0]), {}), "trajectory": ((m, [1, 0], [0]), {})}[call]
    with pytest.raises(UserError, match="bad state") as info:
        getattr(rotortrim, call)(*args[0], **args[1])
    assert "raised by model 'mine'" in notes(info.value)
    assert "at t = 0.53125" in notes(info.value)  # the first RK4 stage past t = 0.5: 0.5 + h/2


def test_user_exception_in_constraints_and_in_trim_names_the_period():
    calls = {"n": 0}

    def g(t, x, th):
        calls["n"] += 1
        if calls["n"] > 1000:  # the Jacobian takes 7 × 64 calls, each period 64
            raise KeyError("no such table entry")
        return [x[0]]

    m = user(constraints=g, targets=[0.1], name="mine")
    with pytest.raises(KeyError) as info:
        rotortrim.trim(m, max_periods=50, tol=1e-14)
    text = notes(info.value)
    assert "raised by model 'mine'" in text and "in period" in text and "of the trim" in text


def test_exception_from_a_builtin_is_preserved():
    def rhs(t, x, th):
        return np.array([x[1], math.log(-1.0 - x[0] ** 2)])  # math domain error

    with pytest.raises(ValueError, match="math domain error"):
        rotortrim.period_map(user(rhs), [0, 0], [0])


@pytest.mark.parametrize("vectorized,ret,expected,found", [
    (False, lambda t, x, th: np.zeros(3), "(2,)", "(3,)"),
    (False, lambda t, x, th: np.zeros((2, 1)), "(2,)", "(2, 1)"),
    (False, lambda t, x, th: 0.0, "(2,)", "()"),
    (True, lambda t, x, th: np.zeros((2, 2)), "(2, 1)", "(2, 2)"),
    (True, lambda t, x, th: np.zeros((3, x.shape[1])), "(2, 1)", "(3, 1)"),
])
def test_wrong_shaped_rhs_is_a_dimension_error(vectorized, ret, expected, found):
    m = user(ret, vectorized=vectorized, name="shapes")
    with pytest.raises(DimensionError) as info:
        rotortrim.period_map(m, [0, 0], [0])
    msg = str(info.value)
    assert isinstance(info.value, ValueError)
    assert "rhs of model 'shapes'" in msg
    assert f"expected {expected} but found {found}" in msg


def test_wrong_shaped_vectorized_return_in_a_jacobian_names_the_batch():
    m = user(lambda t, x, th: np.zeros(2), vectorized=True)
    with pytest.raises(DimensionError, match=r"expected \(2, 7\) but found \(2,\)"):
        rotortrim.jacobian(m, [0, 0], [0])  # k = 2(n + m) + 1 = 7 columns


def test_wrong_shaped_constraints_is_a_dimension_error():
    m = user(constraints=lambda t, x, th: [x[0], x[1]], targets=[0.0], name="g")
    with pytest.raises(DimensionError,
                       match=r"constraints of model 'g'; expected \(1,\) but found \(2,\)"):
        rotortrim.period_map(m, [0, 0], [0])


def test_non_numeric_return_is_an_input_error():
    m = user(lambda t, x, th: {"dx": 1})
    with pytest.raises(InputError, match="not an array of numbers"):
        rotortrim.period_map(m, [0, 0], [0])
    m = user(lambda t, x, th: [[1.0], [2.0, 3.0]])
    with pytest.raises(InputError, match="not an array of numbers"):
        rotortrim.period_map(m, [0, 0], [0])


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("vectorized", [False, True])
def test_non_finite_return_is_simulation_diverged(bad, vectorized):
    def rhs(t, x, th):
        dx = np.array([x[1], -x[0]], dtype=float)
        if t >= 0.25:
            dx[1] = bad
        return dx

    m = user(rhs, vectorized=vectorized, name="nan")
    with pytest.raises(SimulationDiverged) as info:
        rotortrim.period_map(m, [1, 0], [0])
    msg = str(info.value)
    assert isinstance(info.value, ArithmeticError)
    assert "model 'nan'" in msg and "period 0" in msg and "t = 0.25" in msg
    assert "dx/dt[1" in msg and str(bad).lower() in msg.lower()


def test_non_finite_constraint_is_simulation_diverged():
    m = user(constraints=lambda t, x, th: [np.nan], targets=[0.0], name="g")
    with pytest.raises(SimulationDiverged, match=r"constraints returned the non-finite value G\[0\]"):
        rotortrim.period_map(m, [0, 0], [0])


def test_diverging_state_is_simulation_diverged():
    m = user(lambda t, x, th: 50.0 * x, name="grows")  # e^50 per period
    with pytest.raises(SimulationDiverged, match="state x0 .* exceeds the bound"):
        rotortrim.period_map(m, [1, 1], [0])
    with pytest.raises(SimulationDiverged, match="diverged"):
        rotortrim.period_map(FLAP, [1e7, 0], [0, 0, 0])


def test_divergence_during_a_trim_names_the_period():
    calls = {"n": 0}

    def rhs(t, x, th):
        calls["n"] += 1
        return np.array([x[1], -x[0] + th[0]]) * (1.0 if calls["n"] < 1000 else 1e9)

    m = user(rhs, constraints=lambda t, x, th: [x[0]], targets=[0.3], name="late")
    with pytest.raises(SimulationDiverged) as info:
        rotortrim.trim(m, max_periods=100, tol=1e-14)
    assert "in period 10 of the trim of 'late'" in notes(info.value)


# ---------------------------------------------------------------- numba cfuncs
@needs_numba
def test_numba_status_is_simulation_diverged():
    @numba.cfunc(SIG)
    def rhs(t, x, th, out):
        out[0] = x[1]
        out[1] = -x[0]
        if t > 0.5:
            return 7
        return 0

    m = Model.from_numba(rhs, n_states=2, n_controls=1, period=1.0, steps_per_period=16,
                         name="nb")
    for call in (rotortrim.period_map, rotortrim.jacobian):
        with pytest.raises(SimulationDiverged) as info:
            call(m, [1, 0], [0])
        msg = str(info.value)
        assert "model 'nb'" in msg and "status 7" in msg and "t = 0.53125" in msg
        assert "period 0" in msg


@needs_numba
def test_numba_unwritten_or_non_finite_output_is_caught():
    @numba.cfunc(SIG)
    def forgets(t, x, th, out):
        out[0] = x[1]
        return 0

    m = Model.from_numba(forgets, n_states=2, n_controls=1, period=1.0)
    with pytest.raises(SimulationDiverged, match=r"dx/dt\[1\] = NaN"):
        rotortrim.period_map(m, [1, 0], [0])

    @numba.cfunc(SIG, error_model="numpy")
    def divides(t, x, th, out):
        out[0] = 1.0 / x[0]
        out[1] = 0.0
        return 0

    m = Model.from_numba(divides, n_states=2, n_controls=1, period=1.0)
    with pytest.raises(SimulationDiverged, match=r"dx/dt\[0\] = inf"):
        rotortrim.period_map(m, [0, 0], [0])


@needs_numba
def test_numba_signature_is_checked_before_the_first_call():
    @numba.njit
    def jitted(t, x, th, out):
        return 0

    @numba.cfunc("int32(float64, CPointer(float64), CPointer(float64))")
    def three_args(t, x, th):
        return 0

    @numba.cfunc("float64(float64, CPointer(float64), CPointer(float64), CPointer(float64))")
    def returns_float(t, x, th, out):
        return 0.0

    @numba.cfunc("int32(float32, CPointer(float32), CPointer(float32), CPointer(float32))")
    def single(t, x, th, out):
        return 0

    kw = dict(n_states=2, n_controls=1, period=1.0)
    with pytest.raises(TypeError, match=r"@jit/@njit.*@numba.cfunc"):
        Model.from_numba(jitted, **kw)
    for f in (three_args, returns_float, single):
        with pytest.raises(TypeError, match=r"rhs has the numba signature .*; expected "
                                            r"\(float64, float64\*, float64\*, float64\*\) -> int32"):
            Model.from_numba(f, **kw)
    with pytest.raises(TypeError, match="must be a numba @cfunc"):
        Model.from_numba(osc, **kw)
    good = numba.cfunc(SIG)(lambda t, x, th, out: 0)
    with pytest.raises(TypeError, match="constraints has the numba signature"):
        Model.from_numba(good, constraints=three_args, n_constraints=1, **kw)
    with pytest.raises(InputError, match="give targets or n_constraints"):
        Model.from_numba(good, constraints=good, **kw)
    # object mode cannot even be compiled as a C callback
    with pytest.raises(NotImplementedError, match="object mode"):
        numba.cfunc(SIG, forceobj=True)(lambda t, x, th, out: 0)


# ---------------------------------------------------------------- from_python arguments
@pytest.mark.parametrize("kw,exc,match", [
    (dict(period=0.0), InputError, "period must be finite and positive"),
    (dict(period=-1.0), InputError, "period"),
    (dict(period=float("nan")), InputError, "period"),
    (dict(period="one"), InputError, "period must be a number"),
    (dict(n_states=0), InputError, "n_states must be at least 1"),
    (dict(n_states=2.5), InputError, "n_states must be an integer"),
    (dict(n_controls=-1), InputError, "n_controls must be at least 0"),
    (dict(steps_per_period=0), InputError, "steps_per_period must be at least 1"),
    (dict(state_names=["a"]), DimensionError, r"state_names; expected \(2,\) but found \(1,\)"),
    (dict(state_names=["a", "a"]), InputError, "distinct"),
    (dict(state_names="ab"), InputError, "not a single string"),
    (dict(targets=[0.0]), InputError, "constraints=None"),
    (dict(constraints=osc, targets=[0.0], n_constraints=2), DimensionError, "inconsistent"),
    (dict(constraints=lambda t, x, th: [x[0]], targets=[np.nan]), InputError, "targets"),
    (dict(constraints=3), InputError, "constraints must be callable"),
    (dict(vectorized="yes"), InputError, "vectorized must be True or False"),
    (dict(state_bound=-1.0), InputError, "state_bound"),
])
def test_from_python_validates_its_arguments(kw, exc, match):
    with pytest.raises(exc, match=match):
        user(**kw)


def test_from_python_rejects_unknown_keywords_and_non_callables():
    with pytest.raises(TypeError, match="unexpected keyword argument 'n_state'"):
        Model.from_python(osc, n_state=2, n_controls=1, period=1.0)
    with pytest.raises(InputError, match="rhs must be callable"):
        Model.from_python(np.zeros(2), n_states=2, n_controls=1, period=1.0)


# ---------------------------------------------------------------- the whole Python surface
@pytest.mark.parametrize("x0,controls,exc,match", [
    ([0.0], [0, 0, 0], DimensionError, r"x0; expected \(2,\) but found \(1,\)"),
    ([0, 0], [0, 0], DimensionError, r"controls; expected \(3,\) but found \(2,\)"),
    ([[0, 0]], [0, 0, 0], DimensionError, r"x0; expected \(2,\) but found \(1, 2\)"),
    ([np.nan, 0], [0, 0, 0], InputError, "x0: contains NaN or infinity"),
    ([0, 0], [0, np.inf, 0], InputError, "controls: contains NaN or infinity"),
    ([1j, 0], [0, 0, 0], InputError, "x0 must be real"),
    (["0", "1"], [0, 0, 0], InputError, "x0 must be numeric"),
    ("00", [0, 0, 0], InputError, "x0 must be numeric"),
    ([None, 0], [0, 0, 0], InputError, "x0"),
])
@pytest.mark.parametrize("call", ["period_map", "jacobian", "trajectory"])
def test_state_and_control_inputs(call, x0, controls, exc, match):
    with pytest.raises(exc, match=match):
        getattr(rotortrim, call)(FLAP, x0, controls)


@pytest.mark.parametrize("kw,match", [
    (dict(steps_per_period=0), "steps_per_period must be at least 1"),
    (dict(steps_per_period=2.5), "steps_per_period must be an integer"),
    (dict(steps_per_period=True), "steps_per_period must be an integer"),
    (dict(samples_per_period=0), "samples_per_period must be at least 1"),
    (dict(samples_per_period=2), "samples_per_period"),
])
def test_sampling_inputs(kw, match):
    with pytest.raises(InputError, match=match):
        rotortrim.period_map(FLAP, [0, 0], [0, 0, 0], **kw)


def test_jacobian_options():
    with pytest.raises(InputError, match="difference must be .*'central'.*not 'backward'"):
        rotortrim.jacobian(FLAP, [0, 0], [0, 0, 0], difference="backward")
    with pytest.raises(InputError, match="rel_step must be finite and positive"):
        rotortrim.jacobian(FLAP, [0, 0], [0, 0, 0], rel_step=-1.0)
    with pytest.raises(InputError, match="threads must be at least 1"):
        rotortrim.jacobian(FLAP, [0, 0], [0, 0, 0], threads=0)
    with pytest.raises(TypeError, match="unexpected keyword argument 'step'"):
        rotortrim.jacobian(FLAP, [0, 0], [0, 0, 0], step=1e-6)


A2 = np.array([[1.2, 1.0], [0.0, 0.9]])
B2 = np.array([[0.0], [1.0]])


@pytest.mark.parametrize("Q,R,exc,match", [
    (np.eye(3), None, DimensionError, r"Q matrix; expected \(2, 2\) but found \(3, 3\)"),
    (None, np.eye(2), DimensionError, r"R matrix; expected \(1, 1\) but found \(2, 2\)"),
    (-np.eye(2), None, InputError, "Q matrix: it is not positive semi-definite"),
    (None, [[0.0]], InputError, "R matrix: it is not positive definite"),
    (None, -1.0, InputError, "R matrix: it is not positive definite"),
    ([[1, 2], [0, 1]], None, InputError, "Q matrix: it is not symmetric"),
    ([[np.nan, 0], [0, 1]], None, InputError, "Q matrix: contains NaN"),
    ([[1j, 0], [0, 1]], None, InputError, "Q matrix must be real"),
])
def test_riccati_weights(Q, R, exc, match):
    with pytest.raises(exc, match=match):
        rotortrim.dlqr(A2, B2, Q, R)


def test_riccati_shapes_and_stabilizability():
    with pytest.raises(DimensionError, match=r"A matrix; expected \(2, 2\) but found \(2, 3\)"):
        rotortrim.dare(np.zeros((2, 3)), B2)
    with pytest.raises(DimensionError, match=r"B matrix"):
        rotortrim.dare(A2, np.zeros((3, 1)))
    with pytest.raises(InputError, match="A matrix: contains NaN"):
        rotortrim.dare([[np.nan, 0], [0, 1]], B2)
    with pytest.raises(RiccatiError, match="not stabilizable.*1.5") as info:
        rotortrim.dlqr(np.diag([1.5, 0.5]), np.array([[0.0], [1.0]]))
    assert isinstance(info.value, np.linalg.LinAlgError)
    with pytest.raises(RiccatiError, match="observer"):
        rotortrim.observer_gain(np.diag([1.5, 0.5]), np.array([[0.0, 1.0]]))
    with pytest.raises(DimensionError, match="C matrix"):
        rotortrim.observer_gain(A2, np.zeros((1, 3)))


def test_other_matrix_inputs():
    with pytest.raises(DimensionError, match=r"monodromy matrix; expected \(2, 2\)"):
        rotortrim.floquet_of_monodromy(np.zeros((2, 3)), 1.0)
    with pytest.raises(InputError, match="interval must be finite and positive"):
        rotortrim.floquet_of_monodromy(np.eye(2), 0.0)
    with pytest.raises(InputError, match="Jacobian: contains NaN"):
        rotortrim.discrete_model(np.full((5, 5), np.nan), 2)
    with pytest.raises(DimensionError, match="Jacobian must be 2-D"):
        rotortrim.discrete_model(np.zeros(5), 2)
    with pytest.raises(DimensionError, match="Jacobian; expected at least"):
        rotortrim.discrete_model(np.zeros((1, 1)), 2)


@pytest.mark.parametrize("params,exc,match", [
    (dict(gamma=-1.0), InputError, r"parameter 'gamma' of model 'flap'.*outside its physical range"),
    (dict(mu=2.0), InputError, r"parameter 'mu' .*\[0, 1\]"),
    (dict(P=float("nan")), InputError, "parameter 'P' of model 'flap': NaN is not finite"),
    (dict(gama=5.0), ParameterError, "unknown parameter 'gama' for model 'flap'; valid "
                                     "parameters: gamma, P, mu"),
    (dict(gamma="five"), InputError, "parameter 'gamma' must be a number"),
    (dict(gamma=True), InputError, "parameter 'gamma' must be a number"),
])
def test_model_parameters(params, exc, match):
    with pytest.raises(exc, match=match):
        rotortrim.models.flap(**params)


def test_physical_ranges_of_every_builtin_model():
    for info in rotortrim.models.catalogue():
        p = info.parameters[0]
        below = p.minimum - 1.0 - abs(p.minimum)
        with pytest.raises(InputError, match=f"parameter '{p.name}' of model '{info.name}'"):
            rotortrim.models.get(info.name, **{p.name: below})
    with pytest.raises(ParameterError, match="unknown model 'flop'; built-in models: flap"):
        rotortrim.models.get("flop")


@pytest.mark.parametrize("kw,exc,match", [
    (dict(max_periods=0), InputError, "max_periods must be at least 1"),
    (dict(max_periods=2.0), InputError, "max_periods must be an integer"),
    (dict(tol=0.0), InputError, "tol must be finite and positive"),
    (dict(tol=float("nan")), InputError, "tol"),
    (dict(controls0=[0, 0]), DimensionError, r"controls0; expected \(3,\) but found \(2,\)"),
    (dict(x0=[np.inf, 0]), InputError, "x0"),
    (dict(method="secant"), InputError, "method must be 'autopilot' or 'newton'"),
    (dict(observer="kalman"), InputError, "observer must be 'current' or 'paper'"),
    (dict(measure="everything"), InputError, "unknown measured quantity"),
    (dict(measure=np.ones((2, 4))), DimensionError, "C matrix"),
    (dict(R=-1.0), InputError, "R matrix"),
    (dict(Q=np.eye(3)), DimensionError, r"Q matrix; expected \(5, 5\) but found \(3, 3\)"),
])
def test_trim_inputs(kw, exc, match):
    with pytest.raises(exc, match=match):
        rotortrim.trim(FLAP, **kw)


def test_unknown_keyword_arguments_are_rejected():
    for call, args in [(rotortrim.trim, (FLAP,)), (rotortrim.stabilize, (FLAP,)),
                       (rotortrim.floquet, (FLAP,)), (rotortrim.period_map, (FLAP, [0, 0], [0] * 3))]:
        with pytest.raises(TypeError, match="unexpected keyword argument 'max_period'"):
            call(*args, max_period=3)


def test_stabilize_inputs():
    m = user()
    with pytest.raises(InputError, match="periods must be at least 1"):
        rotortrim.stabilize(m, periods=0)
    with pytest.raises(InputError, match="observer must be"):
        rotortrim.stabilize(m, observer="kalman")
    with pytest.raises(InputError, match="has no trim constraints: use rotortrim.stabilize"):
        rotortrim.trim(m)
    with pytest.raises(InputError, match="has no controls"):
        rotortrim.stabilize(Model.from_python(lambda t, x, th: -x, n_states=1, n_controls=0,
                                              period=1.0))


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


# ---------------------------------------------------------------- bounded loops, non-convergence
def test_max_periods_bounds_the_trim_and_non_convergence_is_reported():
    res = rotortrim.trim(FLAP, max_periods=3, tol=1e-12)
    assert not res.converged and res.iterations == 3
    assert res.trim_errors.shape == (3, 3) and res.control_history.shape == (3, 3)
    assert res.floquet is None
    with pytest.raises(TrimNotConverged, match=r"trim of 'flap' did not converge to 1e-12 in 3 "
                                               r"periods \(final error") as info:
        rotortrim.trim(FLAP, max_periods=3, tol=1e-12, raise_on_failure=True)
    assert isinstance(info.value, RuntimeError)
    assert info.value.result.iterations == 3 and not info.value.result.converged
    newton = rotortrim.trim(FLAP, method="newton", max_periods=1, tol=1e-14)
    assert not newton.converged and newton.iterations == 1


def test_stabilize_is_bounded_by_periods():
    res = rotortrim.stabilize(user(), periods=4, x0=[0.1, 0.0], control=False)
    assert len(res.periodicity) == 4 and res.control_history.shape == (4, 1)


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "rotortrim.cli", *args], capture_output=True,
                          text=True, timeout=300)


@pytest.mark.parametrize("args,code,match", [
    (["trim", "flap", "--max-periods", "3", "--tol", "1e-12", "--quiet"], 1,
     "did not converge to 1e-12 within 3 periods"),
    (["trim", "flap", "--set", "gamma=-1"], 2, "parameter 'gamma' of model 'flap'"),
    (["trim", "flap", "--set", "gamma=nan"], 2, "not finite"),
    (["trim", "flap", "--set", "gamma=five"], 2, "'five' is not a number"),
    (["trim", "flap", "--set", "gama=5"], 2, "unknown parameter 'gama'"),
    (["trim", "flip"], 2, "unknown model 'flip'"),
    (["trim", "flap", "--max-periods", "0"], 2, "max-periods must be at least 1"),
    (["trim", "flap", "--tol", "-1"], 2, "tol must be finite and positive"),
])
def test_cli_exit_codes(args, code, match):
    r = run_cli(*args)
    assert r.returncode == code, r.stderr
    assert match in r.stderr
    assert "Traceback" not in r.stderr
    if code == 2:
        assert len(r.stderr.strip().splitlines()) == 1


# ---------------------------------------------------------------- panics and Ctrl-C
def test_a_rust_panic_becomes_an_exception():
    with pytest.raises(RotortrimError, match="internal error .*deliberate panic"):
        rotortrim._core._panic_for_test()
    # and the interpreter is still fine
    assert rotortrim.period_map(FLAP, [0, 0], [0, 0, 0])[0].shape == (2,)


def interrupt_after(delay):
    fired = {}

    def fire():
        fired["t"] = time.perf_counter()
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(delay, fire)
    timer.start()
    return timer, fired


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to self")
@pytest.mark.parametrize("kind", ["builtin", "python", "numba"])
def test_ctrl_c_interrupts_a_long_jacobian_within_a_second(kind):
    if kind == "builtin":
        model = FLAP
    elif kind == "python":
        model = Model.from_python(lambda t, x, th: np.stack([x[1], -x[0] + th[0] * x[0]]),
                                  n_states=2, n_controls=3, period=1.0, vectorized=True)
    else:
        if numba is None:
            pytest.skip("numba not installed")

        @numba.cfunc(SIG)
        def rhs(t, x, th, out):
            out[0] = x[1]
            out[1] = -x[0]
            return 0

        model = Model.from_numba(rhs, n_states=2, n_controls=3, period=1.0)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    # 10⁸ RK4 steps per period: minutes of work if the interrupt were missed
    timer, fired = interrupt_after(0.3)
    try:
        with pytest.raises(KeyboardInterrupt):
            rotortrim.jacobian(model, [0.1, 0.0], [0.0, 0.0, 0.0], steps_per_period=10**8)
        waited = time.perf_counter() - fired["t"]
    finally:
        timer.cancel()
    assert waited < 1.0, f"KeyboardInterrupt {waited:.2f} s after SIGINT"
    # the next call works normally
    assert rotortrim.period_map(model, [0.1, 0.0], [0.0] * 3, steps_per_period=10)[0].shape == (2,)


# ---------------------------------------------------------------- property tests
@st.composite
def builtin_models(draw):
    info = draw(st.sampled_from(rotortrim.models.catalogue()))
    names = [p.name for p in info.parameters] + ["bogus"]
    params = draw(st.dictionaries(st.sampled_from(names), mixed_float, max_size=3))
    return info.name, params


@SETTINGS
@given(builtin_models())
def test_builtin_parameters_on_anything(case):
    name, params = case
    m = outcome(rotortrim.models.get, name, **params)
    if m is not None:
        assert all(math.isfinite(v) for v in m.parameters.values()), m.parameters
        assert np.all(np.isfinite(m.targets))
        out = outcome(rotortrim.period_map, m, np.zeros(m.n_states), np.zeros(m.n_controls),
                      steps_per_period=16 * m.passages_per_period)
        if out is not None:
            assert np.all(np.isfinite(out[0])) and np.all(np.isfinite(out[1]))


@SETTINGS
@given(ret=arrays(shapes(2, 4)), vectorized=st.booleans(), n=st.integers(1, 3),
       period=mixed_float, steps=st.integers(-1, 20))
def test_user_model_returning_anything(ret, vectorized, n, period, steps):
    """Whatever a user's rhs returns, the outcome is a result or a typed error."""
    model = outcome(Model.from_python, lambda t, x, th: ret, n_states=n, n_controls=1,
                    period=period, steps_per_period=steps, vectorized=vectorized)
    assume(model is not None)
    for call in (rotortrim.period_map, rotortrim.jacobian):
        out = outcome(call, model, np.zeros(n), [0.0])
        if out is not None:
            arr = out[0] if isinstance(out, tuple) else out
            assert np.all(np.isfinite(arr))


@pytest.mark.skipif(numba is None, reason="numba not installed")
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(status=st.integers(-(2**31), 2**31 - 1), value=mixed_float)
def test_numba_model_returning_anything(status, value):
    from rotortrim.user_model import NUMBA_SIGNATURE

    @numba.cfunc(NUMBA_SIGNATURE)
    def rhs(t, x, th, out):
        out[0] = value
        return status

    m = Model.from_numba(rhs, n_states=1, n_controls=0, period=1.0, steps_per_period=8)
    out = outcome(rotortrim.period_map, m, [0.0], [])
    if status != 0 or not math.isfinite(value):
        assert out is None
    elif abs(value) < 1e5:
        assert out is not None and out[0][0] == pytest.approx(value)
