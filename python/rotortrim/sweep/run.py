"""The sweep driver: the cases of the grid, the file resumed, the chains submitted to a backend
and each finished case written before the chain's next case is submitted."""

from __future__ import annotations

import itertools
import os
import time
from typing import Any

from ..errors import InputError
from ..model import Model
from .backends import BACKENDS, make_backend, pool_size
from .grid import chains
from .progress import RichProgress, make_progress
from .simulators import SimulatorSource
from .store import SweepStore, file_format, package_version, row_key
from .table import SweepResult
from .tasks import TASKS, ModelSource, one_line


def failed(row: dict) -> bool:
    """A case that raised an error or did not converge."""
    return bool(row.get("error")) or not row.get("converged")


def source_of(model, grid: dict, task: str, options: dict):
    """What is swept: a built-in model (:class:`~rotortrim.sweep.tasks.ModelSource`) or a
    factory of Simulators (:class:`~rotortrim.sweep.simulators.SimulatorSource`)."""
    if isinstance(model, (str, Model)):
        return ModelSource(model, grid, task, options)
    if hasattr(model, "advance") and not isinstance(model, type):  # a class is a factory
        raise InputError(f"a sweep of a Simulator needs a factory(**params) -> Simulator that "
                         f"builds one per case, not one {type(model).__name__} (its hidden state "
                         "cannot be reset or sent to a worker)")
    if callable(model):
        return SimulatorSource(model, grid, task, options)
    raise TypeError(f"expected a model name, a rotortrim Model or a factory(**params) -> "
                    f"Simulator; found {type(model).__name__}")


def sweep(model, grid: dict, *, task: str = "trim", warm_start: bool = True,
          backend: str = "local", scheduler: str | None = None, workers: int | None = None,
          out=None, resume: bool = False, progress=None, continuation: str | None = None,
          compare_cold: bool = False, retry_failed: bool = False,
          **task_options) -> SweepResult:
    """Run ``task`` at every point of a parameter grid.

    Parameters
    ----------
    model : str, Model, or callable returning a Simulator
        A built-in model name, or a built-in :class:`Model` whose non-default parameters are kept
        fixed (derived parameters are derived afresh at each point unless set explicitly), or a
        factory ``factory(**params) -> Simulator`` called at every grid point
        (:mod:`rotortrim.sweep.simulators`): task "trim" by
        :func:`rotortrim.blackbox.trim_black_box` (the warm state its converged controls) or
        "stabilize" by :func:`rotortrim.blackbox_stabilize.stabilize_black_box`. A
        local pool of more than one worker needs a factory that pickles (a top-level function
        of an importable module); ``workers=1`` and Dask (cloudpickle) take a lambda too.
    grid : dict
        Parameter name → sequence of values; several parameters give their product (the first
        varies slowest in the table). For a factory: its keyword parameters.
    task : {"trim", "floquet", "stabilize"}
        "trim": :func:`rotortrim.trim` (the auto-pilot; ``task_options`` go to it) and the Floquet
        multipliers of the trimmed orbit. "floquet": the multipliers of the periodic orbit —
        trimmed first by Newton shooting to 1e-10 when the model has constraints (as
        ``rotortrim floquet``), else found by Newton on x at fixed ``controls`` (default 0);
        options ``controls``, ``x0``, ``trim``, ``method``, ``tol``, ``max_periods``,
        ``steps_per_period``, ``samples_per_period``. "stabilize": :func:`rotortrim.stabilize`
        (options go to it); the mode columns are those of the open-loop monodromy.
    warm_start : bool
        Continuation along grid lines (default True): each case starts from its converged
        predecessor's controls and orbit (trims and orbits; no effect on "stabilize").
    backend : {"local", "dask"}
        "local" (default): a process pool of ``workers`` (default: the usable cores; 1 runs in
        this process). "dask": a ``dask.distributed`` client on ``scheduler`` (an address), or on
        a LocalCluster of ``workers`` (default 2) single-threaded worker processes that the sweep
        starts and closes.
    out : path, optional
        A ``.csv`` or ``.parquet`` file (Parquet needs pyarrow), held under an exclusive lock for
        the whole run (a second writer gets :class:`~rotortrim.sweep.store.SweepFileLocked`); the
        settings that change results (the task's options with their defaults, the package
        version) are recorded in it; each row is written and fsync'd as its case finishes. An
        existing file is never overwritten: pass ``resume=True`` to continue it.
    resume : bool
        Skip the cases already in ``out`` (keyed by the swept parameter values); a line cut off
        by a kill is discarded and its case run again. The fixed parameters and the recorded
        settings must match.
    retry_failed : bool
        Resume ``out`` and run again the cases that failed or did not converge; their new rows
        replace the old ones.
    progress : None, bool or callable(done, total, row)
        None (default): a rich progress bar with ETA when stderr is a terminal, else silent.
    continuation : str, optional
        The grid parameter the chains run along (default: the first).
    compare_cold : bool
        Also run every warm-started case from a cold start, to measure the periods saved
        (column ``cold_periods``; summary ``periods_saved``).
    **task_options
        Passed to the task.

    Returns
    -------
    SweepResult
        Rows in grid order with the parameters, the trim controls (if any), ``converged``,
        ``max_multiplier`` (largest |Λ|), ``damping_<group>`` (least damping −Re ln(Λ)/τ of the
        modes labelled flap, lag, pitch, roll, … in 1/time) and ``multiplier_<group>``,
        ``iterations``, ``periods`` (simulated periods, Jacobians included), ``start``
        (cold/warm), ``seconds`` and ``error`` (None when fine). For a factory: the parameters,
        ``converged``, the controls, ``max_multiplier`` (largest |multiplier| of the last
        identification), ``order``, (stabilize: ``closed_loop_radius``, ``observer_radius``,
        ``final_periodicity``), ``iterations`` (flown periods), ``periods`` (identification
        and flown), ``periods_identify``, ``start``, ``seconds``, ``error``.

    Notes
    -----
    The local backend uses the ``spawn`` start method: a script that calls ``sweep`` with more
    than one worker must guard its entry point with ``if __name__ == "__main__":``. Worker
    processes set the Jacobian's threads to cores // workers (1 when every core has a worker).
    """
    if task not in TASKS:
        raise InputError(f"task must be one of {', '.join(TASKS)}; found {task!r}")
    if backend not in BACKENDS:
        raise InputError(f"backend must be 'local' or 'dask'; found {backend!r}")
    if scheduler is not None and backend != "dask":
        raise InputError("scheduler is only for backend='dask'")
    if workers is not None and (isinstance(workers, bool) or int(workers) != workers
                                or workers < 1):
        raise InputError(f"workers must be a positive integer; found {workers!r}")
    if (resume or retry_failed) and out is None:
        raise InputError(f"{'resume' if resume else 'retry_failed'}=True needs the sweep file: "
                         "pass out=")
    if out is not None:
        file_format(out)
    source = source_of(model, grid, task, task_options)
    grid, fixed = source.grid, source.fixed
    swept = list(grid)
    axis_name = continuation or swept[0]
    if axis_name not in grid:
        raise InputError(f"continuation parameter {axis_name!r} is not in the grid")
    cols = source.columns(compare_cold)

    # the cases
    shape = [len(v) for v in grid.values()]
    index = list(itertools.product(*[range(n) for n in shape]))
    source.check_transport(backend, pool_size(backend, workers, len(index)))

    def params_of(idx):
        return {**fixed, **{p: grid[p][i] for p, i in zip(swept, idx)}}

    def key_of(params):
        return tuple(float(params[p]) for p in swept)

    # the file
    done: dict[tuple, dict] = {}
    store = None
    if out is not None:
        store = SweepStore(out, cols, source.settings(package_version()),
                           resume=resume or retry_failed)
        try:
            for r in store.rows:
                for k, v in fixed.items():
                    if r.get(k) is None or float(r[k]) != v:
                        raise InputError(f"{store.path} was swept with {k}={r.get(k)}, not "
                                         f"{v}: resume with the same fixed parameters")
                if not (retry_failed and failed(r)):
                    done[row_key(r, swept)] = r
        except BaseException:
            store.close()
            raise

    grid_keys = {key_of(params_of(idx)) for idx in index}
    skipped = sum(1 for k in done if k in grid_keys)

    # the backend
    t_start = time.perf_counter()
    try:
        runner = make_backend(backend, scheduler, workers, len(index) - skipped)
    except BaseException:
        if store is not None:
            store.close()
        raise
    n_workers = runner.workers
    chain_list = chains(shape, swept.index(axis_name), warm_start and source.warm_starts,
                        n_workers)

    results: dict[tuple, dict] = {}
    stats = {"periods": 0, "warm_cases": 0, "cold_periods": 0, "warm_periods": 0,
             "failed": 0, "computed": 0}
    report = make_progress(progress, f"sweep {source.label} ({task})", len(index), skipped)
    finished = skipped

    def next_case(chain_state):
        chain, pos = chain_state["chain"], chain_state["pos"]
        while pos < len(chain) and key_of(params_of(chain[pos])) in done:
            pos += 1  # finished in an earlier run: the chain restarts cold after it
            chain_state["warm"] = None
        chain_state["pos"] = pos
        return None if pos >= len(chain) else chain[pos]

    pending: dict[Any, dict] = {}

    def submit(chain_state):
        idx = next_case(chain_state)
        if idx is None:
            return
        params = params_of(idx)
        fut = runner.submit(source.run, *source.case(params, chain_state["warm"],
                                                     compare_cold, runner.threads))
        pending[fut] = {"chain": chain_state, "idx": idx, "params": params}

    try:
        for chain in chain_list:
            submit({"chain": chain, "pos": 0, "warm": None})
        while pending:
            for fut in runner.wait_first(set(pending)):
                job = pending.pop(fut)
                try:
                    row, state = fut.result()
                except Exception as exc:  # noqa: BLE001 - a worker died or the cluster failed it
                    row = {"start": "warm" if job["chain"]["warm"] is not None else "cold",
                           "converged": False,
                           "error": one_line(exc) or "worker failed"}
                    state = None
                row = {**job["params"], **row}
                results[key_of(job["params"])] = row
                if store is not None:
                    store.write(row)
                finished += 1
                _tally(stats, row)
                if report is not None:
                    report(finished, len(index), row)
                cs = job["chain"]
                cs["pos"] += 1
                cs["warm"] = state if state is not None else cs["warm"]
                submit(cs)
        if store is not None:
            store.finish()
    finally:
        try:
            runner.close()
        finally:
            if store is not None:
                store.close()
            if isinstance(report, RichProgress):
                report.close()

    rows = []
    for idx in index:
        key = key_of(params_of(idx))
        r = results.get(key) or done.get(key)
        if r is not None:
            rows.append({c: r.get(c) for c in cols})
    summary = {
        "cases": len(index), "computed": stats["computed"], "skipped": skipped,
        "failed": sum(1 for r in rows if r.get("error")),
        "not_converged": sum(1 for r in rows if failed(r)), "periods": stats["periods"],
        "warm_cases": stats["warm_cases"], "seconds": time.perf_counter() - t_start,
        "backend": backend, "workers": n_workers, "chains": len(chain_list),
    }
    if compare_cold:
        summary["warm_periods_of_warm_cases"] = stats["warm_periods"]
        summary["cold_periods_of_warm_cases"] = stats["cold_periods"]
        summary["periods_saved"] = stats["cold_periods"] - stats["warm_periods"]
    return SweepResult(rows, cols, swept + list(fixed), swept, summary,
                       None if out is None else os.fspath(out))


def _tally(stats, row):
    stats["computed"] += 1
    stats["periods"] += int(row.get("periods") or 0)
    if row.get("error"):
        stats["failed"] += 1
    if row.get("start") == "warm":
        stats["warm_cases"] += 1
        if row.get("cold_periods") is not None and row.get("periods") is not None:
            stats["cold_periods"] += int(row["cold_periods"])
            stats["warm_periods"] += int(row["periods"])
