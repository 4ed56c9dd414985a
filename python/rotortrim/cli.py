"""The ``rotortrim`` command line: a thin layer over the public API.

    rotortrim models
    rotortrim trim MODEL [--set name=value]... [--measure all|trim-errors] [--method autopilot|newton]
                         [--max-periods N] [--tol X] [--json FILE] [--plot FILE] [--quiet]
    rotortrim floquet MODEL [--set ...] [--json FILE]
    rotortrim stabilize MODEL [--measure ...] [--no-control] [--periods N] [--x0 NAME=VALUE]...
                              [--json FILE] [--plot FILE]
    rotortrim sweep MODEL --grid NAME=START:STOP:COUNT [--grid ...] [--set ...] [--task floquet]
                          --out FILE [--backend local|dask] [--scheduler ADDRESS] [--workers N]
                          [--resume] [--quiet]
    rotortrim plot-sweep FILE [--y max_multiplier|...] [--out PNG]
    rotortrim paper --out DIR

Progress goes to stderr on a terminal only; results go to stdout. Bad input exits with status 2
and one line; a trim that does not converge exits with status 1.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

from . import models as _models
from .errors import InputError, RotortrimError
from .floquet import rate_unit, time_unit
from .sweep import cmd_plot_sweep, cmd_sweep

EXIT_NOT_CONVERGED = 1
EXIT_BAD_INPUT = 2


class CliError(InputError):
    """Bad command-line input (a subclass of InputError, so that it is caught the same way
    whether this module runs as ``rotortrim`` or as ``python -m rotortrim.cli``)."""


def _parse_set(items: list[str]) -> dict[str, float]:
    params: dict[str, float] = {}
    for item in items or []:
        if "=" not in item:
            raise CliError(f"--set expects name=value, got {item!r}")
        name, value = item.split("=", 1)
        try:
            params[name.strip()] = float(value)
        except ValueError:
            raise CliError(f"--set {name.strip()}: {value!r} is not a number") from None
    return params


def _model(args):
    params = _parse_set(args.set)
    kw = {}
    if getattr(args, "constraints", None):
        kw["constraints"] = args.constraints
    return _models.get(args.model, **kw, **params)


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

    def __exit__(self, *exc):
        if self._p is not None:
            self._p.__exit__(*exc)


def _deg(name, v):
    from .plotting import ANGLE_NAMES

    return (np.degrees(v), "deg") if name in ANGLE_NAMES else (v, "")


def _print_trim(res, out):
    status = "converged" if res.converged else "NOT converged"
    unit = "periods" if res.method == "autopilot" else "Newton iterations"
    print(f"trim of {res.model} ({res.method}, measured: {res.measure}): {status} in "
          f"{res.iterations} {unit}", file=out)
    for name, v in zip(res.control_names, res.controls):
        dv, u = _deg(name, v)
        print(f"  {name:<10} = {v:+.8f} rad" + (f"  ({dv:+.5f} {u})" if u else ""), file=out)
    if len(res.trim_errors):
        print(f"  final max|g - d| = {np.max(np.abs(res.trim_errors[-1])):.3e}, "
              f"max|dx| = {res.periodicity[-1]:.3e}", file=out)
        print(f"  periods to 1e-3: {res.periods_to(1e-3)}, to 1e-6: {res.periods_to(1e-6)}",
              file=out)
    if res.floquet is not None:
        f = res.floquet
        print(f"  Floquet: largest |multiplier| = {f.spectral_radius:.6f} "
              f"({'stable' if f.stable else 'UNSTABLE'})", file=out)


def cmd_models(args):
    for info in _models.catalogue():
        print(f"{info.name}: {info.doc}")
        if len(info.variants) > 1:
            print(f"  constraint sets (--constraints): {', '.join(info.variants)} "
                  f"(default {info.variants[0]})")
        for p in info.parameters:
            d = "derived" if p.default is None else f"{p.default:g}"
            print(f"  {p.name:<14} {d:>12}   [{p.minimum:g}, {p.maximum:g}]  {p.doc}")
    return 0


def cmd_trim(args):
    from .autopilot import trim

    model = _model(args)
    with _Progress(args.quiet, f"trim {model.name}") as prog:
        res = trim(model, measure=args.measure, method=args.method, max_periods=args.max_periods,
                   tol=args.tol, observer=args.observer, steps_per_period=args.steps,
                   progress=prog)
    _print_trim(res, sys.stdout)
    if args.json:
        res.to_json(args.json)
    if args.plot:
        res.plot(args.plot)
    if not res.converged:
        print(f"rotortrim: trim did not converge to {args.tol:g} within {args.max_periods} "
              f"{'periods' if args.method == 'autopilot' else 'iterations'}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    return 0


def cmd_floquet(args):
    from .autopilot import trim
    from .floquet import floquet

    model = _model(args)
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
        unit = time_unit(model.name)
        print(f"Floquet analysis of {model.name} at its {where} "
              f"(sampling interval {fl.interval:.6g}{' ' + unit if unit else ''}):")
        print(fl.table(time_unit=rate_unit(model.name)))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"model": model.name, "parameters": model.parameters,
                       "controls": fl.controls.tolist(), "x0": fl.x0.tolist(),
                       "time_unit": time_unit(model.name), "rate_unit": rate_unit(model.name),
                       **fl.to_dict(), **extra}, fh, indent=1)
    return 0


def _gr_floquet_report(model, fl, samples):
    from .mbc import floquet_report, format_floquet_report

    rep = floquet_report(fl.multipliers, fl.monodromy, fl.interval, samples or 1,
                         **model.parameters)
    modes = [{k: ([v.real, v.imag] if isinstance(v, complex) else v) for k, v in md.items()}
             for md in rep["modes"]]
    return format_floquet_report(rep), {"ground_resonance": {**rep, "modes": modes}}


#: Model-aware Floquet output: model name → f(model, FloquetResult, samples) → (text, JSON
#: extras). Models not listed print FloquetResult.table in their rate unit.
FLOQUET_REPORTS = {"ground-resonance": _gr_floquet_report}


def _model_floquet_report(model, fl, samples):
    hook = FLOQUET_REPORTS.get(model.name)
    return None if hook is None else hook(model, fl, samples)


def _parse_x0(items: list[str]):
    """``--x0 name=value`` items → {state: value}; a value may end in ``deg`` (converted to rad,
    for angles and rates alike, e.g. ``roll=2deg``, ``roll_dot=10deg``)."""
    if not items:
        return None
    x0: dict[str, float] = {}
    for item in items:
        if "=" not in item:
            raise CliError(f"--x0 expects name=value, got {item!r}")
        name, value = (v.strip() for v in item.split("=", 1))
        deg = value.lower().endswith("deg")
        try:
            v = float(value[:-3] if deg else value)
        except ValueError:
            raise CliError(f"--x0 {name}: {value!r} is not a number") from None
        x0[name] = float(np.radians(v)) if deg else v
    return x0


def _describe_x0(res) -> str:
    if res.x0 is None or not np.any(res.x0):
        return "from rest"
    parts = []
    for name, v in zip(res.state_names, res.x0):
        if v:
            dv, u = _deg(name, v)
            parts.append(f"{name} = {dv:g} {u}" if u else f"{name} = {v:g}")
    return "from " + ", ".join(parts)


def cmd_stabilize(args):
    from .stabilize import stabilize

    model = _model(args)
    measure = args.measure
    x0 = _parse_x0(args.x0)
    with _Progress(args.quiet, f"stabilize {model.name}") as prog:
        res = stabilize(model, measure=measure, x0=x0, periods=args.periods,
                        control=not args.no_control, steps_per_period=args.steps, progress=prog)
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
            dv, u = _deg(name, v)
            finals.append(f"{name} = {dv:+.6g} {u}" if u else f"{name} = {v:+.6g}")
        print("  final control (held over each period): " + ", ".join(finals))
    else:
        print(f"  |dx| per period grew x{res.periodicity[-1] / res.periodicity[0]:.3g} "
              f"({res.periodicity[0]:.3e} -> {res.periodicity[-1]:.3e})"
              if res.periodicity[0] > 0 else "")
    if args.json:
        res.to_json(args.json)
    if args.plot:
        res.plot(args.plot)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rotortrim", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)

    sub.add_parser("models", help="list the built-in models with their parameters")

    def common(sp):
        sp.add_argument("model", help="built-in model name (see `rotortrim models`)")
        sp.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="set a model parameter (repeatable)")
        sp.add_argument("--constraints", default=None,
                        help="constraint set, for models that have several")
        sp.add_argument("--steps", type=int, default=None, help="RK4 steps per period")

    t = sub.add_parser("trim", help="trim a model with the discrete auto-pilot")
    common(t)
    t.add_argument("--measure", default="all", help="all | trim-errors | comma-separated names")
    t.add_argument("--method", default="autopilot", choices=["autopilot", "newton"])
    t.add_argument("--observer", default="current", choices=["current", "paper"])
    t.add_argument("--max-periods", type=int, default=100)
    t.add_argument("--tol", type=float, default=1e-6)
    t.add_argument("--json", metavar="FILE")
    t.add_argument("--plot", metavar="FILE")
    t.add_argument("--quiet", action="store_true")

    f = sub.add_parser("floquet", help="Floquet multipliers of the (trimmed) periodic orbit")
    common(f)
    f.add_argument("--samples", type=int, default=1, help="samples per period (blade passages)")
    f.add_argument("--no-trim", action="store_true", help="analyse at zero controls, untrimmed")
    f.add_argument("--json", metavar="FILE")

    s = sub.add_parser("stabilize", help="stabilize a model with no trim constraints")
    common(s)
    s.add_argument("--measure", default="all", help="all | comma-separated state names")
    s.add_argument("--no-control", action="store_true", help="free response, no feedback")
    s.add_argument("--periods", type=int, default=None,
                   help="periods to fly (default: the model's; ground-resonance 150, 40 free; "
                   "else 50)")
    s.add_argument("--x0", action="append", default=[], metavar="NAME=VALUE",
                   help="initial disturbance, repeatable (model units; 'deg' suffix for degrees, "
                   "e.g. roll=2deg); states not named start at zero. Default: the model's "
                   "(ground-resonance: roll = 1 deg), else zeros")
    s.add_argument("--json", metavar="FILE")
    s.add_argument("--plot", metavar="FILE")
    s.add_argument("--quiet", action="store_true")

    sw = sub.add_parser("sweep", help="trim/Floquet/stabilize over a parameter grid, rows "
                        "written as each case finishes")
    common(sw)
    sw.add_argument("--grid", action="append", default=[], metavar="NAME=START:STOP:COUNT",
                    help="a swept parameter (repeatable; several give their product); also "
                    "NAME=v1,v2,...")
    sw.add_argument("--task", default="floquet", choices=["trim", "floquet", "stabilize"])
    sw.add_argument("--out", required=True, metavar="FILE", help="the sweep file (.csv)")
    sw.add_argument("--backend", default="local", choices=["local", "dask"])
    sw.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="dask scheduler address (default: start a LocalCluster)")
    sw.add_argument("--workers", type=int, default=None,
                    help="worker processes (default: the cores; dask LocalCluster: 2)")
    sw.add_argument("--resume", action="store_true", help="skip the cases already in FILE")
    sw.add_argument("--no-warm-start", action="store_true",
                    help="start every case cold (no continuation along the grid)")
    sw.add_argument("--compare-cold", action="store_true",
                    help="also run warm-started cases cold, to report the periods saved")
    sw.add_argument("--samples", type=int, default=None, help="samples per period")
    sw.add_argument("--tol", type=float, default=None)
    sw.add_argument("--max-periods", type=int, default=None)
    sw.add_argument("--method", default=None, choices=["autopilot", "newton"])
    sw.add_argument("--quiet", action="store_true")

    ps = sub.add_parser("plot-sweep", help="plot a sweep file: a line for one swept parameter, "
                        "a heat map for two, |multiplier| = 1 marked")
    ps.add_argument("file", help="a sweep file written by `rotortrim sweep`")
    ps.add_argument("--y", default="max_multiplier", help="the column to plot")
    ps.add_argument("--x", default=None, help="the swept parameter on the x axis")
    ps.add_argument("--out", default=None, metavar="PNG", help="default: FILE with .png")

    pp = sub.add_parser("paper", help="reproduce the paper's cases and figures")
    pp.add_argument("--out", default="paper-out", help="output directory")
    pp.add_argument("--quiet", action="store_true")
    return p


COMMANDS = {"models": cmd_models, "trim": cmd_trim, "floquet": cmd_floquet,
            "stabilize": cmd_stabilize, "sweep": cmd_sweep,
            "plot-sweep": cmd_plot_sweep}


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.command == "paper":
            from .paper import run_paper

            return run_paper(args.out, quiet=args.quiet)
        return COMMANDS[args.command](args)
    except (CliError, RotortrimError, ValueError, TypeError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"rotortrim: error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("rotortrim: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `rotortrim models | head`: stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
