"""rotortrim: trim and stabilize periodic-coefficient (rotor) systems from the command line.

Trims a model with the paper's discrete auto-pilot (or Newton shooting), stabilizes one with no
trim constraints, gives the Floquet multipliers of its periodic orbit, sweeps its parameters,
and reproduces the paper's cases. A thin layer over the Python API (import rotortrim).

Progress goes to stderr on a terminal only; results go to stdout.
"""

from __future__ import annotations

import json
import os
import sys

import numpy as np

from . import models as _models
from ._validate import positive_int
from .autopilot import trim
from .cli_fmu import cmd_fmu as run_fmu
from .cli_parser import build_parser
from .errors import (
    EXIT_BAD_INPUT,
    EXIT_DIVERGED,
    EXIT_FILE,
    EXIT_INTERRUPTED,
    EXIT_NOT_CONVERGED,
    InputError,
    OutputError,
    RotortrimError,
    SimulationDiverged,
)
from .floquet import floquet
from .mbc import DEFAULTS as MBC_PARAMETERS
from .mbc import floquet_report, format_floquet_report
from .paper import run_paper
from .period_map import period_map
from .results import display
from .stabilize import stabilize
from .sweep.commands import cmd_plot_sweep, cmd_sweep
from .sweep.grid import parse_set


class CliError(InputError):
    """Bad command-line input (a subclass of InputError, so that it is caught the same way
    whether this module runs as ``rotortrim`` or as ``python -m rotortrim.cli``)."""


def _model(args):
    params = parse_set(args.set)
    kw = {}
    if getattr(args, "constraints", None):
        kw["constraints"] = args.constraints
    return _models.get(args.model, **kw, **params)


#: A run estimated to take longer than this (seconds) says so before it starts.
ANNOUNCE_SECONDS = 30.0


def _announce_cost(model, steps, periods: int, jacobians: int = 1) -> None:
    """Print the estimated cost of a long run on stderr before it starts: one period at the
    model's default steps is timed now and scaled to ``steps`` × ``periods`` (+ the Jacobians,
    n + m tangent or difference columns each)."""
    import time

    default = model.default_steps_per_period
    steps = default if steps is None else steps
    t0 = time.perf_counter()
    period_map(model, np.zeros(model.n_states), np.zeros(model.n_controls))
    per_step = (time.perf_counter() - t0) / default
    columns = model.n_states + model.n_controls
    estimate = per_step * steps * (periods + jacobians * (2 * columns + 1))
    if estimate > ANNOUNCE_SECONDS:
        print(f"rotortrim: this run may take about {estimate:,.0f} s ({periods} periods of "
              f"{steps} RK4 steps, {model.n_states} states; one period timed at the model's "
              f"{default} steps took {per_step * default * 1e3:.3g} ms); Ctrl-C stops it",
              file=sys.stderr)


class _Progress:
    """A rich progress line per period on a terminal; silent otherwise."""

    def __init__(self, quiet: bool, what: str):
        self.enabled = not quiet and sys.stderr.isatty()
        self.what = what
        self._p = None
        self._task = None

    def __enter__(self):
        if self.enabled:
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self._p = Progress(TextColumn("{task.description}"), BarColumn(),
                               TextColumn("period {task.completed:.0f}/{task.total:.0f}"),
                               TextColumn("{task.fields[level]}"), TimeElapsedColumn(),
                               transient=False)
            self._p.__enter__()
            self._task = self._p.add_task(self.what, total=1, level="")
        return self

    def __call__(self, k: int, total: int, level: float):
        if self._p is not None:
            self._p.update(self._task, completed=k, total=total, level=f"error {level:.2e}")

    def finish(self, done: bool):
        """Fill the bar when the run ended early because it converged."""
        if self._p is not None and done:
            task = self._p.tasks[0]
            self._p.update(self._task, completed=task.total)

    def __exit__(self, *exc):
        if self._p is not None:
            self._p.__exit__(*exc)


def _prepare(path: str | None) -> str | None:
    """Create the folder of an output file; an OutputError names the path and the cause."""
    if path:
        folder = os.path.dirname(os.path.abspath(path))
        try:
            os.makedirs(folder, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot create the folder of {path}: {exc.strerror or exc}") from None
        if not os.access(folder, os.W_OK):
            raise OutputError(f"cannot write {path}: the folder {folder} is read-only")
    return path


def _save(res, json_path: str | None, plot_path: str | None, matrices: bool = False) -> None:
    """Write the JSON first (and the matrices beside it), then the plot, so that a plotting
    failure loses no result."""
    if json_path:
        try:
            res.to_json(json_path)
            if matrices:
                res.save_matrices(os.path.splitext(json_path)[0] + ".npz")
        except OSError as exc:
            raise OutputError(f"cannot write {json_path}: {exc.strerror or exc}") from None
    if plot_path:
        try:
            res.plot(plot_path)
        except OSError as exc:
            raise OutputError(f"cannot write {plot_path}: {exc.strerror or exc}") from None


def _diverged(exc: SimulationDiverged, args) -> int:
    """Report a divergence: the period and the time, and the history up to it written."""
    res = getattr(exc, "result", None)
    print(f"rotortrim: the simulation diverged: {str(exc).splitlines()[0]}", file=sys.stderr)
    for note in getattr(exc, "__notes__", []):
        print(f"  {note}", file=sys.stderr)
    if res is not None:
        _save(res, getattr(args, "json", None), getattr(args, "plot", None))
        written = [p for p in (getattr(args, "json", None), getattr(args, "plot", None)) if p]
        if written:
            print(f"  the history up to the divergence is in {', '.join(written)}",
                  file=sys.stderr)
    return EXIT_DIVERGED


def _print_trim(res, out):
    status = "converged" if res.converged else "NOT converged"
    unit = "periods" if res.method == "autopilot" else "Newton iterations"
    print(f"trim of {res.model} ({res.method}, measured: {res.measure}): {status} in "
          f"{res.iterations} {unit}", file=out)
    for name, v in zip(res.control_names, res.controls):
        dv, u = display(res.quantities, name, v)
        if u == "deg":
            print(f"  {name:<10} = {v:+.8f} rad  ({dv:+.5f} deg)", file=out)
        else:
            print(f"  {name:<10} = {v:+.8g}" + (f" {u}" if u else ""), file=out)
    if len(res.trim_errors):
        print(f"  final max|g - d| = {np.max(np.abs(res.trim_errors[-1])):.3e}, "
              f"max|dx| = {res.periodicity[-1]:.3e}", file=out)
        print(f"  periods to 1e-3: {res.periods_to(1e-3)}, to 1e-6: {res.periods_to(1e-6)}",
              file=out)
    print(f"  cost: {res.periods_flown} periods flown, {res.periods_jacobian} more for Jacobians, "
          f"{res.designs} designs, {res.seconds:.3f} s", file=out)
    if res.floquet is not None:
        f = res.floquet
        print(f"  Floquet: largest |multiplier| = {f.spectral_radius:.6f} "
              f"({'stable' if f.stable else 'UNSTABLE'})", file=out)


def cmd_models(args):
    for info in _models.catalogue():
        print(f"{info.name}: {info.doc}")
        if len(info.constraint_sets) > 1:
            print(f"  constraint sets (--constraints): {', '.join(info.constraint_sets)} "
                  f"(default {info.constraint_sets[0]})")
        for p in info.parameters:
            d = "derived" if p.default is None else f"{p.default:g}"
            print(f"  {p.name:<14} {d:>12}   [{p.minimum:g}, {p.maximum:g}]  {p.doc}")
    return 0


def cmd_trim(args):
    model = _model(args)
    _prepare(args.json), _prepare(args.plot)
    _announce_cost(model, positive_int(args.steps, "--steps") if args.steps else None,
                   positive_int(args.max_periods, "--max-periods"))
    try:
        with _Progress(args.quiet, f"trim {model.name}") as prog:
            res = trim(model, measure=args.measure, method=args.method,
                       max_periods=args.max_periods, tol=args.tol, observer=args.observer,
                       steps_per_period=args.steps, strategy=args.strategy,
                       rate="auto" if args.rate is None else args.rate,
                       observer_rate="auto" if args.rate is None else args.rate,
                       progress=prog)
            prog.finish(res.converged)
    except SimulationDiverged as exc:
        return _diverged(exc, args)
    _print_trim(res, sys.stdout)
    _save(res, args.json, args.plot, args.matrices)
    if not res.converged:
        print(f"rotortrim: trim did not converge to {args.tol:g} within {args.max_periods} "
              f"{'periods' if args.method == 'autopilot' else 'iterations'}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    return 0


def cmd_floquet(args):
    model = _model(args)
    _prepare(args.json)
    if model.n_constraints and not args.no_trim:
        res = trim(model, method="newton", tol=1e-10, max_periods=50,
                   steps_per_period=args.steps)
        if not res.converged:
            print("rotortrim: could not trim the model before the Floquet analysis",
                  file=sys.stderr)
            return EXIT_NOT_CONVERGED
        fl = floquet(model, controls=res.controls, x0=res.x0, steps_per_period=args.steps,
                     samples_per_period=args.samples)
        where = "trimmed orbit"
    else:
        fl = floquet(model, steps_per_period=args.steps, samples_per_period=args.samples)
        where = "periodic orbit at zero controls"
    report = _model_floquet_report(model, fl, args.samples)
    if report is not None:
        text, extra = report
        print(f"Floquet analysis of {model.name} at its {where}:")
        print(text)
    else:
        extra = {}
        unit = model.time_unit
        print(f"Floquet analysis of {model.name} at its {where} "
              f"(sampling interval {fl.interval:.6g}{' ' + unit if unit else ''}):")
        print(fl.table())
    if args.json:
        text = json.dumps({"model": model.name, "parameters": model.parameters,
                           "controls": fl.controls.tolist(), "x0": fl.x0.tolist(),
                           "time_unit": model.time_unit, **fl.to_dict(), **extra}, indent=1)
        try:
            with open(args.json, "w") as fh:
                fh.write(text)
        except OSError as exc:
            raise OutputError(f"cannot write {args.json}: {exc.strerror or exc}") from None
    return 0


def _model_floquet_report(model, fl, samples):
    """The multiblade report (physical frequencies, whirl labels) for a model that carries the
    parameters of a rotor on a flexible body (:mod:`rotortrim.mbc`); None for others, which
    print :meth:`FloquetResult.table` in their rate unit."""
    if not set(MBC_PARAMETERS) <= set(model.parameters):
        return None
    rep = floquet_report(fl.multipliers, fl.monodromy, fl.interval, samples or 1, model=model)
    modes = [{k: ([v.real, v.imag] if isinstance(v, complex) else v) for k, v in md.items()}
             for md in rep["modes"]]
    return format_floquet_report(rep), {"ground_resonance": {**rep, "modes": modes}}


def _parse_x0(items: list[str], option: str = "--x0"):
    """``--x0 name=value`` items → {state: value}; a value may end in ``deg`` (converted to rad,
    for angles and rates alike, e.g. ``roll=2deg``, ``roll_dot=10deg``)."""
    if not items:
        return None
    x0: dict[str, float] = {}
    for item in items:
        if "=" not in item:
            raise CliError(f"{option} expects name=value, got {item!r}")
        name, value = (v.strip() for v in item.split("=", 1))
        deg = value.lower().endswith("deg")
        try:
            v = float(value[:-3] if deg else value)
        except ValueError:
            raise CliError(f"{option} {name}: {value!r} is not a number") from None
        x0[name] = float(np.radians(v)) if deg else v
    return x0


def _describe_x0(res) -> str:
    if res.x0 is None or not np.any(res.x0):
        return "from rest"
    parts = []
    for name, v in zip(res.state_names, res.x0):
        if v:
            dv, u = display(res.quantities, name, v)
            parts.append(f"{name} = {dv:g} {u}" if u else f"{name} = {v:g}")
    return "from " + ", ".join(parts)


def cmd_stabilize(args):
    model = _model(args)
    measure = args.measure
    x0 = _parse_x0(args.x0)
    _prepare(args.json), _prepare(args.plot)
    _announce_cost(model, positive_int(args.steps, "--steps") if args.steps else None,
                   positive_int(args.periods, "--periods") if args.periods else
                   max(model.default_periods))
    try:
        with _Progress(args.quiet, f"stabilize {model.name}") as prog:
            res = stabilize(model, measure=measure, x0=x0, periods=args.periods,
                            control=not args.no_control, steps_per_period=args.steps,
                            hold=_parse_x0(args.hold, "--hold"), progress=prog)
    except SimulationDiverged as exc:
        return _diverged(exc, args)
    state = "controlled" if res.control else "no control"
    unit = f" {res.time_unit}" if res.time_unit else ""
    print(f"{model.name} ({state}, measured: {res.measure}), {_describe_x0(res)}, "
          f"{res.periods} periods of {res.interval:.6g}{unit}: "
          f"{'settled to a periodic solution' if res.converged else 'did not settle'}; "
          f"final |dx| per period = {res.periodicity[-1]:.3e}")
    print(f"  spectral radius: open loop {res.spectral_radius_open:.6f}"
          + (f", A-BG {res.spectral_radius_closed:.6f}" if res.spectral_radius_closed else "")
          + (f", A-LCA {res.spectral_radius_observer:.6f}" if res.spectral_radius_observer
             else ""))
    if res.control:
        print(f"  periods to |dx| < 1e-6: {res.periods_to(1e-6)}, to 1e-8: {res.periods_to(1e-8)}")
        finals = []
        for name, v in zip(res.control_names, res.control_history[-1]):
            dv, u = display(res.quantities, name, v)
            finals.append(f"{name} = {dv:+.6g} {u}" if u else f"{name} = {v:+.6g}")
        print("  final control (held over each period): " + ", ".join(finals))
        for (name, target), err in zip(res.extra.get("hold", {}).items(),
                                       (res.extra["hold_errors"][-1] if "hold" in res.extra
                                        else [])):
            dv, u = display(res.quantities, name, target + err)
            print(f"  held: mean {name} over the last period = {dv:+.6g} {u}".rstrip())
    else:
        print(f"  |dx| per period grew x{res.periodicity[-1] / res.periodicity[0]:.3g} "
              f"({res.periodicity[0]:.3e} -> {res.periodicity[-1]:.3e})"
              if res.periodicity[0] > 0 else "")
    _save(res, args.json, args.plot, args.matrices)
    return 0


def cmd_fmu(args):
    return run_fmu(args, _prepare, _Progress)


COMMANDS = {"fmu": cmd_fmu, "models": cmd_models, "trim": cmd_trim, "floquet": cmd_floquet,
            "stabilize": cmd_stabilize, "sweep": cmd_sweep,
            "plot-sweep": cmd_plot_sweep}


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.command == "paper":
            return run_paper(args.out, quiet=args.quiet)
        return COMMANDS[args.command](args)
    except OutputError as exc:
        print(f"rotortrim: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return EXIT_FILE
    except SimulationDiverged as exc:
        return _diverged(exc, args)
    except (CliError, RotortrimError, ValueError, TypeError, OverflowError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"rotortrim: error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("rotortrim: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. `rotortrim models | head`: stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:  # a file the command reads or writes
        where = f" {exc.filename}" if exc.filename else ""
        print(f"rotortrim: error: cannot access{where}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_FILE


if __name__ == "__main__":
    sys.exit(main())
