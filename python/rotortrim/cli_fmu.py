"""``rotortrim fmu``: trim or stabilize an FMI 2.0/3.0 co-simulation FMU from the command line,
from its constraint averages and outputs alone (the FMU's state is never read)."""

from __future__ import annotations

import sys

import numpy as np

from .errors import EXIT_NOT_CONVERGED, InputError, StabilizationFailed


def _names(text: str | None, option: str, *, empty_ok: bool = True) -> list[str]:
    names = [s.strip() for s in (text or "").split(",") if s.strip()]
    if not names and not empty_ok:
        raise InputError(f"{option} needs at least one FMU variable name")
    return names


def _numbers(text: str | None, option: str) -> list[float] | None:
    if text is None:
        return None
    try:
        return [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise InputError(f"{option} expects comma-separated numbers, got {text!r}") from None


def _parameters(items: list[str]) -> dict[str, float]:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise InputError(f"--set expects NAME=VALUE, got {item!r}")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise InputError(f"--set {name.strip()}: {value!r} is not a number") from None
    return out


def add_parser(sub, make) -> None:
    """The ``fmu`` subcommand on the CLI's subparsers (``make(sub, name, help)`` builds one)."""
    f = make(sub, "fmu", "trim or stabilize an FMI 2.0/3.0 co-simulation FMU from its outputs "
             "alone (its state is hidden: identified by OKID/ERA, then flown; docs/black_box.md)")
    f.add_argument("path", help="the .fmu file")
    f.add_argument("--task", default="trim", choices=["trim", "stabilize"],
                   help="hold the constraints at their targets (trim), or stabilize the "
                   "periodic solution from the outputs (no constraints held)")
    f.add_argument("--controls", required=True, metavar="NAMES",
                   help="comma-separated FMU inputs that are the controls, held over a period")
    f.add_argument("--constraints", default="", metavar="NAMES",
                   help="comma-separated FMU variables: the trim constraints (see --kind)")
    f.add_argument("--targets", default=None, metavar="VALUES",
                   help="comma-separated targets of the constraints (none given: all 0)")
    f.add_argument("--kind", default="integral", choices=["integral", "mean", "sample"],
                   help="how a constraint variable gives the period mean: a running integral "
                   "the FMU accumulates, the period's mean itself, or the integrand sampled at "
                   "--substeps points (trapezoidal rule)")
    f.add_argument("--substeps", type=int, default=1,
                   help="communication steps per period (more for --kind sample)")
    f.add_argument("--outputs", default="", metavar="NAMES",
                   help="comma-separated FMU outputs measured at each period's end")
    f.add_argument("--period", type=float, required=True,
                   help="the sampling interval in the FMU's time unit (one rotor revolution)")
    f.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="set an FMU parameter before it starts (repeatable)")
    f.add_argument("--method", default="auto", choices=["auto", "okid", "pulses", "predictive"],
                   help="how the period map is identified: trim — auto (OKID/ERA, the predictive "
                   "route if that fails), okid, pulses (from a saved FMU state), predictive "
                   "(step responses every period); stabilize — auto or okid (OKID/ERA), pulses")
    f.add_argument("--tol", type=float, default=None,
                   help="tolerance (none given: trim 1e-6 on the constraint errors, stabilize "
                   "1e-8 on the output increments)")
    f.add_argument("--max-periods", type=int, default=300, help="bound on the periods flown")
    f.add_argument("--json", metavar="FILE", default=None,
                   help="write the result as JSON (folders are created)")
    f.add_argument("--quiet", action="store_true", help="no progress line (a terminal only)")


def cmd_fmu(args, prepare, progress_line) -> int:
    """Run ``rotortrim fmu``; ``prepare`` checks an output path, ``progress_line`` is the CLI's
    progress context."""
    from .blackbox import trim_black_box
    from .fmu import FMUSimulator
    from .stabilize import stabilize

    prepare(args.json)
    controls = _names(args.controls, "--controls", empty_ok=False)
    constraints = _names(args.constraints, "--constraints")
    outputs = _names(args.outputs, "--outputs")
    targets = _numbers(args.targets, "--targets")
    if args.task == "trim" and not constraints:
        raise InputError("--task trim needs --constraints (use --task stabilize for none)")
    ident = "okid" if args.method == "auto" else args.method
    if args.task == "stabilize" and ident == "predictive":
        raise InputError("--method predictive is for --task trim; stabilize identifies by okid or "
                         "pulses")
    with FMUSimulator(args.path, controls=controls, constraints=constraints, outputs=outputs,
                      period=args.period, targets=targets, constraint_kind=args.kind, substeps=args.substeps,
                      parameters=_parameters(args.set)) as sim:
        try:
            with progress_line(args.quiet, f"{args.task} {args.path}") as prog:
                if args.task == "trim":
                    res = trim_black_box(sim, tol=args.tol or 1e-6, max_periods=args.max_periods,
                                         method=args.method, progress=prog)
                else:
                    res = stabilize(sim, tol=args.tol or 1e-8, periods=args.max_periods,
                                    progress=prog, black_box={"identification": ident})
                prog.finish(res.converged)
        except StabilizationFailed as exc:
            print(f"rotortrim: {exc}", file=sys.stderr)
            if args.json and exc.result is not None:
                exc.result.to_json(args.json)
            return EXIT_NOT_CONVERGED
    status = "converged" if res.converged else "NOT converged"
    print(f"{args.task} of {args.path} from its outputs: {status}; {res.periods_identify} periods "
          f"identifying, {res.periods_flown} flown")
    for name, v in zip(sim.control_names, res.controls):
        print(f"  {name:<12} = {v:+.10g}")
    lam = np.abs(res.identification.multipliers)
    print(f"  identified order {res.identification.order}, largest |multiplier| "
          f"{lam.max(initial=0.0):.6f} ({'UNSTABLE' if lam.max(initial=0.0) > 1 else 'stable'} "
          "without the loop)")
    if args.json:
        res.to_json(args.json)
    return 0 if res.converged else EXIT_NOT_CONVERGED
