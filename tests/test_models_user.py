"""User-defined models: plain Python, vectorized Python and numba cfuncs, against the built-in
Rust model with the same equations, and through every public entry point."""

from __future__ import annotations

import gc
import importlib.util
import math
import threading
from pathlib import Path

import numpy as np
import pytest
import rotortrim
from rotortrim import Model

numba = pytest.importorskip("numba")

REF = rotortrim.models.flap()
_p = REF.parameters
G8, P, MU, LAM = _p["gamma"] / 8.0, _p["P"], _p["mu"], _p["lam"]
X0, TH = np.array([0.01, -0.02]), np.array([0.1, 0.01, -0.02])
TWO_PI = 2.0 * math.pi


# The flap model of crates/rotor_core/src/models/flap.rs as a user writes it, three ways: the
# definitions of examples/02_flap_user_models.py (one source for the example, these tests and
# benches/user_models.py).
_spec = importlib.util.spec_from_file_location(
    "flap_user_models", Path(__file__).resolve().parents[1] / "examples" / "02_flap_user_models.py")
_example = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_example)
flap_rhs, flap_g = _example.flap, _example.flap_constraints
flap_rhs_v, flap_g_v = _example.flap_vectorized, _example.flap_constraints_vectorized
_numba_flap = _example.numba_cfuncs


META = dict(n_states=2, n_controls=3, period=TWO_PI, targets=REF.targets,
            state_names=["beta", "beta_dot"], control_names=["theta0", "theta_s", "theta_c"],
            constraint_names=["beta0", "beta1c", "beta1s"])


def plain():
    return Model.from_python(flap_rhs, constraints=flap_g, name="flap-py", **META)


def vectorized():
    return Model.from_python(flap_rhs_v, constraints=flap_g_v, vectorized=True,
                             name="flap-vec", **META)


def numba_model():
    rhs, g = _numba_flap()
    return Model.from_numba(rhs, constraints=g, name="flap-numba", **META)


BUILDERS = {"python": plain, "vectorized": vectorized, "numba": numba_model}


@pytest.fixture(scope="module", params=list(BUILDERS))
def user_flap(request):
    return BUILDERS[request.param]()


def test_metadata(user_flap):
    assert (user_flap.n_states, user_flap.n_controls, user_flap.n_constraints) == (2, 3, 3)
    assert user_flap.period == TWO_PI
    assert user_flap.default_steps_per_period == REF.default_steps_per_period == 128
    assert user_flap.state_names == REF.state_names
    assert user_flap.z_names == REF.z_names
    np.testing.assert_array_equal(user_flap.targets, REF.targets)
    assert user_flap.name in repr(user_flap)


@pytest.mark.parametrize("point", [(X0, TH), (np.zeros(2), np.zeros(3)),
                                   (np.array([0.3, -1.0]), np.array([0.2, -0.1, 0.05]))])
@pytest.mark.parametrize("difference", ["central", "forward"])
def test_jacobian_matches_builtin(user_flap, point, difference):
    x0, th = point
    J = rotortrim.jacobian(user_flap, x0, th, difference=difference)
    J_ref = rotortrim.jacobian(REF, x0, th, difference=difference)
    assert J.shape == (5, 5)
    np.testing.assert_allclose(J, J_ref, rtol=0, atol=1e-10)


def test_period_map_rhs_and_trajectory_match_builtin(user_flap):
    for a, b in zip(rotortrim.period_map(user_flap, X0, TH), rotortrim.period_map(REF, X0, TH)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-14)
    np.testing.assert_allclose(user_flap.rhs(0.7, X0, TH), REF.rhs(0.7, X0, TH), atol=1e-15)
    np.testing.assert_allclose(user_flap.constraint_integrands(0.7, X0, TH),
                               REF.constraint_integrands(0.7, X0, TH), atol=1e-15)
    tr = rotortrim.trajectory(user_flap, X0, TH, steps_per_period=64)
    tr_ref = rotortrim.trajectory(REF, X0, TH, steps_per_period=64)
    np.testing.assert_allclose(tr.x, tr_ref.x, atol=1e-14)


def test_trim_and_floquet_match_builtin(user_flap):
    res = rotortrim.trim(user_flap, tol=1e-10)
    ref = rotortrim.trim(REF, tol=1e-10)
    assert res.converged and ref.converged
    assert abs(res.iterations - ref.iterations) <= 1
    np.testing.assert_allclose(res.controls, ref.controls, atol=1e-9)
    np.testing.assert_allclose(res.floquet.multipliers, ref.floquet.multipliers, atol=1e-8)
    newton = rotortrim.trim(user_flap, method="newton", tol=1e-10)
    np.testing.assert_allclose(newton.controls, res.controls, atol=1e-7)


def test_vectorized_calls_are_batched():
    shapes = []

    def rhs(t, x, th):
        shapes.append((x.shape, th.shape))
        return flap_rhs_v(t, x, th)

    m = Model.from_python(rhs, constraints=flap_g_v, vectorized=True, **META)
    rotortrim.jacobian(m, X0, TH, steps_per_period=8)
    k = 2 * (2 + 3) + 1  # central differences: base point and ± each variable
    assert shapes == [((2, k), (3, k))] * (4 * 8)  # one call per RK4 stage for all columns
    shapes.clear()
    rotortrim.period_map(m, X0, TH, steps_per_period=8)
    assert shapes == [((2, 1), (3, 1))] * (4 * 8)


def test_plain_python_sees_vectors():
    seen = set()

    def rhs(t, x, th):
        seen.add((type(x).__name__, x.shape, x.dtype.name, th.shape))
        return flap_rhs(t, x, th)

    m = Model.from_python(rhs, constraints=flap_g, **META)
    rotortrim.jacobian(m, X0, TH, steps_per_period=4)
    assert seen == {("ndarray", (2,), "float64", (3,))}


def test_n_constraints_is_inferred():
    m = Model.from_python(flap_rhs, constraints=flap_g, n_states=2, n_controls=3, period=TWO_PI)
    assert m.n_constraints == 3 and m.constraint_names == ["g0", "g1", "g2"]
    np.testing.assert_array_equal(m.targets, np.zeros(3))
    mv = Model.from_python(flap_rhs_v, constraints=flap_g_v, vectorized=True, n_states=2,
                           n_controls=3, period=TWO_PI)
    assert mv.n_constraints == 3
    m2 = Model.from_python(flap_rhs, constraints=flap_g, n_constraints=3, n_states=2,
                           n_controls=3, period=TWO_PI)
    assert m2.n_constraints == 3


def test_numba_parallel_equals_serial_and_threads():
    m = numba_model()
    J = rotortrim.jacobian(m, X0, TH)
    np.testing.assert_array_equal(J, rotortrim.jacobian(m, X0, TH, parallel=False))
    np.testing.assert_array_equal(J, rotortrim.jacobian(m, X0, TH, threads=2))


def test_numba_model_keeps_its_code_alive():
    m = numba_model()  # the cfuncs exist only inside the model now
    gc.collect()
    np.testing.assert_allclose(rotortrim.jacobian(m, X0, TH), rotortrim.jacobian(REF, X0, TH),
                               atol=1e-10)
    core = m._core
    del m
    gc.collect()
    J = rotortrim.jacobian(Model(core), X0, TH)
    np.testing.assert_allclose(J, rotortrim.jacobian(REF, X0, TH), atol=1e-10)


def test_python_model_from_several_threads():
    m = vectorized()
    J_ref = rotortrim.jacobian(REF, X0, TH)
    out, errors = [], []

    def work():
        try:
            out.append(rotortrim.jacobian(m, X0, TH))
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and len(out) == 4
    for J in out:
        np.testing.assert_allclose(J, J_ref, atol=1e-10)


def test_numba_without_constraints_and_with_state_bound():
    from rotortrim.user_model import NUMBA_SIGNATURE as sig

    @numba.cfunc(sig)
    def grow(t, x, th, out):
        out[0] = x[0] + th[0]
        return 0

    m = Model.from_numba(grow, n_states=1, n_controls=1, period=1.0, state_bound=10.0)
    x1, g = rotortrim.period_map(m, [1.0], [0.0])
    assert abs(x1[0] - math.e) < 1e-8 and g.shape == (0,)
    with pytest.raises(rotortrim.SimulationDiverged, match="bound 1.0e1"):
        rotortrim.period_map(m, [5.0], [0.0])


def test_user_models_are_not_picklable():
    import pickle

    with pytest.raises(TypeError, match="not built in"):
        pickle.dumps(plain())


def test_numba_model_runs_without_the_gil():
    """While a long numba Jacobian runs in another thread, this thread keeps executing Python."""
    m = numba_model()
    done = threading.Event()

    def work():
        rotortrim.jacobian(m, X0, TH, steps_per_period=200_000)
        done.set()

    worker = threading.Thread(target=work)
    worker.start()
    spins = 0
    while not done.is_set():
        spins += 1
    worker.join()
    assert spins > 10_000
