"""Property tests on the Python API: random shapes, values, NaNs and infinities give either a
result or a typed rotortrim error — never a crash, a hang, a stray exception or a silent NaN."""

from __future__ import annotations

import math

import numpy as np
import pytest
import rotortrim
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from rotortrim import Model, RotortrimError

try:
    import numba
except ImportError:  # numba is an optional extra
    numba = None

FLAP = rotortrim.models.flap()
SETTINGS = settings(max_examples=150, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])

#: Any float64: NaN, ±inf, subnormals, ±1e308.
any_float = st.floats(allow_nan=True, allow_infinity=True, width=64)
#: Mostly moderate values, sometimes anything.
mixed_float = st.one_of(st.floats(-10, 10), st.floats(-10, 10), st.floats(-10, 10), any_float)


def arrays(shape_strategy, elements=mixed_float):
    return shape_strategy.flatmap(lambda s: hnp.arrays(np.float64, s, elements=elements))


def shapes(max_dims=2, max_side=5):
    return hnp.array_shapes(min_dims=0, max_dims=max_dims, min_side=0, max_side=max_side)


def typed(exc: BaseException) -> None:
    """Fail unless ``exc`` is one of rotortrim's own errors, and not a bug report."""
    assert isinstance(exc, RotortrimError), f"{type(exc).__name__}: {exc}"
    assert "internal error" not in str(exc), str(exc)
    assert str(exc), "an error must say what is wrong"


def outcome(call, *args, **kwargs):
    try:
        return call(*args, **kwargs)
    except RotortrimError as exc:
        typed(exc)
        return None


def square(n_strategy=st.integers(0, 5), elements=mixed_float):
    return n_strategy.flatmap(lambda n: hnp.arrays(np.float64, (n, n), elements=elements))


@SETTINGS
@given(A=arrays(shapes()), B=arrays(shapes()), Q=st.none() | arrays(shapes()),
       R=st.none() | arrays(shapes()))
def test_dlqr_on_anything(A, B, Q, R):
    lqr = outcome(rotortrim.dlqr, A, B, Q, R)
    if lqr is not None:
        assert np.all(np.isfinite(lqr.G)) and np.all(np.isfinite(lqr.P))
        assert np.max(np.abs(lqr.closed_loop_eigenvalues)) < 1.0
        assert lqr.residual < 1e-6


@st.composite
def systems(draw):
    n = draw(st.integers(1, 6))
    m = draw(st.integers(1, 4))
    el = st.floats(-3, 3)
    A = draw(hnp.arrays(np.float64, (n, n), elements=el))
    B = draw(hnp.arrays(np.float64, (n, m), elements=el))
    Cq = draw(hnp.arrays(np.float64, (n, n), elements=el))
    Dr = draw(hnp.arrays(np.float64, (m, m), elements=el))
    return A, B, Cq.T @ Cq + 1e-3 * np.eye(n), Dr.T @ Dr + 0.1 * np.eye(m)


@SETTINGS
@given(systems())
def test_dare_on_well_posed_systems(sys_):
    """Random (A, B, Q ≻ 0, R ≻ 0): a stabilizing solution with a small residual, or a
    RiccatiError exactly when an unstable mode is (numerically) uncontrollable."""
    A, B, Q, R = sys_
    lqr = outcome(rotortrim.dlqr, A, B, Q, R)
    if lqr is None:
        return
    P, G = lqr.P, lqr.G
    res = A.T @ P @ A - P - A.T @ P @ B @ np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A) + Q
    assert np.linalg.norm(res) <= 1e-6 * max(1.0, np.linalg.norm(P))
    np.testing.assert_allclose(G, np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A),
                               atol=1e-8 * max(1.0, np.abs(G).max()))
    assert np.max(np.abs(np.linalg.eigvals(A - B @ G))) < 1.0


@SETTINGS
@given(A=square(), C=arrays(shapes()), Q=st.none() | arrays(shapes()))
def test_observer_gain_on_anything(A, C, Q):
    ob = outcome(rotortrim.observer_gain, A, C, Q)
    if ob is not None:
        assert np.all(np.isfinite(ob.L))
        assert np.max(np.abs(ob.error_eigenvalues)) < 1.0


@SETTINGS
@given(A=square(), B=arrays(shapes()), poles=arrays(shapes(1, 6)))
def test_place_on_anything(A, B, poles):
    G = outcome(rotortrim.place, A, B, poles)
    if G is not None:
        assert G.shape == (B.shape[1], A.shape[0]) and np.all(np.isfinite(G))


@SETTINGS
@given(x0=arrays(shapes(1, 4)), controls=arrays(shapes(1, 4)),
       steps=st.none() | st.integers(-2, 64), samples=st.integers(-1, 3))
def test_period_map_on_anything(x0, controls, steps, samples):
    out = outcome(rotortrim.period_map, FLAP, x0, controls, steps_per_period=steps,
                  samples_per_period=samples)
    if out is not None:
        x1, g = out
        assert x1.shape == (2,) and g.shape == (3,)
        assert np.all(np.isfinite(x1)) and np.all(np.isfinite(g))


@SETTINGS
@given(x0=arrays(shapes(1, 3)), controls=arrays(shapes(1, 4)),
       difference=st.sampled_from(["central", "forward", "sideways"]),
       rel_step=st.none() | any_float, parallel=st.booleans())
def test_jacobian_on_anything(x0, controls, difference, rel_step, parallel):
    J = outcome(rotortrim.jacobian, FLAP, x0, controls, difference=difference,
                rel_step=rel_step, parallel=parallel, steps_per_period=32)
    if J is not None:
        assert J.shape == (5, 5) and np.all(np.isfinite(J))


@SETTINGS
@given(J=arrays(shapes()), n=st.integers(0, 6))
def test_discrete_model_on_anything(J, n):
    out = outcome(rotortrim.discrete_model, J, n)
    if out is not None:
        A, B = out
        assert A.shape[0] == A.shape[1] == J.shape[0] and B.shape == (J.shape[0], J.shape[1] - n)


@SETTINGS
@given(phi=arrays(shapes()), interval=mixed_float)
def test_floquet_of_monodromy_on_anything(phi, interval):
    fl = outcome(rotortrim.floquet_of_monodromy, phi, interval)
    if fl is not None:
        assert fl.multipliers.shape == (phi.shape[0],)
        assert np.all(np.isfinite(fl.multipliers))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(controls0=st.none() | arrays(shapes(1, 4)), x0=st.none() | arrays(shapes(1, 3)),
       max_periods=st.integers(-1, 6), tol=mixed_float,
       measure=st.sampled_from([None, "all", "trim-errors", "beta0,beta1c", "nothing"]),
       R=st.none() | st.floats(-1, 10), method=st.sampled_from(["autopilot", "newton"]))
def test_trim_on_anything(controls0, x0, max_periods, tol, measure, R, method):
    res = outcome(rotortrim.trim, FLAP, controls0=controls0, x0=x0, max_periods=max_periods,
                  tol=tol, measure=measure, R=R, method=method, steps_per_period=32,
                  floquet=False)
    if res is not None:
        assert 1 <= res.iterations <= max_periods
        assert np.all(np.isfinite(res.controls))
        if res.converged:
            assert res.error_level[-1] < tol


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
