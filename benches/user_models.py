#!/usr/bin/env python3
"""One Jacobian of the same model brought four ways, side by side in one run (issue 5).

Rows: the ``flap`` model as the built-in Rust model, as a numba ``@cfunc`` (called natively from
Rust, GIL released, columns in parallel), as vectorized Python (one call per RK4 stage for all
2(n + m) + 1 = 11 columns of the central-difference Jacobian) and as plain Python (one call per
stage and column). Every row computes the same central-difference Jacobian (128 RK4 steps, 11
integrations) and the script first checks that they agree to 1e-10.

Targets: numba within 2× of the built-in model; vectorized Python at least 10× faster than plain
Python. A second table shows how the vectorized advantage grows with the number of columns, on a
chain of N coupled oscillators (n = 2N states, 1 control, k = 4N + 3 columns).

Timing: ``timeit``, best of ``--repeat`` rounds, each the mean of an automatically sized loop.

Usage: ``python benches/user_models.py [--repeat 7] [--out benches/results]``; prints markdown
tables and writes ``user_models.json`` there.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import platform
import sys
import timeit
from pathlib import Path

import numpy as np
import rotortrim

ROOT = Path(__file__).resolve().parents[1]
BUILTIN = rotortrim.models.flap()
_p = BUILTIN.parameters
G8, P, MU, LAM = _p["gamma"] / 8.0, _p["P"], _p["mu"], _p["lam"]
META = dict(n_states=2, n_controls=3, period=2.0 * math.pi, targets=BUILTIN.targets)
X0, TH = np.array([0.05, -0.01]), np.array([0.1, 0.02, -0.03])


# The flap model as a user writes it: the definitions of examples/02_flap_user_models.py.
_spec = importlib.util.spec_from_file_location(
    "flap_user_models", ROOT / "examples" / "02_flap_user_models.py")
_example = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_example)
flap, flap_g = _example.flap, _example.flap_constraints


def numba_flap():
    rhs, g = _example.numba_cfuncs()
    return rotortrim.Model.from_numba(rhs, constraints=g, name="flap-numba", **META)


def best(stmt, repeat: int) -> float:
    """Seconds per call: the best of ``repeat`` rounds of an auto-sized loop (≥ 0.2 s each)."""
    t = timeit.Timer(stmt)
    number, _ = t.autorange()
    return min(t.repeat(repeat=repeat, number=number)) / number


def chain(n_osc: int, vectorized: bool):
    """N unit masses in a ring of springs with a periodic stiffness, a force on the first."""
    idx = np.arange(n_osc)

    def rhs(t, x, u):
        q, v = x[:n_osc], x[n_osc:]
        k = 1.0 + 0.2 * math.cos(t)
        acc = -k * (2.0 * q - q[(idx + 1) % n_osc] - q[(idx - 1) % n_osc]) - q - 0.05 * v
        acc[0] = acc[0] + u[0]
        return np.concatenate([v, acc])

    return rotortrim.Model.from_python(rhs, n_states=2 * n_osc, n_controls=1, period=2 * math.pi,
                                       steps_per_period=64, vectorized=vectorized,
                                       name=f"chain{n_osc}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--out", default=str(ROOT / "benches" / "results"))
    args = ap.parse_args(argv)

    models = {
        "built-in Rust": BUILTIN,
        "numba cfunc": numba_flap(),
        "vectorized Python": rotortrim.Model.from_python(
            flap, constraints=flap_g, vectorized=True, name="flap-vectorized", **META),
        "plain Python": rotortrim.Model.from_python(
            flap, constraints=flap_g, name="flap-python", **META),
    }
    J_ref = rotortrim.jacobian(BUILTIN, X0, TH, difference="central")
    rows = []
    for name, model in models.items():
        J = rotortrim.jacobian(model, X0, TH, difference="central")
        err = float(np.abs(J - J_ref).max())
        assert err <= 1e-10, f"{name}: Jacobian differs by {err:.2e}"
        t = best(lambda m=model: rotortrim.jacobian(m, X0, TH, difference="central"), args.repeat)
        rows.append({"model": name, "seconds": t, "max_abs_diff_vs_builtin": err})
    for name in ("built-in Rust", "numba cfunc"):
        m = models[name]
        t = best(lambda m=m: rotortrim.jacobian(m, X0, TH, difference="central", parallel=False),
                 args.repeat)
        rows.append({"model": f"{name}, serial", "seconds": t, "max_abs_diff_vs_builtin": None})
    by = {r["model"]: r["seconds"] for r in rows}
    for r in rows:
        r["vs_builtin"] = r["seconds"] / by["built-in Rust"]

    numba_ratio = by["numba cfunc"] / by["built-in Rust"]
    vec_speedup = by["plain Python"] / by["vectorized Python"]
    targets = {
        "numba_within_2x_of_builtin": {"ratio": numba_ratio, "met": numba_ratio <= 2.0},
        "vectorized_10x_faster_than_plain": {"speedup": vec_speedup, "met": vec_speedup >= 10.0},
    }

    scaling = []
    for n_osc in (1, 4, 16, 64):
        k = 2 * (2 * n_osc + 1) + 1
        x0, u = np.full(2 * n_osc, 0.01), np.zeros(1)
        mp, mv = chain(n_osc, False), chain(n_osc, True)
        np.testing.assert_allclose(rotortrim.jacobian(mv, x0, u), rotortrim.jacobian(mp, x0, u),
                                   atol=1e-9)
        tp = best(lambda: rotortrim.jacobian(mp, x0, u), max(3, args.repeat // 2))
        tv = best(lambda: rotortrim.jacobian(mv, x0, u), max(3, args.repeat // 2))
        scaling.append({"oscillators": n_osc, "states": 2 * n_osc, "columns": k,
                        "plain_seconds": tp, "vectorized_seconds": tv, "speedup": tp / tv})

    print("## One central-difference Jacobian of `flap` (128 RK4 steps, 11 integrations)\n")
    print("| model | time | × built-in | max abs diff vs built-in |")
    print("|---|---:|---:|---:|")
    for r in rows:
        diff = "" if r["max_abs_diff_vs_builtin"] is None else f"{r['max_abs_diff_vs_builtin']:.1e}"
        print(f"| {r['model']} | {r['seconds'] * 1e3:.3f} ms | {r['vs_builtin']:.2f} | {diff} |")
    print()
    print(f"- numba / built-in = {numba_ratio:.2f} (target ≤ 2: "
          f"{'met' if targets['numba_within_2x_of_builtin']['met'] else 'NOT met'})")
    print(f"- plain / vectorized Python = {vec_speedup:.1f} (target ≥ 10: "
          f"{'met' if targets['vectorized_10x_faster_than_plain']['met'] else 'NOT met'})")
    print("\n## Vectorized vs plain Python as the columns grow (ring of N oscillators, 64 steps)\n")
    print("| N | states | columns k | plain | vectorized | speedup |")
    print("|---:|---:|---:|---:|---:|---:|")
    for s in scaling:
        print(f"| {s['oscillators']} | {s['states']} | {s['columns']} | "
              f"{s['plain_seconds'] * 1e3:.2f} ms | {s['vectorized_seconds'] * 1e3:.2f} ms | "
              f"{s['speedup']:.1f} |")

    import numba

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = {
        "benchmark": "one central-difference Jacobian of flap, four ways",
        "machine": {"platform": platform.platform(), "processor": platform.processor(),
                    "cpus": os.cpu_count(), "python": sys.version.split()[0],
                    "numpy": np.__version__, "numba": numba.__version__,
                    "rayon_threads": os.environ.get("RAYON_NUM_THREADS")},
        "repeat": args.repeat,
        "rows": rows,
        "targets": targets,
        "scaling": scaling,
    }
    (out / "user_models.json").write_text(json.dumps(result, indent=1) + "\n")
    print(f"\nwrote {out / 'user_models.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
