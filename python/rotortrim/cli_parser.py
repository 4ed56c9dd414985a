"""The ``rotortrim`` command line's arguments: every option with its help and its default."""

from __future__ import annotations

import argparse
from importlib.metadata import version

from .autopilot import STRATEGIES
from .cli_fmu import add_parser as add_fmu_parser
from .errors import EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_FILE, EXIT_INTERRUPTED, EXIT_NOT_CONVERGED

#: What ``rotortrim --help`` says the tool does.
DESCRIPTION = """rotortrim: trim and stabilize periodic-coefficient (rotor) systems from the command line.

Trims a model with the paper's discrete auto-pilot (or Newton shooting), stabilizes one with no
trim constraints, gives the Floquet multipliers of its periodic orbit, sweeps its parameters,
and reproduces the paper's cases. A thin layer over the Python API (import rotortrim).

Progress goes to stderr on a terminal only; results go to stdout.
"""

EXIT_CODES = f"""exit status:
  0    success
  {EXIT_NOT_CONVERGED}    a trim did not converge, or some cases of a sweep failed
  {EXIT_BAD_INPUT}    bad input: an unknown model or parameter, NaN, a malformed option
  {EXIT_DIVERGED}    the simulation diverged (the history up to that period is still written)
  {EXIT_FILE}    a file could not be read or written (the path and the cause are printed)
  {EXIT_INTERRUPTED}  interrupted (Ctrl-C)
"""


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Show every option's default, and keep the description's and epilog's line breaks."""


def _sub(sub, name: str, help: str):
    return sub.add_parser(name, help=help, description=help, formatter_class=_Formatter,
                          epilog=EXIT_CODES)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rotortrim", description=DESCRIPTION, epilog=EXIT_CODES,
                                formatter_class=_Formatter)
    p.add_argument("--version", action="version", version=f"rotortrim {version('rotortrim')}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    _sub(sub, "models", "list the built-in models with their parameters and defaults")

    def common(sp):
        sp.add_argument("model", help="built-in model name (see 'rotortrim models')")
        sp.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="set a model parameter (repeatable)")
        sp.add_argument("--constraints", default=None,
                        help="constraint set, for models that have several (default: the "
                        "model's first)")
        sp.add_argument("--steps", type=int, default=None,
                        help="RK4 steps per period (default: the model's own)")

    def outputs(sp, plot=True):
        sp.add_argument("--json", metavar="FILE", default=None,
                        help="write the result as JSON (folders are created)")
        if plot:
            sp.add_argument("--plot", metavar="FILE", default=None,
                            help="write a figure (PNG, PDF or SVG by the suffix)")
        sp.add_argument("--matrices", action="store_true",
                        help="also write the discrete model's matrices (A, B, G, L) beside the "
                        "JSON, as FILE.npz (the JSON leaves them out)")
        sp.add_argument("--quiet", action="store_true",
                        help="no progress line (it shows only on a terminal anyway)")

    t = _sub(sub, "trim", "trim a model with the discrete auto-pilot (or Newton shooting)")
    common(t)
    t.add_argument("--measure", default="all",
                   help="what the loop measures: all | trim-errors | comma-separated names")
    t.add_argument("--method", default="autopilot", choices=["autopilot", "newton"],
                   help="the discrete auto-pilot, or Newton periodic shooting (a cross-check)")
    t.add_argument("--observer", default="current", choices=["current", "paper"],
                   help="the estimator when not everything is measured")
    t.add_argument("--strategy", default="paper", choices=list(STRATEGIES),
                   help="how the gains follow the orbit: one design at the initial guess "
                   "(paper), re-designed every period from the exact Jacobian of the period "
                   "flown (scheduled), or by Broyden updates (secant); see docs/autopilot.md")
    t.add_argument("--rate", type=float, default=None,
                   help="prescribed rate α in (0, 1] of the controller and the observer: every "
                   "closed-loop eigenvalue inside |z| < α (default: 1, the paper's unit-weight "
                   "design, for --strategy paper; 0.9 for the others)")
    t.add_argument("--max-periods", type=int, default=100,
                   help="bound on the periods flown (Newton: iterations)")
    t.add_argument("--tol", type=float, default=1e-6,
                   help="tolerance on max|g - d| and max|dx| per period")
    outputs(t)

    f = _sub(sub, "floquet", "Floquet multipliers of the (trimmed) periodic orbit")
    common(f)
    f.add_argument("--samples", type=int, default=1, help="samples per period (blade passages)")
    f.add_argument("--no-trim", action="store_true", help="analyse at zero controls, untrimmed")
    f.add_argument("--json", metavar="FILE", default=None,
                   help="write the multipliers and modes as JSON (folders are created)")

    s = _sub(sub, "stabilize", "stabilize a model with no trim constraints")
    common(s)
    s.add_argument("--measure", default="all", help="all | comma-separated state names")
    s.add_argument("--no-control", action="store_true", help="free response, no feedback")
    s.add_argument("--periods", type=int, default=None,
                   help="periods to fly (default: the model's own, controlled or free; 50 unless "
                   "the model declares otherwise)")
    s.add_argument("--hold", action="append", default=[], metavar="NAME=VALUE",
                   help="stabilize to a chosen equilibrium: hold the period mean of a state at a "
                   "value (repeatable; 'deg' suffix for degrees, e.g. roll=0)")
    s.add_argument("--x0", action="append", default=[], metavar="NAME=VALUE",
                   help="initial disturbance, repeatable (model units; 'deg' suffix for degrees, "
                   "e.g. roll=2deg); states not named start at zero (default: the model's own "
                   "disturbance, e.g. a roll step of 1 deg, else zeros)")
    outputs(s)

    sw = _sub(sub, "sweep", "trim/Floquet/stabilize over a parameter grid, rows written as each "
              "case finishes")
    common(sw)
    sw.add_argument("--grid", action="append", default=[], metavar="NAME=START:STOP:COUNT",
                    help="a swept parameter (repeatable; several give their product); also "
                    "NAME=v1,v2,...")
    sw.add_argument("--task", default="floquet", choices=["trim", "floquet", "stabilize"],
                    help="what runs at each grid point")
    sw.add_argument("--out", required=True, metavar="FILE",
                    help="the sweep file (.csv, or .parquet with pyarrow)")
    sw.add_argument("--backend", default="local", choices=["local", "dask"],
                    help="worker processes on this machine, or a Dask cluster")
    sw.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="dask scheduler address (default: start a LocalCluster)")
    sw.add_argument("--workers", type=int, default=None,
                    help="worker processes (default: the cores; dask LocalCluster: 2)")
    sw.add_argument("--resume", action="store_true", help="skip the cases already in FILE")
    sw.add_argument("--retry-failed", action="store_true",
                    help="with --resume: run again the cases that failed")
    sw.add_argument("--no-warm-start", action="store_true",
                    help="start every case cold (no continuation along the grid)")
    sw.add_argument("--compare-cold", action="store_true",
                    help="also run warm-started cases cold, to report the periods saved")
    sw.add_argument("--samples", type=int, default=None,
                    help="samples per period (default: 1)")
    sw.add_argument("--tol", type=float, default=None, help="tolerance (default: the task's)")
    sw.add_argument("--max-periods", type=int, default=None,
                    help="bound on periods per case (default: the task's)")
    sw.add_argument("--method", default=None, choices=["autopilot", "newton"],
                    help="trim method (default: autopilot)")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")

    ps = _sub(sub, "plot-sweep", "plot a sweep file: a line for one swept parameter, a heat map "
              "for two, |multiplier| = 1 marked")
    ps.add_argument("file", help="a sweep file written by 'rotortrim sweep'")
    ps.add_argument("--y", default="max_multiplier", help="the column to plot")
    ps.add_argument("--x", default=None, help="the swept parameter on the x axis (default: "
                    "the first)")
    ps.add_argument("--out", default=None, metavar="PNG", help="the figure (default: FILE with "
                    ".png)")

    add_fmu_parser(sub, _sub)

    pp = _sub(sub, "paper", "reproduce the paper's cases and figures")
    pp.add_argument("--out", default="paper-out", help="output directory (created)")
    pp.add_argument("--quiet", action="store_true", help="print nothing but errors")
    return p
