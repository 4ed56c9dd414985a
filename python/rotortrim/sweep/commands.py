"""The command line of sweeps (wired in cli.py): ``rotortrim sweep`` and ``rotortrim
plot-sweep``."""

from __future__ import annotations

import os
import sys

from .. import models
from ..errors import InputError
from ..plotting import plot_sweep
from .grid import parse_grid, parse_set
from .run import sweep
from .store import read_sweep
from .table import SweepResult


def cmd_sweep(args) -> int:
    """``rotortrim sweep``: run the sweep, print a summary (and the band of a 1-D stability
    sweep) on stdout; progress on stderr on a terminal."""
    grid = parse_grid(args.grid)
    params = parse_set(args.set)
    kw = {"constraints": args.constraints} if args.constraints else {}
    clash = sorted(set(grid) & set(params))
    if clash:
        raise InputError(f"{', '.join(clash)} both swept (--grid) and fixed (--set)")
    # validate names first, then build the model away from the grid's first point
    model = models.get(args.model, **kw, **params) if (params or kw) else args.model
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
    """The counts of the run, the warm-start saving, and for a one-parameter stability sweep of
    at most 200 points the table of max|Λ| and the interpolated band edges."""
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
    res = read_sweep(args.file)
    out = args.out or os.path.splitext(args.file)[0] + ".png"
    plot_sweep(res, out, y=args.y, x=args.x)
    print(f"wrote {out}")
    return 0
