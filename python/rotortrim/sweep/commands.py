"""The command line of sweeps (wired in cli.py): ``rotortrim sweep`` and ``rotortrim
plot-sweep``."""

from __future__ import annotations

import math
import os
import sys

from .. import models
from ..errors import InputError
from ..plotting import plot_sweep
from .grid import parse_grid, parse_set
from .run import failed, sweep
from .store import SweepFileLocked, read_sweep
from .table import SweepResult

#: Exit codes of ``rotortrim sweep``: every case converged; some failed or did not converge;
#: bad input (raised, and mapped by cli.main); the sweep file cannot be used (locked by another
#: sweep, a missing input, an unwritable folder, a full disk).
EXIT_OK, EXIT_FAILED_CASES, EXIT_BAD_INPUT, EXIT_FILE = 0, 1, 2, 4


def _file_error(exc: OSError, path) -> int:
    if not isinstance(exc, SweepFileLocked) and exc.filename is None:
        raise exc  # not about a file (e.g. a Dask scheduler that does not answer)
    if isinstance(exc, SweepFileLocked):
        msg = str(exc)
    else:
        where = exc.filename or path
        msg = f"{where}: {exc.strerror or exc}"
    print(f"rotortrim: error: {msg}", file=sys.stderr)
    return EXIT_FILE


#: A grid with more cases than this is refused (its rows alone would not fit a working day).
MAX_CASES = 10**7

#: A grid with more cases than this says how many before it starts.
ANNOUNCE_CASES = 10**4


def cmd_sweep(args) -> int:
    """``rotortrim sweep``: run the sweep, print a summary (and the band of a 1-D stability
    sweep) on stdout; progress on stderr on a terminal."""
    grid = parse_grid(args.grid)
    cases = math.prod(len(v) for v in grid.values())
    shape = " × ".join(f"{len(v):,} {k}" for k, v in grid.items())
    if cases > MAX_CASES:
        raise InputError(f"the grid has {cases:,} cases ({shape}), more than {MAX_CASES:,}: "
                         f"split it into several sweeps")
    if cases > ANNOUNCE_CASES:
        print(f"rotortrim: {cases:,} cases ({shape}); rows are written as each finishes, Ctrl-C "
              f"stops the sweep and --resume continues it", file=sys.stderr, flush=True)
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
    try:
        folder = os.path.dirname(os.path.abspath(args.out))
        os.makedirs(folder, exist_ok=True)
        res = sweep(model, grid, task=args.task, warm_start=not args.no_warm_start,
                    backend=args.backend, scheduler=args.scheduler, workers=args.workers,
                    out=args.out, resume=args.resume,
                    retry_failed=getattr(args, "retry_failed", False),
                    progress=False if args.quiet else None, compare_cold=args.compare_cold,
                    **opts)
    except OSError as exc:  # the file cannot be used: locked, unwritable, disk full
        return _file_error(exc, args.out)
    try:
        print_summary(res, sys.stdout)
        sys.stdout.flush()
    except BrokenPipeError:  # e.g. `| head`: the rows are safe in the file
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    bad = [r for r in res.rows if failed(r)]
    if bad:
        print(f"rotortrim: {len(bad)} of {len(res.rows)} case(s) failed or did not converge (see "
              f"the error column of {res.out}); run them again with --retry-failed",
              file=sys.stderr)
        return EXIT_FAILED_CASES
    return EXIT_OK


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


def cmd_plot_sweep(args) -> int:
    """``rotortrim plot-sweep FILE``: a line plot or heat map of a sweep file."""
    try:
        res = read_sweep(args.file)
    except OSError as exc:  # a missing or unreadable file
        return _file_error(exc, args.file)
    out = args.out or os.path.splitext(args.file)[0] + ".png"
    plot_sweep(res, out, y=args.y, x=args.x)
    print(f"wrote {out}")
    return 0
