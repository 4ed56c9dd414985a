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


DIFFERENCES = ("central", "forward", "exact", "auto")

def _bad_difference(difference) -> str:
    return (f"difference must be 'central' or 'forward' (finite differences), 'exact' (the RK4 "
            f"map's exact derivative) or 'auto' (exact when available), not {difference!r}")


def has_exact_jacobian(model) -> bool:
    """Whether ``model`` provides the exact Jacobian (the built-in models do)."""
    return bool(as_model(model)._core.has_exact_jacobian)


def resolve_difference(model, difference: str) -> str:
    """``"auto"`` → ``"exact"`` when the model provides it, else ``"central"``; others checked."""
    if difference not in DIFFERENCES:
        raise InputError(_bad_difference(difference))
    if difference == "auto":
        return "exact" if has_exact_jacobian(model) else "central"
    if difference == "exact" and not has_exact_jacobian(model):
        raise InputError(f"model '{as_model(model).name}' has no exact Jacobian (only the "
                         f"built-in models do): use difference='central' or 'auto'")
    return difference


def jacobian_full(model, x0, controls, *, steps_per_period=None, samples_per_period=1,
                  difference="central", rel_step=None, parallel=True,
                  threads=None) -> JacobianResult:
    """:func:`jacobian` with the map's value at the base point."""
    model = as_model(model)
    steps, samples = _sampling(model, steps_per_period, samples_per_period)
    x0 = vector(x0, model.n_states, "x0")
    th = vector(controls, model.n_controls, "controls")
    difference = resolve_difference(model, difference)
    rel_step = None if rel_step is None else positive_float(rel_step, "rel_step")
    threads = _THREADS if threads is None else positive_int(threads, "threads")
    J, F, x1, g = _core.jacobian(model._core, x0, th, steps, samples, difference == "central",
                                 rel_step, not parallel, threads, difference == "exact")
    return JacobianResult(J, F, x1, g)


def jacobian(model, x0, controls, **kwargs) -> np.ndarray:
    """The Jacobian of F(x0, Θ) = [x(τ) − x0; g − d] with respect to [x0; Θ].

    By finite differences (default), columns integrated in parallel (rayon); step rule:
    h_j = s·max(|v_j|, 1), s = ∛ε (central, default) or √ε (forward), times ``rel_step`` if
    given. ``difference="exact"`` differentiates the discrete RK4 map itself (its discrete
    variational equations, with dual numbers for the built-in models): exact to round-off, no
    step, multipliers down to ~1e-15 resolved; chunks of columns run in parallel.

    Parameters
    ----------
    model, x0, controls
        The model, the initial state (n,) and the controls (m,).
    steps_per_period, samples_per_period : int, optional
    difference : {"central", "forward", "exact", "auto"}
        "auto": exact when the model provides it (:func:`has_exact_jacobian`), else central.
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
