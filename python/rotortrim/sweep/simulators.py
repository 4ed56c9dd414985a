"""Sweeps over Simulators: a ``factory(**params) -> Simulator`` called afresh at every grid point,
the black-box trim (:func:`rotortrim.blackbox.trim_black_box`) or stabilization
(:func:`rotortrim.blackbox_stabilize.stabilize_black_box`) run on what it returns, and
:class:`SimulatorSource`, what the driver needs of such a sweep (the grid checked against the
factory's signature, the columns, the settings recorded in the file, the case arguments).

A Simulator's state is hidden: a chain's warm state is the converged controls of a trim alone
(passed as ``controls0`` to the next case), and there is no periodic orbit to analyse (no
"floquet" task; the identified multipliers stand in for the Floquet multipliers).

The factory travels to the workers with each case: by reference (``pickle``) to a local process
pool, so it must be a top-level function of an importable module there; by ``cloudpickle`` to
Dask, which also sends a lambda or a function of ``__main__``.
"""

from __future__ import annotations

import functools
import inspect
import itertools
import pickle
import time
from typing import Any

import numpy as np

from ..blackbox import trim_black_box
from ..blackbox_stabilize import stabilize_black_box
from ..errors import InputError, ParameterError
from ..simulator import check_simulator
from .grid import normalize_grid
from .tasks import as_json, one_line

#: The task functions of a Simulator sweep.
TASKS = {"trim": trim_black_box, "stabilize": stabilize_black_box}

#: The parameters of the task functions that are not the sweep's to pass (``controls0`` is: the
#: cold start of every chain).
_NOT_OPTIONS = {"sim", "x0", "progress"}

#: The result columns of each task (after the controls).
RESULT_COLUMNS = {
    "trim": ["max_multiplier", "order", "iterations", "periods", "periods_identify"],
    "stabilize": ["max_multiplier", "order", "closed_loop_radius", "observer_radius",
                  "final_periodicity", "iterations", "periods", "periods_identify"],
}


def factory_name(factory) -> str:
    """``module:qualname`` of a factory (of the wrapped function for a functools.partial)."""
    f = factory.func if isinstance(factory, functools.partial) else factory
    module = getattr(f, "__module__", None) or type(f).__module__
    qualname = getattr(f, "__qualname__", None) or type(f).__qualname__
    return f"{module}:{qualname}"


def factory_parameters(factory) -> tuple[list[str] | None, list[str]]:
    """(the keyword parameters a factory accepts — None: any, it takes ``**kwargs`` or has no
    signature to read —, those of them without a default)."""
    try:
        sig = inspect.signature(factory)
    except (TypeError, ValueError):
        return None, []
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    named = {n: p for n, p in sig.parameters.items() if p.kind in kinds}
    required = [n for n, p in named.items() if p.default is inspect.Parameter.empty]
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in sig.parameters.values()):
        return None, required
    return list(named), required


def _close(sim) -> None:
    """Release a simulator that holds resources (an FMU instance)."""
    close = getattr(sim, "close", None)
    if callable(close):
        close()


def _common(sim, res) -> dict[str, Any]:
    """The columns of a trim's or a stabilization's row: converged, the counts, the final
    controls, the largest multiplier modulus and the order of the last identification."""
    row: dict[str, Any] = {"converged": bool(res.converged), "iterations": res.periods_flown,
                           "periods": res.periods_identify + res.periods_flown,
                           "periods_identify": res.periods_identify}
    row.update(zip(sim.control_names, map(float, res.controls)))
    ident = res.identification  # None when the predictive route trimmed: no realization
    if ident is not None:
        mult = np.abs(np.asarray(ident.multipliers))
        row["max_multiplier"] = float(mult.max()) if mult.size else None
        row["order"] = int(ident.order)
    return row


def case_trim(sim, warm, opts):
    """The black-box trim of one simulator; the identified multipliers of its last
    identification. Returns (row, warm state or None)."""
    o = dict(opts)
    if warm is not None:
        o["controls0"] = warm["controls"]
    res = trim_black_box(sim, **o)
    row = _common(sim, res)
    if not res.converged:
        final = res.error_level[-1] if len(res.error_level) else float("nan")
        row["error"] = (f"TrimNotConverged: no black-box trim to {res.tol:g} in "
                        f"{res.periods_flown} flown periods (final error {final:.3e})")
        return row, None
    return row, {"controls": np.array(res.controls, dtype=float)}


def case_stabilize(sim, warm, opts):
    """The black-box stabilization of one simulator (no warm start: where a stabilization
    settles is not a starting point for the next); the multipliers are the open loop's as
    identified. Not settling within the periods is an outcome (converged False), not an
    error."""
    res = stabilize_black_box(sim, **opts)
    row = _common(sim, res)
    row.update(closed_loop_radius=float(res.spectral_radius_closed),
               observer_radius=float(res.spectral_radius_observer),
               final_periodicity=(float(res.periodicity[-1]) if len(res.periodicity)
                                  else None))
    return row, None


CASES = {"trim": case_trim, "stabilize": case_stabilize}


def run_simulator_case(factory, params: dict, task: str, opts: dict, warm, compare_cold: bool):
    """Build the simulator at ``params`` and run one case; never raises. Returns (row, warm
    state for the chain's next case or None). ``compare_cold`` runs the case again on a fresh
    simulator from the cold start (the first one has flown on)."""
    t0 = time.perf_counter()
    row: dict[str, Any] = {"start": "warm" if warm is not None else "cold"}
    state = None
    sim = None
    try:
        sim = check_simulator(factory(**params))
        if warm is not None and len(warm["controls"]) != len(sim.control_names):
            warm = None  # a neighbour with other controls: start cold
            row["start"] = "cold"
        out, state = CASES[task](sim, warm, opts)
        row.update(out)
        if compare_cold and warm is not None:
            fresh = check_simulator(factory(**params))
            try:
                cold, _ = CASES[task](fresh, None, opts)
            finally:
                _close(fresh)
            row["cold_periods"] = cold.get("periods")
    except Exception as exc:  # noqa: BLE001 - every failure becomes a row; the sweep goes on
        res = getattr(exc, "result", None)  # TrimNotConverged, SimulationDiverged, …
        if all(hasattr(res, a) for a in ("periods_flown", "periods_identify")):
            row["periods"] = res.periods_identify + res.periods_flown
        row.update(converged=False, error=one_line(exc))
        state = None
    finally:
        if sim is not None:
            try:
                _close(sim)
            except Exception as exc:  # noqa: BLE001 - a failed release is the case's error
                row.update(converged=False, error=row.get("error") or one_line(exc))
                state = None
    row["seconds"] = time.perf_counter() - t0
    return row, state


class SimulatorSource:
    """A sweep of ``factory(**params) -> Simulator``, as the driver sees it.

    Parameters
    ----------
    factory : callable
        Called with the grid's values as keywords at every grid point (and once here, at the
        first point that builds, for the controls' names).
    grid : dict
        Parameter name → values; the names must be keyword parameters of ``factory`` (any,
        when it takes ``**kwargs``).
    task : {"trim", "stabilize"}
        "trim": :func:`rotortrim.blackbox.trim_black_box`; "stabilize":
        :func:`rotortrim.blackbox_stabilize.stabilize_black_box` (``options`` go to it).
    options : dict
        The task's options (an unknown one is refused here).

    Raises
    ------
    InputError
        Task "floquet"; a factory parameter without default left out of the grid; a factory
        that fails at every grid point or returns no Simulator; an unknown option; for "trim" a
        simulator without trim constraints, for "stabilize" one without outputs or
        constraints.
    ParameterError
        Grid names that are not parameters of the factory (named, with the accepted ones).
    """

    run = staticmethod(run_simulator_case)

    def __init__(self, factory, grid: dict, task: str, options: dict):
        self.factory = factory
        self.label = factory_name(factory)
        if task == "floquet":
            raise InputError("task 'floquet' needs the model's state (a periodic orbit and its "
                             "monodromy), which a Simulator hides: sweep task='trim' or "
                             "'stabilize' (their max_multiplier column holds the identified "
                             "multipliers), or sweep the built-in model itself")
        if task not in TASKS:
            raise InputError(f"task {task!r} is not available for a Simulator; tasks: "
                             f"{', '.join(TASKS)}")
        self.task = task
        accepted, required = factory_parameters(factory)
        names = list(grid) if isinstance(grid, dict) else []
        if accepted is not None:
            unknown = [n for n in names if n not in accepted]
            if unknown:
                raise ParameterError(
                    f"grid parameter(s) {', '.join(map(repr, unknown))} are not parameters of "
                    f"the factory {self.label}; it accepts: {', '.join(accepted) or '(none)'}")
        self.grid = normalize_grid(grid, names)
        missing = [n for n in required if n not in self.grid]
        if missing:
            raise InputError(f"the factory {self.label} needs {', '.join(map(repr, missing))}, "
                             "which the grid does not give: add it to the grid, or give it a "
                             "default (functools.partial)")
        self.fixed: dict[str, float] = {}
        self.warm_starts = task == "trim"
        valid = set(inspect.signature(TASKS[task]).parameters) - _NOT_OPTIONS
        unknown = sorted(set(options) - valid)
        if unknown:
            raise InputError(f"unknown option(s) for task {task!r} on a Simulator: "
                             f"{', '.join(unknown)}; valid: {', '.join(sorted(valid))}")
        self.options = dict(options)
        self.control_names = self._probe()

    def _probe(self) -> list[str]:
        """The controls' names, from the simulator at the first grid point that builds."""
        first_error = None
        for values in itertools.product(*self.grid.values()):
            params = dict(zip(self.grid, values))
            try:
                sim = self.factory(**params)
            except Exception as exc:  # noqa: BLE001 - a bad point is a row; try the next
                first_error = first_error or (params, exc)
                continue
            try:
                check_simulator(sim)
                if self.task == "trim" and not len(sim.constraint_names):
                    raise InputError(f"the simulator of {self.label} has no trim constraints: "
                                     "nothing to trim (task='stabilize' needs outputs only)")
                if not len(sim.constraint_names) + len(sim.output_names):
                    raise InputError(f"the simulator of {self.label} has no outputs and no "
                                     "constraints: nothing to measure")
                controls = list(sim.control_names)
            finally:
                _close(sim)
            clash = sorted(set(controls) & (set(self.grid) | set(self._result_columns())))
            if clash:
                raise InputError(f"control name(s) {', '.join(clash)} of {self.label} clash "
                                 "with the sweep's columns")
            return controls
        params, exc = first_error
        raise InputError(f"the factory {self.label} failed at {params}: {one_line(exc)}") from exc

    def _result_columns(self) -> list[str]:
        return ["converged", *RESULT_COLUMNS[self.task], "cold_periods", "start", "seconds",
                "error"]

    def columns(self, compare_cold: bool) -> list[str]:
        """The swept parameters, ``converged``, the controls by name, ``max_multiplier`` (the
        largest |multiplier| identified), ``order``, for "stabilize" ``closed_loop_radius``,
        ``observer_radius`` and ``final_periodicity``, ``iterations`` (flown periods),
        ``periods`` (identification and flown: the cost), ``periods_identify``,
        [``cold_periods``], ``start``, ``seconds``, ``error``."""
        cols = list(self.grid) + ["converged"] + self.control_names + RESULT_COLUMNS[self.task]
        cols += ["cold_periods"] if compare_cold else []
        return cols + ["start", "seconds", "error"]

    def settings(self, version: str) -> dict:
        """The factory (``module:qualname``, with the arguments a functools.partial binds), the
        task, every option with its default, the package version."""
        values = {k: p.default for k, p in inspect.signature(TASKS[self.task]).parameters.items()
                  if k not in _NOT_OPTIONS}
        values.update(self.options)
        out = {"rotortrim": version, "factory": self.label, "task": self.task,
               "options": as_json(values)}
        if isinstance(self.factory, functools.partial):
            out["factory_arguments"] = as_json({"args": list(self.factory.args),
                                                "keywords": dict(self.factory.keywords)})
        return out

    def check_transport(self, backend: str, pool_workers: int) -> None:
        """Refuse, before anything runs, a factory that cannot travel to the workers: a local
        pool pickles it by reference, Dask with cloudpickle."""
        if pool_workers:
            how, dumps = f"the {pool_workers} worker processes of the local pool", pickle.dumps
        elif backend == "dask":
            try:
                import cloudpickle  # comes with dask.distributed
            except ImportError:  # pragma: no cover - the Dask backend says what to install
                return
            how, dumps = "the Dask workers", cloudpickle.dumps
        else:
            return
        try:
            dumps(self.factory)
        except Exception as exc:  # noqa: BLE001 - any pickling failure says the same
            raise InputError(f"the factory {self.label} cannot be sent to {how} "
                             f"({one_line(exc)}): make it a top-level function of an "
                             "importable module, or sweep with workers=1 or backend='dask' "
                             "(cloudpickle)") from None

    def case(self, params: dict, warm, compare_cold: bool, threads) -> tuple:
        """The arguments of :func:`run_simulator_case` (the Jacobian threads do not apply)."""
        return (self.factory, params, self.task, dict(self.options), warm, compare_cold)
