"""What runs at one grid point of a built-in model: the model rebuilt from its name and
parameters, then a trim, a Floquet analysis or a stabilization, reduced to one row of the table;
the warm state a chain's next case starts from; and :class:`ModelSource`, what the driver needs
of such a sweep (its grid, columns, settings and case arguments). The same for a Simulator
factory: :mod:`rotortrim.sweep.simulators`."""

from __future__ import annotations

import inspect
import os
import time
from typing import Any

import numpy as np

from .. import models
from ..autopilot import trim
from ..errors import InputError, TrimNotConverged
from ..floquet import floquet_of_monodromy, shoot_orbit
from ..jacobian import jacobian_full, periods_per_jacobian, set_threads
from ..stabilize import stabilize
from .grid import check_ranges, model_info, model_spec, normalize_grid

TASKS = ("trim", "floquet", "stabilize")

#: The options of the "floquet" task.
FLOQUET_OPTIONS = {"controls", "x0", "trim", "method", "tol", "max_periods", "steps_per_period",
                   "samples_per_period"}


def groups(model) -> list[str]:
    """The mode groups of a model (flap, lag, pitch, …), in order of first appearance."""
    return list(dict.fromkeys(getattr(model, "state_groups")))


def mode_columns(fl, names: list[str]) -> dict:
    """The largest multiplier modulus, and per group of labelled modes the least damping
    (−Re η, 1/time) and the largest |Λ|."""
    row: dict[str, Any] = {"max_multiplier": fl.spectral_radius}
    damping, modulus = fl.damping, fl.modulus
    for g in names:
        sel = [k for k, lab in enumerate(fl.labels) if lab == g]
        row[f"damping_{g}"] = float(min(damping[k] for k in sel)) if sel else None
        row[f"multiplier_{g}"] = float(max(modulus[k] for k in sel)) if sel else None
    return row


def _floquet(model, phi, interval):
    return floquet_of_monodromy(phi, interval, model.state_names, groups=model.state_groups,
                                rate_unit=model.rate_unit)


def case_trim(model, warm, opts):
    """The auto-pilot trim and the Floquet multipliers of the trimmed orbit."""
    o = dict(opts)
    if warm is not None:
        o["controls0"], o["x0"] = warm["controls"], warm["x0"]
    res = trim(model, **o)
    row = {"iterations": res.iterations, "periods": res.periods_simulated,
           "converged": bool(res.converged)}
    row.update(zip(model.control_names, map(float, res.controls)))
    state = None
    if res.converged:
        if res.floquet is not None:
            row.update(mode_columns(res.floquet, groups(model)))
        state = {"controls": res.controls.copy(), "x0": res.x0.copy()}
    else:
        row["error"] = (f"TrimNotConverged: no trim to {res.tol:g} in {res.iterations} "
                        f"{'periods' if res.method == 'autopilot' else 'iterations'} "
                        f"(final error {res.error_level[-1]:.3e})")
    return row, state


def case_floquet(model, warm, opts):
    """Floquet multipliers of the periodic orbit: trimmed by Newton first when the model has
    constraints, else found by Newton shooting on x at fixed controls."""
    o = dict(opts)
    sampling = {k: o.pop(k) for k in ("steps_per_period", "samples_per_period") if k in o}
    samples = sampling.get("samples_per_period", 1) or 1
    n, m = model.n_states, model.n_controls
    do_trim = o.pop("trim", True) and model.n_constraints > 0
    tol = o.pop("tol", 1e-10 if do_trim else 1e-11)
    max_iter = o.pop("max_periods", 50 if do_trim else 30)
    controls = o.pop("controls", None)
    x0 = o.pop("x0", None)
    method = o.pop("method", "newton")
    row: dict[str, Any] = {}
    if do_trim:
        res = trim(model, method=method, tol=tol, max_periods=max_iter,
                   controls0=warm["controls"] if warm else controls,
                   x0=warm["x0"] if warm else x0, **sampling, floquet=False)
        row.update(zip(model.control_names, map(float, res.controls)))
        row["iterations"] = res.iterations
        periods = res.periods_simulated
        if not res.converged:
            row.update(periods=periods, converged=False,
                       error=f"TrimNotConverged: no trim to {tol:g} in {res.iterations} "
                             f"{'periods' if method == 'autopilot' else 'iterations'} before "
                             f"the Floquet analysis (final error {res.error_level[-1]:.3e})")
            return row, None
        theta, x = res.controls, res.x0
        jr = jacobian_full(model, x, theta, **sampling)
        periods += jr.periods
    else:
        # Newton shooting on x for the periodic orbit at fixed controls; the last Jacobian is
        # the monodromy of the orbit.
        theta = np.zeros(m) if controls is None else np.asarray(controls, dtype=float)
        x = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
        if warm is not None:
            x = warm["x0"]
        try:
            x, jr, periods = shoot_orbit(model, theta, x, tol=tol, max_iter=max_iter, **sampling)
        except TrimNotConverged:
            row.update(periods=max_iter * periods_per_jacobian(model, "auto"),
                       converged=False, iterations=max_iter,
                       error=f"TrimNotConverged: no periodic orbit within {max_iter} Newton "
                             "iterations")
            return row, None
        row["iterations"] = periods // jr.periods
    fl = _floquet(model, jr.monodromy(n), model.period / samples)
    row.update(mode_columns(fl, groups(model)))
    row.update(periods=periods, converged=True)
    return row, {"controls": np.array(theta, dtype=float), "x0": np.array(x, dtype=float)}


def case_stabilize(model, warm, opts):
    """The stabilization loop; the mode columns are those of the open-loop monodromy."""
    res = stabilize(model, **opts)
    samples = opts.get("samples_per_period", 1) or 1
    fl = _floquet(model, res.A, model.period / samples)
    row = mode_columns(fl, groups(model))
    row.update(converged=bool(res.converged), iterations=res.periods,
               periods=res.periods + res.extra["periods_jacobian"],
               closed_loop_radius=res.spectral_radius_closed,
               observer_radius=res.spectral_radius_observer,
               final_periodicity=float(res.periodicity[-1]))
    # not settling within the periods is an outcome (converged False), not an error
    return row, None


CASES = {"trim": case_trim, "floquet": case_floquet, "stabilize": case_stabilize}


def one_line(exc: BaseException) -> str:
    """``ExceptionType: first line of the message``."""
    msg = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {msg[0] if msg else ''}".rstrip(": ")


def compatible(warm: dict, model) -> bool:
    """Whether a neighbour's warm state fits ``model`` (as many states and controls)."""
    return (len(warm["x0"]) == model.n_states and len(warm["controls"]) == model.n_controls)


def run_case(name: str, variant: str, params: dict, task: str, opts: dict, warm,
             compare_cold: bool, threads):
    """Run one case; never raises. Returns (row, warm state for the chain's next case or None)."""
    if threads is not None:
        set_threads(threads)
    t0 = time.perf_counter()
    row: dict[str, Any] = {"start": "warm" if warm is not None else "cold"}
    state = None
    try:
        model = models.get(name, constraints=variant or None, **params)
        if warm is not None and not compatible(warm, model):
            warm = None  # e.g. a neighbour with another number of blades: start cold
            row["start"] = "cold"
        out, state = CASES[task](model, warm, opts)
        row.update(out)
        if compare_cold and warm is not None:
            cold, _ = CASES[task](model, None, opts)
            row["cold_periods"] = cold.get("periods")
    except Exception as exc:  # noqa: BLE001 - every failure becomes a row; the sweep goes on
        if isinstance(exc, TrimNotConverged) and exc.result is not None:
            row["periods"] = exc.result.periods_simulated
        row.update(converged=False, error=one_line(exc))
        state = None
    row["seconds"] = time.perf_counter() - t0
    return row, state


def check_options(task: str, options: dict) -> None:
    """Refuse an unknown task option before any case runs (it would fail every case)."""
    if task == "floquet":
        valid = FLOQUET_OPTIONS
    else:
        fn = trim if task == "trim" else stabilize
        valid = set(inspect.signature(fn).parameters) - {"model", "progress"}
    unknown = sorted(set(options) - valid)
    if unknown:
        raise InputError(f"unknown option(s) for task {task!r}: {', '.join(unknown)}; valid: "
                         f"{', '.join(sorted(valid))}")


def as_json(v):
    """A task option as JSON (arrays as lists, paths as str, anything else unknown by its
    ``repr``)."""
    if isinstance(v, os.PathLike):
        return os.fspath(v)
    if isinstance(v, dict):
        return {str(k): as_json(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [as_json(x) for x in np.asarray(v, dtype=object).tolist()]
    if isinstance(v, np.generic):
        return v.item()
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return repr(v)


def settings(name: str, variant: str, task: str, options: dict, version: str) -> dict:
    """What changes a sweep's results besides its parameters, as recorded in its file: the
    model and constraint set, the task, every option of the task (given, or its default:
    steps, tol, method, measure, difference, …) and the package version."""
    if task == "floquet":
        values: dict[str, Any] = dict.fromkeys(sorted(FLOQUET_OPTIONS))  # None: the task's default
    else:
        fn = trim if task == "trim" else stabilize
        values = {k: p.default for k, p in inspect.signature(fn).parameters.items()
                  if k not in ("model", "progress")}
    values.update(options)
    return {"rotortrim": version, "model": name, "constraints": variant, "task": task,
            "options": as_json(values)}


def probe(name, variant, fixed, grid):
    """The model at the first grid point (for its dimensions), or None if that point is bad."""
    try:
        return models.get(name, constraints=variant or None,
                          **{**fixed, **{p: v[0] for p, v in grid.items()}})
    except (ValueError, FloatingPointError):
        return None


def columns(name, variant, fixed, grid, task, compare_cold) -> list[str]:
    """The columns of the table: parameters, ``converged``, the mode columns, the controls of
    tasks that trim, the stabilization's radii, the counts, ``start``, ``seconds``, ``error``."""
    try:
        m = models.get(name, constraints=variant or None, **fixed)
    except ValueError:
        m = probe(name, variant, fixed, grid)
        if m is None:
            raise
    names = groups(m)
    cols = list(grid) + list(fixed) + ["converged", "max_multiplier"]
    cols += [f"damping_{g}" for g in names] + [f"multiplier_{g}" for g in names]
    if task == "trim" or (task == "floquet" and m.n_constraints > 0):
        cols += [c for c in m.control_names if c not in cols]
    if task == "stabilize":
        cols += ["closed_loop_radius", "observer_radius", "final_periodicity"]
    cols += ["iterations", "periods"] + (["cold_periods"] if compare_cold else [])
    cols += ["start", "seconds", "error"]
    return cols


class ModelSource:
    """A sweep of a built-in model, as the driver sees it: the checked grid, the fixed
    parameters, the table's columns, the settings recorded in the file and the arguments of
    each case (:func:`run_case`, run where the backend puts it, by model name and parameters).

    Parameters
    ----------
    model : str or Model
        A built-in model's name, or a built-in model whose non-default parameters stay fixed.
    grid : dict
        Parameter name → values (checked against the model's parameter table).
    task : {"trim", "floquet", "stabilize"}
    options : dict
        The task's options (an unknown one is refused here).
    """

    run = staticmethod(run_case)

    def __init__(self, model, grid: dict, task: str, options: dict):
        name, variant, fixed = model_spec(model)
        info = model_info(name)
        self.grid = normalize_grid(grid, [p.name for p in info.parameters])
        check_ranges(self.grid, info)
        self.name, self.variant, self.task = name, variant, task
        self.label = name
        self.fixed = {k: v for k, v in fixed.items() if k not in self.grid}
        #: whether a chain's next case starts from its predecessor (not for "stabilize")
        self.warm_starts = task != "stabilize"
        if task in ("trim", "stabilize"):
            first = probe(name, variant, self.fixed, self.grid)
            if task == "trim" and first is not None and first.n_constraints == 0:
                raise InputError(f"model '{name}' has no trim constraints: use task='floquet' "
                                 "or 'stabilize'")
        check_options(task, options)
        self.options = dict(options)

    def columns(self, compare_cold: bool) -> list[str]:
        return columns(self.name, self.variant, self.fixed, self.grid, self.task, compare_cold)

    def settings(self, version: str) -> dict:
        return settings(self.name, self.variant, self.task, self.options, version)

    def check_transport(self, backend: str, pool_workers: int) -> None:
        """Cases travel as the model's name and parameters: always possible."""

    def case(self, params: dict, warm, compare_cold: bool, threads) -> tuple:
        """The arguments of :func:`run_case` for the case at ``params``."""
        return (self.name, self.variant, params, self.task, dict(self.options), warm,
                compare_cold, threads)
