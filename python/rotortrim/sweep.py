"""Parameter sweeps and stability maps: many trims or Floquet analyses over a grid of parameters,
in parallel on one machine or on a Dask cluster, each result written to disk as it finishes.

>>> import rotortrim
>>> res = rotortrim.sweep("flap", {"mu": [0.0, 0.1, 0.2]}, task="trim", workers=1)
>>> [round(r["mu"], 1) for r in res.rows], all(r["converged"] for r in res.rows)
([0.0, 0.1, 0.2], True)

Design
------
* **Cases and chains.** The grid is the product of the swept values (first parameter slowest).
  With ``warm_start`` the cases are strung into *chains*, the lines of the grid along one
  parameter (``continuation``, default the first): each case of a chain starts from its
  converged predecessor's controls and periodic orbit. Chains run in parallel, the cases of a
  chain one after another; when there are fewer lines than workers, lines are cut into
  contiguous segments so that every worker has one (each segment's first case starts cold).
* **Scheduling.** The driver in the calling process submits the first case of every chain and,
  as each case comes back, writes its row and submits the chain's next case with the warm
  state. The same loop serves the local process pool (``concurrent.futures``, ``spawn``
  context) and a ``dask.distributed`` client.
* **Losing nothing.** Only the calling process writes the file: one CSV line per finished case,
  flushed and ``fsync``'d, so a kill loses at most the cases in flight. ``resume=True`` cuts a
  truncated last line, keys the finished rows by their swept parameter values and skips them.
* **Failures are rows.** Any exception in a case (a bad parameter value, a diverging simulation,
  a trim that does not converge, a worker process that dies) becomes a row with ``converged``
  False and the one-line ``error``; the sweep goes on.
"""

from __future__ import annotations

import csv
import itertools
import math
import os
import sys
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import InputError, ParameterError, TrimNotConverged

TASKS = ("trim", "floquet", "stabilize")
BACKENDS = ("local", "dask")

#: Columns that hold text, not numbers, in a sweep file.
_TEXT_COLUMNS = {"error", "start"}


# --------------------------------------------------------------------------------------------
# the result table


@dataclass
class SweepResult:
    """The table of a sweep: one row (a dict) per case, in grid order.

    Attributes
    ----------
    rows : list of dict
        Column name → value; a missing value (a failed case, a mode group absent) is None.
    columns : list of str
        The column order of the file: the parameters first, then ``converged`` and the outputs.
    parameters : list of str
        The parameter columns (swept, then fixed).
    swept : list of str
        The swept parameters, in grid order.
    summary : dict
        Counts and timings of the run: ``cases``, ``computed``, ``skipped`` (already in the file on
        resume), ``failed``, ``periods`` (simulated periods of the computed cases), ``warm_cases``,
        ``cold_periods_of_warm_cases`` and ``periods_saved`` (with ``compare_cold``),
        ``seconds``, ``backend``, ``workers``.
    out : str or None
        The file the rows were written to.
    """

    rows: list[dict]
    columns: list[str]
    parameters: list[str] = field(default_factory=list)
    swept: list[str] = field(default_factory=list)
    summary: dict = field(default_factory=dict)
    out: str | None = None

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self):
        return iter(self.rows)

    def __getitem__(self, i):
        return self.rows[i]

    def column(self, name: str) -> np.ndarray:
        """One column as an array (numbers as float with None → NaN; text as objects)."""
        if name not in self.columns:
            raise ParameterError(f"no column {name!r}; columns are: {', '.join(self.columns)}")
        vals = [r.get(name) for r in self.rows]
        if name in _TEXT_COLUMNS:
            return np.array(vals, dtype=object)
        return np.array([np.nan if v is None else float(v) for v in vals])

    def failed(self) -> list[dict]:
        """The rows whose case raised an error."""
        return [r for r in self.rows if r.get("error")]

    def bands(self, y: str = "max_multiplier", level: float = 1.0, param: str | None = None):
        """Intervals of a one-parameter sweep where ``y`` > ``level`` (unstable where |Λ| > 1).

        Returns a list of (low, high) with each edge found by linear interpolation between the
        neighbouring grid points (None where the band reaches the end of the grid).
        """
        param = param or (self.swept[0] if len(self.swept) == 1 else None)
        if param is None:
            raise InputError("bands() needs a one-parameter sweep, or name the parameter")
        x = self.column(param)
        v = self.column(y)
        order = np.argsort(x, kind="stable")
        return _band_scan(x[order], v[order], level)

    def to_csv(self, path) -> None:
        """Write the table to ``path`` (CSV, the same format as a sweep's ``out`` file)."""
        with open(path, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(self.columns)
            for r in self.rows:
                w.writerow([_fmt(r.get(c)) for c in self.columns])

    def to_dicts(self) -> list[dict]:
        return [dict(r) for r in self.rows]

    def plot(self, path=None, *, y: str = "max_multiplier", **kw):
        """A line plot (one swept parameter) or a heat map (two), with |Λ| = 1 marked."""
        from .plotting import plot_sweep

        return plot_sweep(self, path, y=y, **kw)


def _cross(x0, v0, x1, v1, level):
    if not (np.isfinite(v0) and np.isfinite(v1)) or v1 == v0:
        return float(x1)
    return float(x0 + (level - v0) * (x1 - x0) / (v1 - v0))


def _band_scan(x, v, level):
    out = []
    lo = "none"
    for i in range(len(x)):
        above = bool(np.isfinite(v[i]) and v[i] > level)
        if above and lo == "none":
            lo = None if i == 0 else _cross(x[i - 1], v[i - 1], x[i], v[i], level)
        elif not above and lo != "none":
            out.append((lo, _cross(x[i - 1], v[i - 1], x[i], v[i], level)))
            lo = "none"
    if lo != "none":
        out.append((lo, None))
    return out


# --------------------------------------------------------------------------------------------
# reading and writing sweep files


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "True" if v else "False"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v).replace("\r", " ").replace("\n", " ")


def _parse(name: str, s: str):
    if s == "":
        return None
    if name in _TEXT_COLUMNS:
        return s
    if s in ("True", "False"):
        return s == "True"
    try:
        return int(s)
    except ValueError:
        pass
    try:
        return float(s)
    except ValueError:
        return s


def _check_format(path) -> None:
    p = os.fspath(path)
    if p.lower().endswith(".csv"):
        return
    if p.lower().endswith(".parquet"):
        raise InputError(f"{p}: Parquet output is not supported (it cannot be appended row by "
                         "row); use a .csv file")
    raise InputError(f"{p}: the sweep file's format follows its ending; supported: .csv")


def _read_rows(path, *, repair: bool) -> tuple[list[str], list[dict]]:
    """Header and rows of a sweep file. A last line cut short by a kill (no newline, or too few
    fields) is dropped, and with ``repair`` cut off the file so that appending continues it."""
    with open(path, "rb") as fh:
        data = fh.read()
    keep = data.rfind(b"\n") + 1  # complete lines only; 0 when even the header is torn
    header: list[str] = []
    rows = []
    pos = 0
    lines = data[:keep].split(b"\n")[:-1]
    for k, raw in enumerate(lines, start=1):
        line_start, pos = pos, pos + len(raw) + 1
        fields = next(csv.reader([raw.decode("utf-8", errors="replace").rstrip("\r")]), [])
        if k == 1:
            header = fields
            continue
        if len(fields) != len(header):
            if k == len(lines):  # a torn last line
                keep = line_start
                break
            raise InputError(f"{path}: line {k} has {len(fields)} fields, the header "
                             f"{len(header)}; not a sweep file or edited by hand")
        rows.append({c: _parse(c, v) for c, v in zip(header, fields)})
    if repair and keep != len(data):
        with open(path, "r+b") as fh:
            fh.truncate(keep)
            fh.flush()
            os.fsync(fh.fileno())
        if keep == 0:
            header = []
    return header, rows


def read_sweep(path) -> SweepResult:
    """Read a sweep file (CSV) back into a :class:`SweepResult`.

    The parameter columns are those before ``converged``; the swept ones are those of them that
    take more than one value.
    """
    _check_format(path)
    header, rows = _read_rows(path, repair=False)
    if "converged" not in header:
        raise InputError(f"{path}: not a rotortrim sweep file (no 'converged' column)")
    params = header[: header.index("converged")]
    swept = [p for p in params if len({r.get(p) for r in rows}) > 1]
    return SweepResult(rows, header, params, swept, {}, os.fspath(path))


class _CsvLog:
    """Append rows to a CSV file, each flushed and fsync'd before the next case is accepted."""

    def __init__(self, path, columns: list[str], fresh: bool):
        self.path = os.fspath(path)
        self.columns = columns
        new = fresh or not os.path.exists(self.path) or os.path.getsize(self.path) == 0
        self._fh = open(self.path, "w" if new else "a", newline="",  # noqa: SIM115
                        encoding="utf-8")
        self._w = csv.writer(self._fh, lineterminator="\n")
        if new:
            self._w.writerow(columns)
            self._sync()
            _fsync_dir(self.path)

    def write(self, row: dict) -> None:
        self._w.writerow([_fmt(row.get(c)) for c in self.columns])
        self._sync()

    def _sync(self):
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self):
        if not self._fh.closed:
            self._fh.close()


def _fsync_dir(path: str) -> None:
    try:
        fd = os.open(os.path.dirname(os.path.abspath(path)), os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. Windows
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


# --------------------------------------------------------------------------------------------
# the model and the grid


def _model_spec(model) -> tuple[str, str, dict[str, float]]:
    """(name, constraint set, the explicitly fixed parameters) of a model or model name.

    A :class:`Model` carries every parameter after defaults and derived values. Those that differ
    from the defaults are kept fixed; a derived parameter (e.g. the flap model's inflow ``lam``)
    is kept only if it differs from the value the model derives from the others, so that it is
    derived afresh at each grid point otherwise.
    """
    from . import models
    from .model import Model

    if isinstance(model, str):
        info = _info(model)
        return info.name, "", {}
    if not isinstance(model, Model):
        raise TypeError(f"expected a rotortrim Model or a model name, found {type(model).__name__}")
    if model.name not in models.names():
        raise InputError(f"model {model.name!r} is not built in; sweeps need a built-in model "
                         "(cases travel to worker processes by name and parameters)")
    info = _info(model.name)
    values = model.parameters
    fixed = {}
    for p in info.parameters:
        if p.default is not None and p.name in values and values[p.name] != p.default:
            fixed[p.name] = float(values[p.name])
    derived = [p.name for p in info.parameters if p.default is None and p.name in values]
    for name in derived:  # in table order: a later one may be derived from an earlier one
        base = models.get(model.name, constraints=model.variant or None, **fixed).parameters
        if not math.isclose(values[name], base[name], rel_tol=1e-14, abs_tol=1e-300):
            fixed[name] = float(values[name])
    order = [p.name for p in info.parameters]
    return model.name, model.variant, {k: fixed[k] for k in order if k in fixed}


def _info(name: str):
    from . import models

    for info in models.catalogue():
        if info.name == name:
            return info
    raise ParameterError(f"unknown model {name!r}; built-in models are: "
                         f"{', '.join(models.names())}")


def _normalize_grid(grid, valid: list[str]) -> dict[str, list[float]]:
    if not isinstance(grid, dict) or not grid:
        raise InputError("grid must be a non-empty dict: parameter name → sequence of values")
    out = {}
    for name, values in grid.items():
        if name not in valid:
            raise ParameterError(f"unknown parameter {name!r} in the grid; valid parameters: "
                                 f"{', '.join(valid)}")
        if isinstance(values, (str, bytes)):
            raise InputError(f"grid values of {name!r} must be numbers, found {values!r}")
        try:
            vals = [float(v) for v in np.atleast_1d(np.asarray(values, dtype=float))]
        except (TypeError, ValueError):
            raise InputError(f"grid values of {name!r} must be numbers") from None
        if not vals:
            raise InputError(f"grid values of {name!r} are empty")
        if len(set(vals)) != len(vals):
            raise InputError(f"grid values of {name!r} repeat a value")
        out[name] = vals
    return out


def _chains(shape: list[int], axis: int, warm: bool, workers: int) -> list[list[tuple]]:
    """Index tuples of the cases grouped into chains (grid lines along ``axis``)."""
    if not warm:
        return [[idx] for idx in itertools.product(*[range(n) for n in shape])]
    others = [range(n) if k != axis else [None] for k, n in enumerate(shape)]
    lines = []
    for base in itertools.product(*others):
        lines.append([tuple(i if k == axis else base[k] for k in range(len(shape)))
                      for i in range(shape[axis])])
    pieces = max(1, min(shape[axis], math.ceil(workers / len(lines))))
    chains = []
    for line in lines:
        for part in np.array_split(np.arange(len(line)), pieces):
            if len(part):
                chains.append([line[i] for i in part])
    return chains


# --------------------------------------------------------------------------------------------
# one case (runs in a worker)


def _groups(state_names: list[str]) -> list[str]:
    from .floquet import GROUP_LABELS, _stem

    out = []
    for n in state_names:
        g = GROUP_LABELS.get(_stem(n), _stem(n))
        if g not in out:
            out.append(g)
    return out


def _mode_columns(fl, groups: list[str]) -> dict:
    """The largest multiplier modulus, and per group of labelled modes the least damping
    (−Re η, 1/time) and the largest |Λ|."""
    row: dict[str, Any] = {"max_multiplier": fl.spectral_radius}
    damping, modulus = fl.damping, fl.modulus
    for g in groups:
        sel = [k for k, lab in enumerate(fl.labels) if lab == g]
        row[f"damping_{g}"] = float(min(damping[k] for k in sel)) if sel else None
        row[f"multiplier_{g}"] = float(max(modulus[k] for k in sel)) if sel else None
    return row


def _jac_periods(model) -> int:
    return 2 * (model.n_states + model.n_controls) + 1


def _case_trim(model, warm, opts):
    from .autopilot import trim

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
            row.update(_mode_columns(res.floquet, _groups(model.state_names)))
        state = {"controls": res.controls.copy(), "x0": res.x0.copy()}
    else:
        row["error"] = (f"TrimNotConverged: no trim to {res.tol:g} in {res.iterations} "
                        f"{'periods' if res.method == 'autopilot' else 'iterations'} "
                        f"(final error {res.error_level[-1]:.3e})")
    return row, state


def _case_floquet(model, warm, opts):
    from .autopilot import trim
    from .floquet import floquet_of_monodromy
    from .simulate import jacobian_full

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
        periods += _jac_periods(model)
    else:
        # Newton shooting on x for the periodic orbit at fixed controls; the last Jacobian is
        # the monodromy of the orbit.
        theta = np.zeros(m) if controls is None else np.asarray(controls, dtype=float)
        x = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
        if warm is not None:
            x = warm["x0"]
        periods = 0
        for it in range(1, max_iter + 1):
            jr = jacobian_full(model, x, theta, **sampling)
            periods += _jac_periods(model)
            r = jr.F[:n]
            if np.max(np.abs(r), initial=0.0) < tol * max(1.0, np.max(np.abs(x), initial=0.0)):
                break
            x = x - np.linalg.solve(jr.J[:n, :n], r)
        else:
            row.update(periods=periods, converged=False, iterations=max_iter,
                       error=f"TrimNotConverged: no periodic orbit within {max_iter} Newton "
                             "iterations")
            return row, None
        row["iterations"] = it
    fl = floquet_of_monodromy(jr.J[:n, :n] + np.eye(n), model.period / samples,
                              model.state_names)
    row.update(_mode_columns(fl, _groups(model.state_names)))
    row.update(periods=periods, converged=True)
    return row, {"controls": np.array(theta, dtype=float), "x0": np.array(x, dtype=float)}


def _case_stabilize(model, warm, opts):
    from .floquet import floquet_of_monodromy
    from .stabilize import stabilize

    res = stabilize(model, **opts)
    samples = opts.get("samples_per_period", 1) or 1
    fl = floquet_of_monodromy(res.A, model.period / samples, model.state_names)
    row = _mode_columns(fl, _groups(model.state_names))
    row.update(converged=bool(res.converged), iterations=res.periods,
               periods=res.periods + _jac_periods(model),
               closed_loop_radius=res.spectral_radius_closed,
               observer_radius=res.spectral_radius_observer,
               final_periodicity=float(res.periodicity[-1]))
    # not settling within the periods is an outcome (converged False), not an error
    return row, None


_CASES = {"trim": _case_trim, "floquet": _case_floquet, "stabilize": _case_stabilize}


def _one_line(exc: BaseException) -> str:
    msg = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {msg[0] if msg else ''}".rstrip(": ")


def _run_case(name: str, variant: str, params: dict, task: str, opts: dict, warm,
              compare_cold: bool, threads):
    """Run one case; never raises. Returns (row, warm state for the chain's next case or None)."""
    from . import models
    from .simulate import set_threads

    if threads is not None:
        set_threads(threads)
    t0 = time.perf_counter()
    row: dict[str, Any] = {"start": "warm" if warm is not None else "cold"}
    state = None
    try:
        model = models.get(name, constraints=variant or None, **params)
        out, state = _CASES[task](model, warm, opts)
        row.update(out)
        if compare_cold and warm is not None:
            cold, _ = _CASES[task](model, None, opts)
            row["cold_periods"] = cold.get("periods")
    except Exception as exc:  # noqa: BLE001 - every failure becomes a row; the sweep goes on
        if isinstance(exc, TrimNotConverged) and exc.result is not None:
            row["periods"] = exc.result.periods_simulated
        row.update(converged=False, error=_one_line(exc))
        state = None
    row["seconds"] = time.perf_counter() - t0
    return row, state


def _worker_init(parent_pid: int) -> None:
    """Worker processes ignore Ctrl-C (the driver handles it) and exit when the driver dies, e.g.
    by SIGKILL, instead of lingering as orphans."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch():
        while True:
            if os.getppid() != parent_pid:
                os._exit(0)
            time.sleep(0.5)

    threading.Thread(target=watch, daemon=True, name="rotortrim-parent-watch").start()


# --------------------------------------------------------------------------------------------
# backends: submit(args) -> future; wait_first(futures) -> done set


class _Serial:
    """In-process, one case at a time (workers=1): no pool, the Jacobian uses every core."""

    threads = None

    def submit(self, *args):
        from concurrent.futures import Future

        f: Future = Future()
        f.set_result(_run_case(*args))
        return f

    @staticmethod
    def wait_first(pending):
        return set(pending)

    def close(self):
        pass


class _LocalPool:
    def __init__(self, workers: int):
        import multiprocessing

        self.workers = workers
        self.threads = max(1, (_cpu_count() // workers))
        self._ctx = multiprocessing.get_context("spawn")
        self._new()

    def _new(self):
        from concurrent.futures import ProcessPoolExecutor

        self.ex = ProcessPoolExecutor(max_workers=self.workers, mp_context=self._ctx,
                                      initializer=_worker_init, initargs=(os.getpid(),))

    def submit(self, *args):
        from concurrent.futures.process import BrokenProcessPool

        try:
            return self.ex.submit(_run_case, *args)
        except BrokenProcessPool:
            self.ex.shutdown(wait=False, cancel_futures=True)
            self._new()
            return self.ex.submit(_run_case, *args)

    @staticmethod
    def wait_first(pending):
        from concurrent.futures import FIRST_COMPLETED, wait

        return wait(pending, return_when=FIRST_COMPLETED).done

    def close(self):
        self.ex.shutdown(wait=True, cancel_futures=True)


class _Dask:
    def __init__(self, scheduler, workers):
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:  # pragma: no cover
            raise ImportError("the dask backend needs dask.distributed: "
                              "pip install 'rotortrim[dask]'") from exc
        self.cluster = None
        if scheduler:
            self.client = Client(scheduler)
            self.threads = None  # the cluster's workers keep their own thread settings
        else:
            import logging

            self.cluster = LocalCluster(n_workers=workers or 2, threads_per_worker=1,
                                        processes=True, dashboard_address=None,
                                        silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
            self.threads = 1
        self.workers = len(self.client.scheduler_info().get("workers", {})) or (workers or 1)

    def submit(self, *args):
        return self.client.submit(_run_case, *args, pure=False)

    @staticmethod
    def wait_first(pending):
        from distributed import wait

        return set(wait(list(pending), return_when="FIRST_COMPLETED").done)

    def close(self):
        try:
            self.client.close()
        finally:
            if self.cluster is not None:
                self.cluster.close()


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


# --------------------------------------------------------------------------------------------
# progress


class _RichProgress:
    def __init__(self, title: str, total: int, done: int):
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._p = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                           TextColumn("cases {task.fields[failed]}"), TimeElapsedColumn(),
                           TextColumn("ETA"), TimeRemainingColumn(), transient=False)
        self._p.__enter__()
        self._task = self._p.add_task(title, total=total, completed=done, failed="")
        self._failed = 0

    def __call__(self, done: int, total: int, row: dict):
        self._failed += bool(row.get("error"))
        self._p.update(self._task, completed=done,
                       failed=f"({self._failed} failed)" if self._failed else "")

    def close(self):
        self._p.__exit__(None, None, None)


def _progress(progress, title, total, done):
    if progress is None:
        progress = sys.stderr.isatty()
    if progress is True:
        return _RichProgress(title, total, done)
    if progress is False:
        return None
    if callable(progress):
        return progress
    raise InputError("progress must be None, True, False or a callable(done, total, row)")


# --------------------------------------------------------------------------------------------
# the sweep


def sweep(model, grid: dict, *, task: str = "trim", warm_start: bool = True,
          backend: str = "local", scheduler: str | None = None, workers: int | None = None,
          out=None, resume: bool = False, progress=None, continuation: str | None = None,
          compare_cold: bool = False, **task_options) -> SweepResult:
    """Run ``task`` at every point of a parameter grid.

    Parameters
    ----------
    model : str or Model
        A built-in model name, or a built-in :class:`Model` whose non-default parameters are kept
        fixed (derived parameters are derived afresh at each point unless set explicitly).
    grid : dict
        Parameter name → sequence of values; several parameters give their product (the first
        varies slowest in the table).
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
        A ``.csv`` file; each row is appended, flushed and fsync'd as its case finishes. An
        existing file is never overwritten: pass ``resume=True`` to continue it.
    resume : bool
        Skip the cases already in ``out`` (keyed by the swept parameter values); a line cut off
        by a kill is discarded and its case run again. The fixed parameters must match.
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
        (cold/warm), ``seconds`` and ``error`` (None when fine).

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
    if resume and out is None:
        raise InputError("resume=True needs the sweep file: pass out=")
    name, variant, fixed = _model_spec(model)
    info = _info(name)
    valid = [p.name for p in info.parameters]
    grid = _normalize_grid(grid, valid)
    swept = list(grid)
    fixed = {k: v for k, v in fixed.items() if k not in grid}
    axis_name = continuation or swept[0]
    if axis_name not in grid:
        raise InputError(f"continuation parameter {axis_name!r} is not in the grid")
    if task in ("trim", "stabilize"):
        probe = _probe(name, variant, fixed, grid)
        if task == "trim" and probe is not None and probe.n_constraints == 0:
            raise InputError(f"model '{name}' has no trim constraints: use task='floquet' or "
                             "'stabilize'")
    _check_options(task, task_options)
    columns = _columns(name, variant, fixed, grid, task, compare_cold)

    # the cases
    shape = [len(v) for v in grid.values()]
    index = list(itertools.product(*[range(n) for n in shape]))
    def params_of(idx):
        return {**fixed, **{p: grid[p][i] for p, i in zip(swept, idx)}}

    def key_of(params):
        return tuple(float(params[p]) for p in swept)

    # the file
    done: dict[tuple, dict] = {}
    log = None
    if out is not None:
        _check_format(out)
        exists = os.path.exists(out) and os.path.getsize(out) > 0
        if exists and not resume:
            raise InputError(f"{os.fspath(out)} already exists: resume it with resume=True "
                             "(--resume), or remove it")
        if exists:
            header, rows = _read_rows(out, repair=True)
            if header and header != columns:
                raise InputError(f"{os.fspath(out)} holds a different sweep: its columns "
                                 f"{header} differ from this sweep's {columns}")
            for r in rows:
                for k, v in fixed.items():
                    if r.get(k) is None or float(r[k]) != v:
                        raise InputError(f"{os.fspath(out)} was swept with {k}={r.get(k)}, not "
                                         f"{v}: resume with the same fixed parameters")
                try:
                    key = tuple(float(r[p]) for p in swept)
                except (TypeError, ValueError):
                    raise InputError(f"{os.fspath(out)}: a row lacks the swept values") from None
                done.setdefault(key, r)
            if not header:
                exists = False
        log = _CsvLog(out, columns, fresh=not exists)

    grid_keys = {key_of(params_of(idx)) for idx in index}
    skipped = sum(1 for k in done if k in grid_keys)

    # the backend
    t_start = time.perf_counter()
    try:
        if backend == "dask":
            runner = _Dask(scheduler, workers)
        else:
            n = max(1, min(workers or _cpu_count(), len(index) - skipped))
            runner = _Serial() if n == 1 else _LocalPool(n)
    except BaseException:
        if log is not None:
            log.close()
        raise
    n_workers = getattr(runner, "workers", 1)
    chains = _chains(shape, swept.index(axis_name), warm_start and task != "stabilize",
                     n_workers)

    results: dict[tuple, dict] = {}
    stats = {"periods": 0, "warm_cases": 0, "cold_periods": 0, "warm_periods": 0,
             "failed": 0, "computed": 0}
    report = _progress(progress, f"sweep {name} ({task})", len(index), skipped)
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
        fut = runner.submit(name, variant, params, task, dict(task_options),
                            chain_state["warm"], compare_cold, runner.threads)
        pending[fut] = {"chain": chain_state, "idx": idx, "params": params}

    try:
        for chain in chains:
            submit({"chain": chain, "pos": 0, "warm": None})
        while pending:
            for fut in runner.wait_first(set(pending)):
                job = pending.pop(fut)
                try:
                    row, state = fut.result()
                except Exception as exc:  # noqa: BLE001 - a worker died or the cluster failed it
                    row = {"start": "warm" if job["chain"]["warm"] is not None else "cold",
                           "converged": False,
                           "error": _one_line(exc) or "worker failed"}
                    state = None
                row = {**job["params"], **row}
                results[key_of(job["params"])] = row
                if log is not None:
                    log.write(row)
                finished += 1
                _tally(stats, row)
                if report is not None:
                    report(finished, len(index), row)
                cs = job["chain"]
                cs["pos"] += 1
                cs["warm"] = state if state is not None else cs["warm"]
                submit(cs)
    finally:
        try:
            runner.close()
        finally:
            if log is not None:
                log.close()
            if isinstance(report, _RichProgress):
                report.close()

    rows = []
    for idx in index:
        key = key_of(params_of(idx))
        r = results.get(key) or done.get(key)
        if r is not None:
            rows.append({c: r.get(c) for c in columns})
    summary = {
        "cases": len(index), "computed": stats["computed"], "skipped": skipped,
        "failed": sum(1 for r in rows if r.get("error")), "periods": stats["periods"],
        "warm_cases": stats["warm_cases"], "seconds": time.perf_counter() - t_start,
        "backend": backend, "workers": n_workers, "chains": len(chains),
    }
    if compare_cold:
        summary["warm_periods_of_warm_cases"] = stats["warm_periods"]
        summary["cold_periods_of_warm_cases"] = stats["cold_periods"]
        summary["periods_saved"] = stats["cold_periods"] - stats["warm_periods"]
    return SweepResult(rows, columns, swept + list(fixed), swept, summary,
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


_FLOQUET_OPTIONS = {"controls", "x0", "trim", "method", "tol", "max_periods", "steps_per_period",
                    "samples_per_period"}


def _check_options(task: str, options: dict) -> None:
    """Refuse an unknown task option before any case runs (it would fail every case)."""
    import inspect

    from .autopilot import trim
    from .stabilize import stabilize

    if task == "floquet":
        valid = _FLOQUET_OPTIONS
    else:
        fn = trim if task == "trim" else stabilize
        valid = set(inspect.signature(fn).parameters) - {"model", "progress"}
    unknown = sorted(set(options) - valid)
    if unknown:
        raise InputError(f"unknown option(s) for task {task!r}: {', '.join(unknown)}; valid: "
                         f"{', '.join(sorted(valid))}")


def _probe(name, variant, fixed, grid):
    """The model at the first grid point (for its dimensions), or None if that point is bad."""
    from . import models

    try:
        return models.get(name, constraints=variant or None,
                          **{**fixed, **{p: v[0] for p, v in grid.items()}})
    except (ValueError, FloatingPointError):
        return None


def _columns(name, variant, fixed, grid, task, compare_cold) -> list[str]:
    from . import models

    try:
        m = models.get(name, constraints=variant or None, **fixed)
    except ValueError:
        m = _probe(name, variant, fixed, grid)
        if m is None:
            raise
    groups = _groups(m.state_names)
    cols = list(grid) + list(fixed) + ["converged", "max_multiplier"]
    cols += [f"damping_{g}" for g in groups] + [f"multiplier_{g}" for g in groups]
    if task == "trim" or (task == "floquet" and m.n_constraints > 0):
        cols += [c for c in m.control_names if c not in cols]
    if task == "stabilize":
        cols += ["closed_loop_radius", "observer_radius", "final_periodicity"]
    cols += ["iterations", "periods"] + (["cold_periods"] if compare_cold else [])
    cols += ["start", "seconds", "error"]
    return cols


# --------------------------------------------------------------------------------------------
# the command line (wired in cli.py)


def parse_grid(items: Iterable[str]) -> dict[str, list[float]]:
    """``name=start:stop:count`` (evenly spaced, both ends included), ``name=v1,v2,…`` or
    ``name=value``, one per item."""
    grid: dict[str, list[float]] = {}
    for item in items or []:
        if "=" not in item:
            raise InputError(f"--grid expects name=start:stop:count or name=v1,v2,...; "
                             f"got {item!r}")
        name, spec = (s.strip() for s in item.split("=", 1))
        if name in grid:
            raise InputError(f"--grid {name} given twice")
        bad = InputError(f"--grid {name}: {spec!r} is not start:stop:count or a list of numbers")
        parts = spec.split(":") if ":" in spec else None
        if parts is not None and len(parts) != 3:
            raise bad
        if parts is not None and (not parts[2].strip().isdigit() or int(parts[2]) < 1):
            raise InputError(f"--grid {name}: the count {parts[2]!r} must be a positive integer")
        try:
            vals = [float(v) for v in (parts[:2] if parts else spec.split(","))]
        except ValueError:
            raise bad from None
        if not all(math.isfinite(v) for v in vals):
            raise bad
        grid[name] = ([float(v) for v in np.linspace(vals[0], vals[1], int(parts[2]))]
                      if parts else vals)
    if not grid:
        raise InputError("give at least one --grid name=start:stop:count")
    return grid


def cmd_sweep(args) -> int:
    """``rotortrim sweep``: run the sweep, print a summary (and the band of a 1-D stability
    sweep) on stdout; progress on stderr on a terminal."""
    from . import models
    from .cli import _parse_set

    grid = parse_grid(args.grid)
    params = _parse_set(args.set)
    kw = {"constraints": args.constraints} if args.constraints else {}
    clash = sorted(set(grid) & set(params))
    if clash:
        raise InputError(f"{', '.join(clash)} both swept (--grid) and fixed (--set)")
    # validate names first, then build the model away from the grid's first point
    base_params = {k: v for k, v in params.items()}
    model = models.get(args.model, **kw, **base_params) if (base_params or kw) else args.model
    opts = {}
    if args.steps is not None:
        opts["steps_per_period"] = args.steps
    if args.samples is not None:
        opts["samples_per_period"] = args.samples
    if args.tol is not None:
        opts["tol"] = args.tol
    if args.max_periods is not None:
        opts["max_periods"] = args.max_periods
    if args.method is not None:
        opts["method"] = args.method
    res = sweep(model, grid, task=args.task, warm_start=not args.no_warm_start,
                backend=args.backend, scheduler=args.scheduler, workers=args.workers,
                out=args.out, resume=args.resume, progress=False if args.quiet else None,
                compare_cold=args.compare_cold, **opts)
    try:
        print_summary(res, sys.stdout)
        sys.stdout.flush()
    except BrokenPipeError:  # e.g. `| head`: the rows are safe in the file
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return 0


def print_summary(res: SweepResult, fh) -> None:
    s = res.summary
    print(f"{s['cases']} cases ({s['computed']} computed, {s['skipped']} already in the file), "
          f"{s['failed']} failed; {s['periods']} periods simulated in {s['seconds']:.2f} s on "
          f"{s['backend']} ({s['workers']} worker{'s' if s['workers'] != 1 else ''}, "
          f"{s['chains']} chain{'s' if s['chains'] != 1 else ''})", file=fh)
    if "periods_saved" in s:
        print(f"warm starts: {s['warm_cases']} cases took {s['warm_periods_of_warm_cases']} "
              f"periods against {s['cold_periods_of_warm_cases']} from cold starts "
              f"({s['periods_saved']} saved)", file=fh)
    elif s["warm_cases"]:
        print(f"warm starts: {s['warm_cases']} of the computed cases started from their "
              "neighbour", file=fh)
    if res.out:
        print(f"rows in {res.out}", file=fh)
    if len(res.swept) == 1 and "max_multiplier" in res.columns and len(res.rows) <= 200:
        p = res.swept[0]
        for r in res.rows:
            mm = r.get("max_multiplier")
            flag = "  UNSTABLE" if mm is not None and mm > 1 else ""
            val = "" if mm is None else f"{mm:.6f}"
            err = f"  {r['error']}" if r.get("error") else ""
            print(f"  {p} = {r[p]:<12.6g} max|Λ| = {val:<10}{flag}{err}", file=fh)
        bands = res.bands()
        if bands:
            txt = ", ".join(f"{'start' if lo is None else f'{lo:.4g}'} < {p} < "
                            f"{'end' if hi is None else f'{hi:.4g}'}" for lo, hi in bands)
            print(f"unstable (max|Λ| > 1, edges interpolated): {txt}", file=fh)
        else:
            print("no multiplier outside the unit circle on this grid", file=fh)
    if res.failed():
        print(f"rotortrim: {len(res.failed())} case(s) failed; see the error column",
              file=sys.stderr)


def cmd_plot_sweep(args) -> int:
    """``rotortrim plot-sweep FILE``: a line plot or heat map of a sweep file."""
    from .plotting import plot_sweep

    res = read_sweep(args.file)
    out = args.out or os.path.splitext(args.file)[0] + ".png"
    plot_sweep(res, out, y=args.y, x=args.x)
    print(f"wrote {out}")
    return 0


__all__ = ["SweepResult", "parse_grid", "read_sweep", "sweep"]
