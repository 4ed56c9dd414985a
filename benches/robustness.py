#!/usr/bin/env python3
"""The auto-pilot's robustness map (issue 11): every strategy, and Newton shooting, over a grid
of flap-lag-torsion rotors, from Θ = 0, x0 = 0, to tol 1e-6.

The grid: μ ∈ {0, 0.1, …, 0.5}, ω_ζ ∈ {0.5, 0.7, 0.9, 1.2} per rev, lag damper dpl ∈ {−0.02,
0.04, 0.10} (72 rotors, stable and unstable), each with all states measured and with the trim
errors only. For each strategy: the converged fraction, the periods flown to 1e-6 (median and
worst), the periods spent on Jacobians, the designs and the wall time; each point where a
strategy fails and Newton converges is listed with its multipliers.

Writes benches/results/robustness.json, robustness.md and robustness.png. Usage:
``python benches/robustness.py [--quick] [--out DIR] [--max-periods N]``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import time
from pathlib import Path

import numpy as np
import rotortrim

ROOT = Path(__file__).resolve().parents[1]

MU = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]
OMEGA_ZETA = [0.5, 0.7, 0.9, 1.2]
DPL = [-0.02, 0.04, 0.10]

#: (label, trim options), each at its default rate (1 for paper, 0.9 for the others).
STRATEGIES = [
    ("paper", {"strategy": "paper"}),
    ("scheduled", {"strategy": "scheduled"}),
    ("secant", {"strategy": "secant"}),
]
MEASURES = ["all", "trim-errors"]
TOL = 1e-6


def run_point(params: dict, max_periods: int) -> dict:
    model = rotortrim.models.flap_lag_torsion(**params)
    out = {"params": params, "runs": {}}
    t0 = time.perf_counter()
    try:
        newton = rotortrim.trim(model, method="newton", tol=1e-10, max_periods=50)
        out["newton"] = {"converged": bool(newton.converged), "iterations": newton.iterations,
                         "periods_flown": newton.periods_flown,
                         "periods_jacobian": newton.periods_jacobian,
                         "seconds": time.perf_counter() - t0,
                         "max_multiplier": newton.floquet.spectral_radius if newton.floquet else None,
                         "controls": newton.controls.tolist()}
    except rotortrim.RotortrimError as exc:
        newton = None
        out["newton"] = {"converged": False, "error": str(exc).splitlines()[0]}
    for (label, opts), measure in itertools.product(STRATEGIES, MEASURES):
        key = f"{label}/{measure}"
        t0 = time.perf_counter()
        try:
            res = rotortrim.trim(model, measure=measure, tol=TOL, max_periods=max_periods,
                                 floquet=False, **opts)
            row = {"converged": bool(res.converged), "periods_to_1e-6": res.periods_to(TOL),
                   "periods_flown": res.periods_flown, "periods_jacobian": res.periods_jacobian,
                   "designs": res.designs, "seconds": time.perf_counter() - t0}
            if res.converged and newton is not None and newton.converged:
                row["minus_newton"] = float(np.max(np.abs(res.controls - newton.controls)))
        except rotortrim.SimulationDiverged as exc:
            row = {"converged": False, "diverged": True, "error": str(exc).splitlines()[0],
                   "seconds": time.perf_counter() - t0}
        except rotortrim.RotortrimError as exc:
            row = {"converged": False, "error": str(exc).splitlines()[0],
                   "seconds": time.perf_counter() - t0}
        out["runs"][key] = row
    return out


def summarize(points: list[dict]) -> dict:
    keys = [f"{s}/{m}" for (s, _), m in itertools.product(STRATEGIES, MEASURES)]
    table = {}
    for key in keys + ["newton"]:
        rows = [p["newton"] if key == "newton" else p["runs"][key] for p in points]
        ok = [r for r in rows if r.get("converged")]
        periods = [r["periods_flown"] for r in ok] if key == "newton" else \
            [r["periods_to_1e-6"] for r in ok if r.get("periods_to_1e-6")]
        table[key] = {
            "converged": len(ok), "points": len(rows),
            "fraction": len(ok) / len(rows) if rows else 0.0,
            "median_periods": float(np.median(periods)) if periods else None,
            "worst_periods": int(max(periods)) if periods else None,
            "median_periods_jacobian": float(np.median([r["periods_jacobian"] for r in ok]))
            if ok else None,
            "seconds": float(sum(r.get("seconds", 0.0) for r in rows)),
        }
    failures = []
    for p in points:
        if not p["newton"].get("converged"):
            continue
        for key, r in p["runs"].items():
            if not r.get("converged"):
                failures.append({"params": p["params"], "run": key,
                                 "max_multiplier": p["newton"].get("max_multiplier"),
                                 "why": r.get("error", "not converged in the periods allowed")})
    return {"table": table, "failures_where_newton_converged": failures}


def markdown(summary: dict, n_points: int, max_periods: int) -> str:
    lines = [f"# Robustness map ({n_points} flap-lag-torsion rotors, from Θ = 0, tol {TOL:g}, "
             f"at most {max_periods} periods)", "",
             "| run | converged | median periods to 1e-6 | worst | median periods on Jacobians "
             "| wall time (s) |", "|---|---|---|---|---|---|"]
    for key, r in summary["table"].items():
        lines.append(f"| {key} | {r['converged']}/{r['points']} ({100 * r['fraction']:.0f} %) | "
                     f"{r['median_periods']} | {r['worst_periods']} | "
                     f"{r['median_periods_jacobian']} | {r['seconds']:.1f} |")
    fails = summary["failures_where_newton_converged"]
    lines += ["", f"Points where a strategy failed and Newton converged: {len(fails)}"]
    for f in fails:
        lines.append(f"- {f['run']} at {f['params']}: max|Λ| = {f['max_multiplier']:.4f}; "
                     f"{f['why']}")
    return "\n".join(lines) + "\n"


def plot(points: list[dict], summary: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = list(summary["table"])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 7), constrained_layout=True)
    frac = [100 * summary["table"][k]["fraction"] for k in keys]
    a1.bar(range(len(keys)), frac, color=["C0" if "all" in k else "C1" for k in keys])
    a1.set_xticks(range(len(keys)), keys, rotation=20, fontsize=8)
    a1.set_ylabel("converged (%)")
    a1.set_ylim(0, 105)
    for i, k in enumerate(keys):
        rows = [p["newton"] if k == "newton" else p["runs"][k] for p in points]
        per = [r["periods_flown"] if k == "newton" else r.get("periods_to_1e-6")
               for r in rows if r.get("converged")]
        per = [v for v in per if v]
        jitter = np.linspace(-0.25, 0.25, len(per)) if per else []
        a2.scatter(np.full(len(per), i) + jitter, per, s=8, alpha=0.6)
    a2.set_yscale("log")
    a2.set_xticks(range(len(keys)), keys, rotation=20, fontsize=8)
    a2.set_ylabel("periods flown to 1e-6 (Newton: iterations)")
    a2.grid(alpha=0.3)
    fig.suptitle("Auto-pilot strategies over 72 flap-lag-torsion rotors (μ 0–0.5, ω_ζ 0.5–1.2, "
                 "dpl −0.02–0.10)", fontsize=10)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="a 2 x 2 x 2 corner of the grid")
    ap.add_argument("--max-periods", type=int, default=300)
    ap.add_argument("--out", default=str(ROOT / "benches" / "results"))
    args = ap.parse_args(argv)
    grid = (([0.0, 0.4], [0.7, 1.2], [-0.01, 0.10]) if args.quick else (MU, OMEGA_ZETA, DPL))
    points = []
    t0 = time.perf_counter()
    for mu, wz, dpl in itertools.product(*grid):
        points.append(run_point({"mu": mu, "omega_zeta": wz, "dpl": dpl}, args.max_periods))
        r = points[-1]["runs"]
        print(f"mu={mu:.1f} omega_zeta={wz:.2f} dpl={dpl:+.2f}: " + ", ".join(
            f"{k}={'ok ' + str(v.get('periods_to_1e-6')) if v.get('converged') else 'FAIL'}"
            for k, v in r.items()), flush=True)
    summary = summarize(points)
    summary["seconds_total"] = time.perf_counter() - t0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "robustness-quick" if args.quick else "robustness"
    (out / f"{stem}.json").write_text(json.dumps({"points": points, **summary}, indent=1))
    (out / f"{stem}.md").write_text(markdown(summary, len(points), args.max_periods))
    plot(points, summary, out / f"{stem}.png")
    print(markdown(summary, len(points), args.max_periods))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
