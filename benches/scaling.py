#!/usr/bin/env python3
"""How the cost grows with the number of states: the `ring` model for n = 10 … 2000 (issue 6).

For each n, in a fresh subprocess (so that its peak memory is its own): one Jacobian (exact, and
central differences), the DARE of the auto-pilot's discrete model (n + 3 states, unit weights),
and the whole auto-pilot trim ``rotortrim.trim(rotortrim.models.get("ring", n=n))`` broken down
into its parts (Jacobian, gains, simulated periods, Floquet analysis), with the peak resident
memory (resource.getrusage) and the peak of NumPy/Python allocations (tracemalloc).

Writes benches/results/scaling.json, scaling.md and scaling.png (log–log, with the exponents
p of cost ∝ n^p fitted over n ≥ 100). Usage:
``python benches/scaling.py [--sizes 10 20 50 …] [--no-central-above N] [--out DIR]``.

``--black-box`` (issue 12, case e) measures instead, per n and in a fresh subprocess each, the
trim of the ring from its three constraint outputs alone
(``rotortrim.trim(Simulator.from_model(ring, outputs=[]))``: OKID + ERA on the trim errors,
then the loop) against the full-state auto-pilot ``rotortrim.trim(ring, floquet=False)`` (an
n × n Jacobian and an (n + 3)-state DARE, so only up to ``--full-max``): the periods spent
identifying and flown, the seconds, the peak RSS, and where the hidden state ended (the trim
errors of one more period from it, and its periodicity). ``--unstable N`` adds the linear ring
(``cubic=0``) with one negatively damped oscillator (``unstable=0,
unstable_damping=--unstable-damping``) at those sizes. Writes
benches/results/scaling_black_box.json and .md. Usage:
``python benches/scaling.py --black-box [--bb-sizes 100 … 100000] [--full-max 2000]
[--unstable 100 10000]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_BLAS_VARS = ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")

CHILD = r"""
import json, resource, sys, time, tracemalloc
import numpy as np
import rotortrim
from rotortrim.jacobian import jacobian_full
from rotortrim.discrete import discrete_model
from rotortrim.floquet import floquet_of_monodromy

n, central = int(sys.argv[1]), sys.argv[2] == "1"
out = {"n": n}
m = rotortrim.models.get("ring", n=n)
x, th = np.zeros(n), np.zeros(3)

def timed(fn):
    t0 = time.perf_counter(); r = fn(); return time.perf_counter() - t0, r

out["jacobian_exact_s"], jr = timed(lambda: jacobian_full(m, x, th, difference="exact"))
if central:
    out["jacobian_central_s"], jc = timed(lambda: jacobian_full(m, x, th, difference="central"))
    out["exact_vs_central_maxdiff"] = float(np.max(np.abs(jc.J - jr.J)))
A, B = discrete_model(jr.J, n)
out["dare_s"], lqr = timed(lambda: rotortrim.dlqr(A, B))
out["dare_residual"] = float(lqr.residual)
out["period_s"] = min(timed(lambda: rotortrim.period_map(m, x, th))[0] for _ in range(5))
phi = jr.J[:n, :n] + np.eye(n)
out["floquet_eig_s"], _ = timed(lambda: floquet_of_monodromy(phi, m.period, m.state_names))
tracemalloc.start()
out["trim_s"], r = timed(lambda: rotortrim.trim(m))
out["tracemalloc_peak_mb"] = tracemalloc.get_traced_memory()[1] / 2**20
tracemalloc.stop()
out["trim_floquet_false_s"], r2 = timed(lambda: rotortrim.trim(m, floquet=False))
out["converged"] = bool(r.converged)
out["periods"] = int(r.iterations)
out["spectral_radius"] = float(r.floquet.spectral_radius)
out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(out))
"""


BB_CHILD = r"""
import json, resource, sys, time
import numpy as np
import rotortrim
from rotortrim.simulator import Simulator

n, mode, cu = int(sys.argv[1]), sys.argv[2], float(sys.argv[3])
# the unstable ring is the linear one (cubic = 0): from x0 = 0 its start-up transient grows by
# the unstable multiplier through the experiment, and with the cubic term that growth is
# nonlinear enough to spoil the identification (see docs/black_box.md, case e)
params = dict(n=n) if cu == 0 else dict(n=n, unstable=0, unstable_damping=cu, cubic=0.0)
m = rotortrim.models.get("ring", **params)
max_periods = 100 if cu == 0 else 400
out = {"n": n, "mode": mode, "unstable_damping": cu if cu else None}
t0 = time.perf_counter()
if mode == "outputs":
    sim = Simulator.from_model(m, outputs=[])
    r = rotortrim.trim(sim, max_periods=max_periods)
    out["periods_identify"] = int(r.periods_identify)
    out["periods_flown"] = int(r.periods_flown)
    out["reidentifications"] = int(r.reidentifications)
    out["order"] = int(r.identification.order)
    out["largest_identified_multiplier"] = float(np.abs(r.identification.multipliers[0]))
    x_end = sim.x
else:
    r = rotortrim.trim(m, floquet=False)
    out["periods_identify"] = 0  # the Jacobian is exact (variational equations), no extra periods
    out["periods_flown"] = int(r.iterations)
    x_end = None
out["seconds"] = time.perf_counter() - t0
out["converged"] = bool(r.converged)
out["controls"] = [float(v) for v in r.controls]
if x_end is not None:
    # the hidden state where the loop stopped: one more period at the final controls
    x1, g = rotortrim.period_map(m, x_end, r.controls)
    out["check_trim_error"] = float(np.max(np.abs(np.asarray(g) - m.targets)))
    out["check_periodicity"] = float(np.max(np.abs(np.asarray(x1) - x_end)))
out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(out))
"""


def run_black_box(n, mode, unstable_damping=0.0):
    """One black-box (``mode="outputs"``) or full-state (``"full"``) ring trim in a fresh
    subprocess; returns its measurements (a dict, see ``BB_CHILD``)."""
    env = {k: v for k, v in os.environ.items() if k not in _BLAS_VARS}
    p = subprocess.run([sys.executable, "-c", BB_CHILD, str(n), mode, repr(unstable_damping)],
                       capture_output=True, text=True, env=env)
    if p.returncode != 0:
        raise RuntimeError(f"n = {n}, {mode}: {p.stderr[-2000:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def black_box_main(args, outdir):
    rows = []
    plan = [(n, "full", 0.0) for n in args.bb_sizes if n <= args.full_max]
    plan += [(n, "outputs", 0.0) for n in args.bb_sizes]
    plan += [(n, mode, args.unstable_damping) for n in args.unstable
             for mode in (("full", "outputs") if n <= args.full_max else ("outputs",))]
    for n, mode, cu in plan:
        print(f"... n = {n}, {mode}{', unstable' if cu else ''}", file=sys.stderr, flush=True)
        rows.append(run_black_box(n, mode, cu))
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    # the controls from outputs against the full-state trim, where both ran
    full = {(r["n"], r["unstable_damping"]): r["controls"] for r in rows if r["mode"] == "full"}
    for r in rows:
        ref = full.get((r["n"], r["unstable_damping"]))
        if r["mode"] == "outputs" and ref is not None:
            r["max_control_difference_vs_full"] = max(abs(a - b) for a, b in zip(r["controls"], ref))
    (outdir / "scaling_black_box.json").write_text(json.dumps({"rows": rows}, indent=2))
    md = ["| n | ring | trim | periods identify + flown | seconds | peak RSS | converged | "
          r"check: max\|e\|, max\|Δx\| one more period | max\|ΔΘ\| vs full state |",
          "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        kind = ("stable" if r["unstable_damping"] is None
                else f"unstable: c_0 = {r['unstable_damping']:g}, α = 0")
        check = (f"{r['check_trim_error']:.1e}, {r['check_periodicity']:.1e}"
                 if "check_trim_error" in r else "—")
        diff = r.get("max_control_difference_vs_full")
        md.append(f"| {r['n']} | {kind} | {'from outputs' if r['mode'] == 'outputs' else 'full state'}"
                  f" | {r['periods_identify']} + {r['periods_flown']} | {r['seconds']:.2f} | "
                  f"{r['peak_rss_mb']:.0f} MB | {'yes' if r['converged'] else 'NO'} | {check} | "
                  f"{'—' if diff is None else f'{diff:.1e}'} |")
    md.append("")
    md.append("One fresh process per row (peak RSS is that process's, Python and NumPy included). "
              "From outputs: `rotortrim.trim(Simulator.from_model(ring, outputs=[]))`, tol 1e-6, "
              "the three trim errors the only measurements; full state: "
              "`rotortrim.trim(ring, floquet=False)` (exact n × n Jacobian, DARE on n + 3 states). "
              "The check integrates one more period from the hidden state where the loop stopped.")
    text = "\n".join(md) + "\n"
    (outdir / "scaling_black_box.md").write_text(text)
    print(text)


def run_one(n, central):
    env = {k: v for k, v in os.environ.items() if k not in _BLAS_VARS}
    p = subprocess.run([sys.executable, "-c", CHILD, str(n), "1" if central else "0"],
                       capture_output=True, text=True, env=env)
    if p.returncode != 0:
        raise RuntimeError(f"n = {n}: {p.stderr[-2000:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def fit(ns, ts, nmin=100):
    import numpy as np

    pts = [(n, t) for n, t in zip(ns, ts) if n >= nmin and t is not None and t > 0]
    if len(pts) < 2:
        return None
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


SERIES = [("jacobian_exact_s", "Jacobian, exact (2 threads)"),
          ("jacobian_central_s", "Jacobian, central FD (2 threads)"),
          ("dare_s", "DARE (n + 3 states)"),
          ("floquet_eig_s", "Floquet (eigen-decomposition)"),
          ("trim_s", "whole trim (auto-pilot + Floquet)"),
          ("period_s", "one period (RK4)")]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[10, 20, 50, 100, 200, 500, 1000, 2000])
    ap.add_argument("--no-central-above", type=int, default=2000,
                    help="skip the central-difference Jacobian above this n")
    ap.add_argument("--out", default=str(ROOT / "benches" / "results"))
    ap.add_argument("--replot", action="store_true",
                    help="redo the table, fits and plot from an existing scaling.json")
    ap.add_argument("--black-box", action="store_true",
                    help="trim from the constraint outputs alone against the full state "
                         "(scaling_black_box.json/.md)")
    ap.add_argument("--bb-sizes", type=int, nargs="*",
                    default=[100, 300, 1000, 2000, 10000, 30000, 100000, 200000],
                    help="sizes n of the --black-box mode")
    ap.add_argument("--full-max", type=int, default=2000,
                    help="--black-box: largest n trimmed with the full state too")
    ap.add_argument("--unstable", type=int, nargs="*", default=[100, 10000],
                    help="--black-box: sizes of the ring with oscillator 0 negatively damped")
    ap.add_argument("--unstable-damping", type=float, default=-0.1,
                    help="--black-box: that oscillator's damping c_0 (per rev)")
    args = ap.parse_args(argv)
    outdir = Path(args.out)
    outdir.mkdir(parents=True, exist_ok=True)
    if args.black_box:
        return black_box_main(args, outdir)
    if args.replot:
        rows = json.loads((outdir / "scaling.json").read_text())["rows"]
    else:
        rows = []
        for n in args.sizes:
            print(f"... n = {n}", file=sys.stderr, flush=True)
            rows.append(run_one(n, n <= args.no_central_above))
            print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    ns = [r["n"] for r in rows]
    exps = {key: fit(ns, [r.get(key) for r in rows]) for key, _ in SERIES}
    exps_big = {key: fit(ns, [r.get(key) for r in rows], nmin=500) for key, _ in SERIES}
    (outdir / "scaling.json").write_text(json.dumps({"rows": rows, "exponents": exps,
                                                     "exponents_n_ge_500": exps_big}, indent=2))

    def f(t):
        if t is None:
            return "—"
        return f"{t * 1e6:.0f} µs" if t < 1e-3 else (f"{t * 1e3:.1f} ms" if t < 1 else f"{t:.2f} s")

    md = ["| n | Jacobian exact | Jacobian central | DARE | Floquet eig | one period | "
          "whole trim | periods | peak RSS | tracemalloc peak |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['n']} | {f(r['jacobian_exact_s'])} | {f(r.get('jacobian_central_s'))} | "
                  f"{f(r['dare_s'])} | {f(r['floquet_eig_s'])} | {f(r['period_s'])} | "
                  f"{f(r['trim_s'])} {'' if r['converged'] else '(NOT converged)'} | "
                  f"{r['periods']} | {r['peak_rss_mb']:.0f} MB | {r['tracemalloc_peak_mb']:.0f} MB |")
    md.append("")
    md.append("Single runs (the period: best of 5) in a fresh process each; below n ≈ 100 the "
              "first call's costs (rayon's thread pool starting) and the background load "
              "dominate, hence e.g. the exact Jacobian at n = 20.")
    md.append("")
    md.append("Fitted exponents p (cost ∝ n^p, n ≥ 100): " + ", ".join(
        f"{label} {exps[key]:.2f}" for key, label in SERIES if exps[key] is not None) + ".")
    md.append("")
    md.append("Over the top sizes only (n ≥ 500), where the O(n³) kernels dominate: " + ", ".join(
        f"{label} {exps_big[key]:.2f}" for key, label in SERIES if exps_big[key] is not None)
        + ".")
    text = "\n".join(md) + "\n"
    (outdir / "scaling.md").write_text(text)
    print(text)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 5))
        for key, label in SERIES:
            pts = [(r["n"], r[key]) for r in rows if r.get(key)]
            if not pts:
                continue
            p = exps[key]
            q = exps_big[key]
            ax.loglog(*zip(*pts), "o-", label=f"{label}" + (f"  (n^{p:.2f}" if p else "")
                      + (f"; n^{q:.2f} for n ≥ 500)" if q else (")" if p else "")))
        ax.set_xlabel("states n")
        ax.set_ylabel("seconds")
        ax.set_title("ring model: cost against the number of states (2 cores)\n"
                     "exponents fitted over n ≥ 100 and n ≥ 500", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(outdir / "scaling.png", dpi=110)
    except ImportError:
        print("matplotlib not installed: no plot", file=sys.stderr)


if __name__ == "__main__":
    main()
