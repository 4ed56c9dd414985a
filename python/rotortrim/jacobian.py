"""The Jacobian of the period map F(x0, Θ) = [x(τ) − x0; g − d] with respect to [x0; Θ]: finite
differences in parallel, or the exact derivative of the RK4 map; with the one rule for
``difference`` and the one count of the periods a Jacobian costs."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core
from ._validate import positive_float, positive_int, vector
from .errors import InputError
from .model import as_model
from .period_map import sampling

#: Threads for the Jacobian's columns; None = rayon's default (RAYON_NUM_THREADS or all cores).
_THREADS: int | None = None

#: The values of ``difference`` every function of rotortrim accepts.
DIFFERENCES = ("auto", "exact", "central", "forward")


def set_threads(n: int | None) -> None:
    """Set the number of threads the finite-difference Jacobian uses (None: all cores)."""
    global _THREADS
    _THREADS = None if n is None else positive_int(n, "threads")


def check_difference(difference) -> str:
    """``difference`` if it is one of :data:`DIFFERENCES`; an InputError otherwise."""
    if difference not in DIFFERENCES:
        raise InputError(f"difference must be 'auto' (exact when the model provides it), 'exact' "
                         f"(the RK4 map's exact derivative), 'central' or 'forward' (finite "
                         f"differences), not {difference!r}")
    return difference


def has_exact_jacobian(model) -> bool:
    """Whether ``model`` provides the exact Jacobian (the built-in models do)."""
    return as_model(model).has_exact_jacobian


def resolve_difference(model, difference: str) -> str:
    """``"auto"`` → ``"exact"`` when the model provides it, else ``"central"``; others checked."""
    check_difference(difference)
    exact = has_exact_jacobian(model)
    if difference == "auto":
        return "exact" if exact else "central"
    if difference == "exact" and not exact:
        raise InputError(f"model '{as_model(model).name}' has no exact Jacobian (only the "
                         f"built-in models do): use difference='central' or 'auto'")
    return difference


def periods_per_jacobian(model, difference: str) -> int:
    """How many sampling intervals one Jacobian of ``model`` simulates: 1 for the exact
    derivative (the base run carries its tangents), 2(n+m)+1 for central differences (the base
    run and two per column), n+m+1 for forward differences."""
    model = as_model(model)
    columns = model.n_states + model.n_controls
    return {"exact": 1, "central": 2 * columns + 1, "forward": columns + 1}[
        resolve_difference(model, difference)]


@dataclass
class JacobianResult:
    J: np.ndarray  # (n + c, n + m)
    F: np.ndarray  # F(x0, Θ) = [x(τ) − x0; g − d]
    x_end: np.ndarray
    g: np.ndarray
    difference: str = "central"  # how it was computed ("exact", "central" or "forward")
    periods: int = 0  # the sampling intervals simulated to compute it

    def monodromy(self, n_states: int) -> np.ndarray:
        """Φ = ∂x(τ)/∂x0 = J_xx + I, the monodromy matrix of the sampling interval."""
        return _core.monodromy(self.J, n_states)


def jacobian_full(model, x0, controls, *, steps_per_period=None, samples_per_period=1,
                  difference="auto", rel_step=None, parallel=True,
                  threads=None, period: int = 0) -> JacobianResult:
    """:func:`jacobian` with the map's value at the base point and the cost of the call."""
    model = as_model(model)
    steps, samples = sampling(steps_per_period, samples_per_period)
    x0 = vector(x0, model.n_states, "x0")
    th = vector(controls, model.n_controls, "controls")
    difference = resolve_difference(model, difference)
    rel_step = None if rel_step is None else positive_float(rel_step, "rel_step")
    threads = _THREADS if threads is None else positive_int(threads, "threads")
    J, F, x1, g = _core.jacobian(model._core, x0, th, steps, samples, difference == "central",
                                 rel_step, not parallel, threads, difference == "exact",
                                 int(period))
    return JacobianResult(J, F, x1, g, difference, periods_per_jacobian(model, difference))


def jacobian(model, x0, controls, **kwargs) -> np.ndarray:
    """The Jacobian of F(x0, Θ) = [x(τ) − x0; g − d] with respect to [x0; Θ].

    By finite differences, columns integrated in parallel (rayon); step rule:
    h_j = s·max(|v_j|, 1), s = ∛ε (central) or √ε (forward), times ``rel_step`` if given.
    ``difference="exact"`` differentiates the discrete RK4 map itself (its discrete
    variational equations, with dual numbers for the built-in models): exact to round-off, no
    step, multipliers down to ~1e-15 resolved; chunks of columns run in parallel.

    Parameters
    ----------
    model, x0, controls
        The model, the initial state (n,) and the controls (m,).
    steps_per_period, samples_per_period : int, optional
    difference : {"auto", "exact", "central", "forward"}
        "auto" (default): exact when the model provides it (:func:`has_exact_jacobian`), else
        central differences.
    rel_step : float, optional
    parallel : bool
        False integrates the columns serially.
    threads : int, optional
        Thread count (default: :func:`set_threads` or all cores).
    period : int
        The caller's period number, named in the message of a divergence (0: none).

    Returns
    -------
    J : ndarray, shape (n + c, n + m)
    """
    return jacobian_full(model, x0, controls, **kwargs).J
