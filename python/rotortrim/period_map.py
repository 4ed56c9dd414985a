"""The one-period map x0 ↦ (x(τ), g) by fixed-step RK4 in the core, and its dense trajectory."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core
from ._validate import positive_int, vector
from .errors import InputError
from .model import Model, as_model

#: RK4's stability interval on the imaginary axis is |hλ| ≤ 2√2 ≈ 2.83 (2.79 on the negative
#: real axis); a step with h·max|λ| above this fraction of it is refused.
RK4_LIMIT = 2.5

#: Models with more states than this are not checked (the check costs n + 1 rhs calls per sample).
CHECK_STATES = 64


def sampling(steps_per_period, samples_per_period) -> tuple[int | None, int]:
    """The validated (RK4 steps per period or None for the model's default, samples per period)."""
    steps = None if steps_per_period is None else positive_int(steps_per_period, "steps_per_period")
    return steps, positive_int(samples_per_period, "samples_per_period")


def fastest_rate(model: Model, controls=None, samples: int = 8) -> float:
    """max|λ(∂f/∂x)| over ``samples`` times of one period at x = 0 (the model's fastest mode, in
    rad per unit of its time), by central differences of the right-hand side."""
    n = model.n_states
    th = np.zeros(model.n_controls) if controls is None else vector(controls, model.n_controls,
                                                                    "controls")
    h = 1e-6
    rho = 0.0
    for t in np.linspace(0.0, model.period, samples, endpoint=False):
        cols = [(model.rhs(t, h * e, th) - model.rhs(t, -h * e, th)) / (2 * h) for e in np.eye(n)]
        rho = max(rho, float(np.max(np.abs(np.linalg.eigvals(np.column_stack(cols))))))
    return rho


def check_steps(model: Model, steps_per_period, controls=None) -> None:
    """Refuse an RK4 step beyond the stability limit for the model's fastest mode, naming the
    number of steps needed (h·max|λ| ≤ 1 for accuracy). ``None`` (the model's own default) and
    models with more than :data:`CHECK_STATES` states are not checked."""
    if steps_per_period is None or model.n_states > CHECK_STATES:
        return
    steps = positive_int(steps_per_period, "steps_per_period")
    rho = fastest_rate(model, controls)
    h = model.period / steps
    if h * rho > RK4_LIMIT:
        need = int(np.ceil(model.period * rho))
        cycles = rho * model.period / (2 * np.pi)
        raise InputError(
            f"steps_per_period={steps} is too coarse for '{model.name}': its fastest mode "
            f"(|λ| = {rho:.4g} rad per unit of time, {cycles:.3g} cycles per period) gives "
            f"h·|λ| = {h * rho:.3g}, beyond RK4's stability limit (about 2.8); use at least "
            f"{int(np.ceil(model.period * rho / RK4_LIMIT))} steps, and {need} or more for "
            f"accuracy (h·|λ| ≤ 1; the model's default is {model.default_steps_per_period})")


def interval(model: Model, samples_per_period: int = 1) -> float:
    """The sampling interval τ = T / samples_per_period."""
    return model.period / samples_per_period


def period_map(model, x0, controls, *, steps_per_period=None, samples_per_period=1,
               period: int = 0):
    """Integrate one sampling interval with RK4. ``period`` (the caller's period number, 0 for
    none) is named in the message of a :class:`SimulationDiverged` raised in the interval.

    Returns
    -------
    x : ndarray (n,)
        x(τ) (relabelled to t = 0 when sampling per blade passage).
    g : ndarray (c,)
        The time averages (1/τ)∫G dt of the constraint integrands (targets not subtracted).
    """
    model = as_model(model)
    steps, samples = sampling(steps_per_period, samples_per_period)
    x0 = vector(x0, model.n_states, "x0")
    th = vector(controls, model.n_controls, "controls")
    return _core.period_map(model._core, x0, th, steps, samples, int(period))


@dataclass
class Trajectory:
    t: np.ndarray  # (k,) times from 0 to τ
    x: np.ndarray  # (k, n) states
    x_end: np.ndarray
    g: np.ndarray


def trajectory(model, x0, controls, *, steps_per_period=None, samples_per_period=1,
               period: int = 0) -> Trajectory:
    """:func:`period_map` with the state after every RK4 step."""
    model = as_model(model)
    steps, samples = sampling(steps_per_period, samples_per_period)
    x0 = vector(x0, model.n_states, "x0")
    th = vector(controls, model.n_controls, "controls")
    return Trajectory(*_core.trajectory(model._core, x0, th, steps, samples, int(period)))
