"""Helpers shared by the test modules of several data-path steps: the paper's flap set-up, a
Mathieu oscillator as a user model, and the Hypothesis strategies and outcome checks of the
property tests (a result or a typed rotortrim error, never a crash or a silent NaN)."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from rotortrim import RotortrimError

#: The paper's flap case: inflow ratio and coning target (pass as ``rotortrim.models.flap(**…)``).
FLAP_PAPER = dict(lam=0.03, beta0_target=0.05)

# A Mathieu oscillator x'' + c x' + (a − 2q cos 2t) x = u in its first instability tongue.
A_M, Q_M, C_M = 1.0, 0.3, 0.02


def mathieu(t, x, u):
    return np.array([x[1], u[0] - C_M * x[1] - (A_M - 2 * Q_M * math.cos(2 * t)) * x[0]])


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


def flap_blade(mu: float = 0.3, gamma: float | None = None):
    """The flap model at advance ratio ``mu`` (and Lock number ``gamma``) as a black box that
    shows its trim errors alone: a top-level Simulator factory, so that it pickles to a sweep's
    worker processes."""
    import rotortrim

    extra = {} if gamma is None else {"gamma": gamma}
    return rotortrim.Simulator.from_model(rotortrim.models.get("flap", mu=mu, **extra),
                                          outputs=[])


def ground_resonance_box(Omega: float):
    """The ground-resonance model at rotor speed ``Omega`` (rad/s) as a black box that shows the
    hub's pitch and roll, started from the model's default disturbance: a top-level Simulator
    factory for sweeps of the black-box stabilization."""
    import rotortrim

    gr = rotortrim.models.get("ground-resonance", Omega=Omega)
    return rotortrim.Simulator.from_model(gr, outputs=["pitch", "roll"],
                                          x0=gr.default_disturbance)


def fmu_blade(path, k_lambda: float = 0.5):
    """The delayed-inflow blade FMU built from tests/fmu/ (at ``path``) with inflow gain
    ``k_lambda``, trimmed from its three constraint means: a top-level Simulator factory (bind
    ``path`` with functools.partial)."""
    import math

    import rotortrim

    return rotortrim.Simulator.from_fmu(
        path, controls=["theta0", "theta_s", "theta_c"],
        constraints=["int_beta", "int_2beta_cos", "int_2beta_sin"], period=2 * math.pi,
        targets=[0.05, 0.0, 0.0], parameters={"k_lambda": k_lambda, "steps_per_period": 256})


ROOT = Path(__file__).resolve().parents[1]


def load_script(name: str, path: str):
    """Import a script of the repository (an example, a tool, a bench) from its ``path``
    relative to the repository root, as module ``name``."""
    spec = importlib.util.spec_from_file_location(name, ROOT / path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def restored_periods(sim, theta, periods: int = 3, detour=None):
    """Fly ``periods`` periods at ``theta`` from a saved state, (optionally ``detour`` periods
    elsewhere,) restore and fly them again: both lists of (g, y), for a test of save/restore."""
    token = sim.save()
    first = [sim.advance(theta) for _ in range(periods)]
    if detour is not None:
        sim.advance(detour)
    sim.restore(token)
    return first, [sim.advance(theta) for _ in range(periods)]


def assert_same_periods(first, again) -> None:
    """Two lists of (g, y) equal bit for bit."""
    assert len(first) == len(again)
    for (g1, y1), (g2, y2) in zip(first, again):
        np.testing.assert_array_equal(g1, g2)
        np.testing.assert_array_equal(y1, y2)
