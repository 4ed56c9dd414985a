"""The one-period map, its dense trajectory, its Jacobian and the discrete model of Eq. (11)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core
from ._validate import any_matrix, positive_float, positive_int, vector
from .errors import InputError
from .model import Model, as_model

#: Threads for the Jacobian's columns; None = rayon's default (RAYON_NUM_THREADS or all cores).
_THREADS: int | None = None


def set_threads(n: int | None) -> None:
    """Set the number of threads the finite-difference Jacobian uses (None: all cores)."""
    global _THREADS
    _THREADS = None if n is None else positive_int(n, "threads")


def _sampling(model: Model, steps_per_period, samples_per_period):
    steps = None if steps_per_period is None else positive_int(steps_per_period, "steps_per_period")
    samples = positive_int(samples_per_period, "samples_per_period")
    return steps, samples


def interval(model: Model, samples_per_period: int = 1) -> float:
    """The sampling interval τ = T / samples_per_period."""
    return model.period / samples_per_period


def period_map(model, x0, controls, *, steps_per_period=None, samples_per_period=1):
    """Integrate one sampling interval with RK4.

    Returns
    -------
    x : ndarray (n,)
        x(τ) (relabelled to t = 0 when sampling per blade passage).
    g : ndarray (c,)
        The time averages (1/τ)∫G dt of the constraint integrands (targets not subtracted).
    """
    model = as_model(model)
    steps, samples = _sampling(model, steps_per_period, samples_per_period)
    x0 = vector(x0, model.n_states, "x0")
    th = vector(controls, model.n_controls, "controls")
    return _core.period_map(model._core, x0, th, steps, samples)


@dataclass
class Trajectory:
    t: np.ndarray  # (k,) times from 0 to τ
    x: np.ndarray  # (k, n) states
    x_end: np.ndarray
    g: np.ndarray


def trajectory(model, x0, controls, *, steps_per_period=None, samples_per_period=1) -> Trajectory:
    """:func:`period_map` with the state after every RK4 step."""
    model = as_model(model)
    steps, samples = _sampling(model, steps_per_period, samples_per_period)
    x0 = vector(x0, model.n_states, "x0")
    th = vector(controls, model.n_controls, "controls")
    return Trajectory(*_core.trajectory(model._core, x0, th, steps, samples))


@dataclass
class JacobianResult:
    J: np.ndarray  # (n + c, n + m)
    F: np.ndarray  # F(x0, Θ) = [x(τ) − x0; g − d]
    x_end: np.ndarray
    g: np.ndarray


def jacobian_full(model, x0, controls, *, steps_per_period=None, samples_per_period=1,
                  difference="central", rel_step=None, parallel=True, threads=None) -> JacobianResult:
    """:func:`jacobian` with the map's value at the base point."""
    model = as_model(model)
    steps, samples = _sampling(model, steps_per_period, samples_per_period)
    x0 = vector(x0, model.n_states, "x0")
    th = vector(controls, model.n_controls, "controls")
    if difference not in ("central", "forward"):
        raise InputError(f"difference must be 'central' or 'forward', not {difference!r}")
    rel_step = None if rel_step is None else positive_float(rel_step, "rel_step")
    threads = _THREADS if threads is None else positive_int(threads, "threads")
    J, F, x1, g = _core.jacobian(model._core, x0, th, steps, samples, difference == "central",
                                 rel_step, not parallel, threads)
    return JacobianResult(J, F, x1, g)


def jacobian(model, x0, controls, **kwargs) -> np.ndarray:
    """The finite-difference Jacobian of F(x0, Θ) = [x(τ) − x0; g − d] with respect to [x0; Θ].

    Columns are integrated in parallel (rayon). Step rule: h_j = s·max(|v_j|, 1), s = ∛ε
    (central, default) or √ε (forward), times ``rel_step`` if given.

    Parameters
    ----------
    model, x0, controls
        The model, the initial state (n,) and the controls (m,).
    steps_per_period, samples_per_period : int, optional
    difference : {"central", "forward"}
    rel_step : float, optional
    parallel : bool
        False integrates the columns serially.
    threads : int, optional
        Thread count (default: :func:`set_threads` or all cores).

    Returns
    -------
    J : ndarray, shape (n + c, n + m)
    """
    return jacobian_full(model, x0, controls, **kwargs).J


def discrete_model(J, n_states: int):
    """(A, B) of the paper's Eq. (11): A = [[J_xx + I, 0], [J_Θx, I]], B = [[J_xΘ], [J_ΘΘ]]."""
    J = any_matrix(J, "Jacobian")
    return _core.discrete_model(J, positive_int(n_states, "n_states", minimum=0))
