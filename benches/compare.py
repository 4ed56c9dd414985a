#!/usr/bin/env python3
"""Side-by-side benchmarks of rotortrim against its peers, in one run on this machine (issue 6).

Rows (each rotortrim vs a peer on the same work at matched accuracy, with the ratio):

1. one period of flap-lag-torsion: rotortrim's RK4 (from Python; the pure-Rust criterion figure
   quoted when ``cargo bench`` has run) vs an RK4 of the same equations compiled with numba and
   vs scipy's ``solve_ivp`` (DOP853) at a tolerance whose error in x(T) matches the RK4's;
2. the Jacobian on 2 threads vs 1;
3. the DARE vs ``scipy.linalg.solve_discrete_are`` and python-control's ``dare``/``dlqr``
   (slycot), n = 4 … 500: time and relative residual ‖Res(P)‖_F / max(1, ‖P‖_F);
4. the whole trim of the paper's case 1: rotortrim's auto-pilot and Newton vs Newton shooting
   written on ``solve_ivp`` + ``scipy.optimize.root``;
5. exact Jacobian vs finite differences: accuracy of small multipliers and cost.

The equations for the peers are the SymPy derivation's (tools/derive_flap_lag_torsion.py),
lambdified. NumPy/SciPy run with OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE unset (the script
re-executes itself without them) and the BLAS that ran is reported (threadpoolctl).

Usage: ``python benches/compare.py [--quick] [--out benches/results]``; writes compare.md and
compare.json there and prints the table.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

_BLAS_VARS = ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")
if any(v in os.environ for v in _BLAS_VARS) and not os.environ.get("_COMPARE_REEXEC"):
    env = {k: v for k, v in os.environ.items() if k not in _BLAS_VARS}
    env["_COMPARE_REEXEC"] = ",".join(f"{v}={os.environ[v]}" for v in _BLAS_VARS if v in os.environ)
    os.execve(sys.executable, [sys.executable, *sys.argv], env)

import numpy as np  # noqa: E402
import rotortrim  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------- timing
def best_time(fn, *, min_total=0.3, repeats=5, max_loops=100000):
    """Best over ``repeats`` of the mean time per call, each repeat lasting ≥ min_total/repeats."""
    t0 = time.perf_counter()
    fn()
    once = max(time.perf_counter() - t0, 1e-7)
    loops = int(min(max_loops, max(1, (min_total / repeats) / once)))
    best = math.inf
    for _ in range(repeats if once < 2.0 else 1):
        t0 = time.perf_counter()
        for _ in range(loops):
            fn()
        best = min(best, (time.perf_counter() - t0) / loops)
    return best


def paired_best(*fns, min_total=0.6, repeats=15):
    """Best mean time per call of each function, their repeats interleaved (A B A B …) so that
    the other jobs on this shared machine weigh on each alike."""
    loops = []
    for fn in fns:
        fn()
        t0 = time.perf_counter()
        fn()
        once = max(time.perf_counter() - t0, 1e-7)
        loops.append(int(max(1, (min_total / repeats / len(fns)) / once)))
    best = [math.inf] * len(fns)
    for _ in range(repeats):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            for _ in range(loops[i]):
                fn()
            best[i] = min(best[i], (time.perf_counter() - t0) / loops[i])
    return best


def fmt_t(t):
    if t is None or not np.isfinite(t):
        return "—"
    if t < 1e-3:
        return f"{t * 1e6:.1f} µs"
    if t < 1.0:
        return f"{t * 1e3:.2f} ms"
    return f"{t:.2f} s"


# --------------------------------------------------------------------------- the equations
def load_derivation():
    path = ROOT / "tools" / "derive_flap_lag_torsion.py"
    spec = importlib.util.spec_from_file_location("derive_flap_lag_torsion", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


_PEERS: dict = {}


def peer_functions(model):
    """(accel(s, c, x6, th3) -> 3 accelerations, njit RK4 period, numpy rhs for solve_ivp)."""
    key = tuple(sorted(model.parameters.items()))
    if key not in _PEERS:
        _PEERS[key] = _peer_functions(model)
    return _PEERS[key]


def _peer_functions(model):
    """The SymPy accelerations, lambdified twice: with the parameters as run-time arguments (the
    same expressions and work as the Rust model, the headline peer) and with the parameters
    folded into constants by SymPy (specialized: fewer operations). Returns a dict with, for each
    kind ("args", "folded"), the numba RK4 period and the rhs for solve_ivp."""
    import numba
    import sympy as sp

    d = load_derivation()
    s, c = sp.Symbol("s"), sp.Symbol("c")
    acc = [sp.expand(e.xreplace(d._TRIG)) for e in d.accelerations()]
    params = model.parameters
    names = {"p": "P", "j_zeta": "J_zeta", "j_theta": "J_theta"}
    pvals = np.array([params[names.get(name, name)] for name in d._PARAM_RUST])
    values = dict(zip(d.PARAMS, pvals))
    out = {}
    for kind in ("args", "folded"):
        exprs = tuple(acc) if kind == "args" else tuple(e.xreplace(values) for e in acc)
        # the folded expressions take (and ignore) the parameters, so both have one signature
        accel = sp.lambdify((s, c, *d.STATES, *d.CONTROLS, *d.PARAMS), exprs, "math", cse=True)
        out[kind] = (_make_rk4(numba.njit(accel)), _make_rhs(accel), accel)
    out["params"] = pvals
    return out


def _make_rk4(accel_jit):
    import numba

    @numba.njit(cache=False)
    def rk4_period(x0, th, p, steps):
        h = 2.0 * math.pi / steps
        x = x0.copy()
        q = np.zeros(3)
        k = np.empty((4, 6))
        kg = np.empty((4, 3))
        st = np.empty(6)
        for i in range(steps):
            t = i * h
            for j in range(4):
                tt = t if j == 0 else (t + h if j == 3 else t + 0.5 * h)
                if j == 0:
                    for r in range(6):
                        st[r] = x[r]
                else:
                    a = h if j == 3 else 0.5 * h
                    for r in range(6):
                        st[r] = x[r] + a * k[j - 1, r]
                sn, cs = math.sin(tt), math.cos(tt)
                bdd, zdd, tdd = accel_jit(sn, cs, st[0], st[1], st[2], st[3], st[4], st[5],
                                          th[0], th[1], th[2], p[0], p[1], p[2], p[3], p[4],
                                          p[5], p[6], p[7], p[8], p[9], p[10])
                k[j, 0], k[j, 1], k[j, 2] = st[1], bdd, st[3]
                k[j, 3], k[j, 4], k[j, 5] = zdd, st[5], tdd
                kg[j, 0], kg[j, 1], kg[j, 2] = st[0], 2.0 * st[0] * cs, 2.0 * st[0] * sn
            for r in range(6):
                x[r] += h / 6.0 * (k[0, r] + 2.0 * (k[1, r] + k[2, r]) + k[3, r])
            for r in range(3):
                q[r] += h / 6.0 * (kg[0, r] + 2.0 * (kg[1, r] + kg[2, r]) + kg[3, r])
        return x, q / (2.0 * math.pi)

    return rk4_period


def _make_rhs(accel):
    def rhs_aug(t, y, th, p):
        """x' = f and the three constraint integrands as extra states (for solve_ivp)."""
        sn, cs = math.sin(t), math.cos(t)
        bdd, zdd, tdd = accel(sn, cs, *y[:6], *th, *p)
        return np.array([y[1], bdd, y[3], zdd, y[5], tdd, y[0], 2 * y[0] * cs, 2 * y[0] * sn])

    return rhs_aug


def solve_ivp_period(rhs_aug, x0, th, rtol, atol, p):
    from scipy.integrate import solve_ivp

    y0 = np.concatenate([x0, np.zeros(3)])
    sol = solve_ivp(rhs_aug, (0.0, 2 * math.pi), y0, method="DOP853", rtol=rtol, atol=atol,
                    args=(th, p))
    return sol.y[:6, -1], sol.y[6:, -1] / (2 * math.pi), sol.nfev


# --------------------------------------------------------------------------- rows
def criterion_estimate(name):
    """Mean of a criterion bench (seconds) from target/criterion, if it has run."""
    p = ROOT / "target" / "criterion" / name / "new" / "estimates.json"
    if not p.exists():
        return None
    return json.loads(p.read_text())["mean"]["point_estimate"] * 1e-9


def row_period(out, quick):
    m = rotortrim.models.get("flap-lag-torsion")
    x0 = np.array([0.025, 0.01, 0.015, 0.009, 0.06, 0.07])
    th = np.array([0.04, -0.026, 0.01])
    peers = peer_functions(m)
    p = peers["params"]
    steps = m.default_steps_per_period
    x_rt, g_rt = rotortrim.period_map(m, x0, th)
    rhs_ref = peers["args"][1]
    x_ref, _, _ = solve_ivp_period(rhs_ref, x0, th, 1e-13, 1e-15, p)
    err_rk4 = float(np.max(np.abs(x_rt - x_ref)))
    t_crit = criterion_estimate("period/flap-lag-torsion")
    res = {"steps": steps, "criterion_rust_s": t_crit, "rk4_error": err_rk4}
    rows = [(f"1. one period of flap-lag-torsion ({steps} RK4 steps, x(T) error {err_rk4:.1e})",
             "", "", "", "")]
    for kind, label in (("args", "same expressions, parameters as arguments"),
                        ("folded", "parameters folded into constants by SymPy")):
        rk4, rhs_aug, _ = peers[kind]
        x_nb, _ = rk4(x0, th, p, steps)
        t_rt, t_nb = paired_best(lambda: rotortrim.period_map(m, x0, th),
                                 lambda rk4=rk4: rk4(x0, th, p, steps))
        chosen = None
        for rtol in [1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 1e-8, 1e-9, 1e-10]:
            xs, _, nfev = solve_ivp_period(rhs_aug, x0, th, rtol, rtol * 1e-2, p)
            err = float(np.max(np.abs(xs - x_ref)))
            if err <= err_rk4:
                chosen = (rtol, err, nfev)
                break
        rtol, err_ivp, nfev = chosen
        t_ivp = best_time(lambda rhs_aug=rhs_aug: solve_ivp_period(rhs_aug, x0, th, rtol,
                                                                 rtol * 1e-2, p),
                          min_total=1.0 if not quick else 0.3, repeats=3)
        res[kind] = dict(rotortrim_s=t_rt, numba_s=t_nb, solve_ivp_s=t_ivp, solve_ivp_rtol=rtol,
                         solve_ivp_error=err_ivp, solve_ivp_nfev=nfev,
                         numba_vs_rotortrim_x=float(np.max(np.abs(x_rt - x_nb))),
                         ratio_vs_numba=t_rt / t_nb, speedup_vs_solve_ivp=t_ivp / t_rt)
        head = kind == "args"
        rows.append((f"  rotortrim.period_map (Python call) vs numba @njit RK4 ({label})",
                     fmt_t(t_rt), fmt_t(t_nb), f"{t_rt / t_nb:.2f}× numba's time",
                     ("≤ 1.3×: " + ("met" if t_rt / t_nb <= 1.3 else "NOT met")) if head else
                     "(specialized peer)"))
        if head:
            rows.append(("  pure-Rust criterion figure vs numba (same expressions)",
                         fmt_t(t_crit), fmt_t(t_nb),
                         "—" if t_crit is None else f"{t_crit / t_nb:.2f}× numba's time", ""))
        rows.append((f"  rotortrim vs solve_ivp DOP853 ({label}; rtol {rtol:g}, error "
                     f"{err_ivp:.1e}, {nfev} f-evals)", fmt_t(t_rt), fmt_t(t_ivp),
                     f"{t_ivp / t_rt:.0f}× faster",
                     ("≥ 100×: " + ("met" if t_ivp / t_rt >= 100 else "NOT met")) if head else
                     "(specialized peer)"))
    out["period"] = res
    return rows


def row_threads(out, quick):
    rows = [("2. Jacobian, 2 threads vs 1", "", "", "", "")]
    out["threads"] = []
    cases = [("flap-lag-torsion", {}, "central"), ("flap-lag-torsion", {}, "exact"),
             ("ring", {"n": 200}, "central"), ("ring", {"n": 200}, "exact")]
    for name, params, diff in cases:
        m = rotortrim.models.get(name, **params)
        x0, th = np.zeros(m.n_states), np.zeros(m.n_controls)
        t1, t2 = paired_best(
            lambda m=m, x0=x0, th=th, diff=diff: rotortrim.jacobian(m, x0, th, difference=diff,
                                                                   threads=1),
            lambda m=m, x0=x0, th=th, diff=diff: rotortrim.jacobian(m, x0, th, difference=diff,
                                                                   threads=2))
        label = f"{name}{'' if not params else ' n=' + str(params['n'])} ({diff})"
        out["threads"].append(dict(model=label, one_thread_s=t1, two_threads_s=t2, speedup=t1 / t2))
        one_pass = diff == "exact" and m.n_states + m.n_controls <= 16  # a single chunk
        rows.append((f"  {label}", fmt_t(t2), fmt_t(t1), f"{t1 / t2:.2f}× speed-up",
                     "n/a: one pass, one chunk (docs/performance.md, note 2)" if one_pass else
                     "≥ 1.8×: " + ("met" if t1 / t2 >= 1.8 else "NOT met")))
    return rows


def dare_residual(A, B, Q, R, P):
    S = R + B.T @ P @ B
    res = A.T @ P @ A - P - A.T @ P @ B @ np.linalg.solve(S, B.T @ P @ A) + Q
    return float(np.linalg.norm(res) / max(1.0, np.linalg.norm(P)))


def dare_problem(n, seed=0):
    """A random stabilizable (A, B): A with spectral radius 1.2, m = min(3, n) inputs."""
    rng = np.random.default_rng(seed + n)
    A = rng.standard_normal((n, n))
    A *= 1.2 / max(abs(np.linalg.eigvals(A)))
    B = rng.standard_normal((n, min(3, n)))
    return A, B, np.eye(n), np.eye(B.shape[1])


def row_dare(out, quick):
    import importlib.util

    import control
    import scipy.linalg

    sizes = [4, 5, 9, 20, 50, 100, 200] + ([] if quick else [500])
    rows = [("3. DARE (time; residual ‖Res‖/max(1,‖P‖))", "rotortrim", "SciPy", "ratio",
             "target")]
    out["dare"] = []
    slycot = importlib.util.find_spec("slycot") is not None
    if not slycot:
        print("slycot is not installed: the control.dare/control.dlqr (slycot) columns are left "
              "empty; pip install 'rotortrim[bench]' (or slycot) to time them", flush=True)
    for n in sizes:
        A, B, Q, R = dare_problem(n)
        mt = 0.5 if n <= 200 else 0.1
        if n <= 200:
            t_rt, t_sp = paired_best(lambda: rotortrim.dare(A, B, Q, R),
                                     lambda: scipy.linalg.solve_discrete_are(A, B, Q, R),
                                     min_total=4 * mt)
        else:
            t_rt = best_time(lambda: rotortrim.dare(A, B, Q, R), min_total=mt)
            t_sp = best_time(lambda: scipy.linalg.solve_discrete_are(A, B, Q, R), min_total=mt)
        t_ct = t_dl = r_ct = float("nan")
        if slycot:
            t_ct = best_time(lambda: control.dare(A, B, Q, R, method="slycot"), min_total=mt)
            t_dl = best_time(lambda: control.dlqr(A, B, Q, R, method="slycot"), min_total=mt)
            r_ct = dare_residual(A, B, Q, R, control.dare(A, B, Q, R, method="slycot")[0])
        r_rt = dare_residual(A, B, Q, R, rotortrim.dare(A, B, Q, R))
        r_sp = dare_residual(A, B, Q, R, scipy.linalg.solve_discrete_are(A, B, Q, R))
        ratio = t_sp / t_rt
        need = 10.0 if n <= 20 else (1.0 if n <= 200 else None)  # issue 11, item 4
        ok_t = need is None or ratio >= need
        ok_r = r_rt <= 10 * max(r_sp, 1e-16)
        out["dare"].append(dict(n=n, rotortrim_s=t_rt, scipy_s=t_sp, control_dare_slycot_s=t_ct,
                                control_dlqr_slycot_s=t_dl, rotortrim_residual=r_rt,
                                scipy_residual=r_sp, control_residual=r_ct,
                                speedup_vs_scipy=ratio))
        target = ("faster" if need == 1.0 else f"≥ {need:g}×") if need else "(report)"
        rows.append((f"  n = {n}: rotortrim | SciPy | control.dare | control.dlqr (slycot)",
                     f"{fmt_t(t_rt)} ({r_rt:.1e})",
                     f"{fmt_t(t_sp)} ({r_sp:.1e}) | "
                     + (f"{fmt_t(t_ct)} ({r_ct:.1e}) | {fmt_t(t_dl)}" if slycot
                        else "(no slycot) | (no slycot)"),
                     f"{ratio:.1f}× faster than SciPy"
                     + (f", {t_ct / t_rt:.1f}× than control" if slycot else ""),
                     f"{target}: {'met' if ok_t else 'NOT met'}; residual ≤ 10× SciPy's: "
                     f"{'met' if ok_r else 'NOT met'}"))
    return rows


def user_newton_scipy(m, rhs_aug, p):
    """Newton shooting as a user would write it: solve_ivp (DOP853) + scipy.optimize.root."""
    from scipy.optimize import root

    n, mm = m.n_states, m.n_controls
    d = m.targets

    def F(v):
        xT, g, _ = solve_ivp_period(rhs_aug, v[:n], v[n:], 1e-10, 1e-12, p)
        return np.concatenate([xT - v[:n], g - d])

    sol = root(F, np.zeros(n + mm), method="hybr", tol=1e-10)
    return sol, float(np.max(np.abs(F(sol.x))))


def row_trim(out, quick):
    m = rotortrim.models.get("flap-lag-torsion")
    peers = peer_functions(m)
    rhs_aug, p = peers["args"][1], peers["params"]
    tol = 1e-6
    rows = [("4. trim of the paper's case 1 (flap-lag-torsion defaults, all measured, tol 1e-6)",
             "", "", "", "")]
    results = {}
    for label, kw in [("auto-pilot (exact Jacobian)", dict(difference="exact")),
                      ("auto-pilot (central FD)", dict(difference="central")),
                      ("Newton (exact Jacobian)", dict(method="newton", difference="exact")),
                      ("Newton (central FD)", dict(method="newton", difference="central"))]:
        r = rotortrim.trim(m, tol=tol, floquet=False, **kw)
        t = best_time(lambda kw=kw: rotortrim.trim(m, tol=tol, floquet=False, **kw),
                      min_total=0.5, repeats=3)
        results[label] = (t, r)
    t0 = time.perf_counter()
    sol, resid = user_newton_scipy(m, rhs_aug, p)
    t_sp = time.perf_counter() - t0
    ref = results["auto-pilot (exact Jacobian)"][1]
    out["trim"] = dict(scipy_root_s=t_sp, scipy_nfev=int(sol.nfev), scipy_residual=resid,
                       scipy_controls=sol.x[6:].tolist(), rotortrim={})
    for label, (t, r) in results.items():
        out["trim"]["rotortrim"][label] = dict(seconds=t, converged=bool(r.converged),
                                               iterations=int(r.iterations),
                                               controls=np.asarray(r.controls).tolist())
        rows.append((f"  rotortrim {label}: {r.iterations} "
                     f"{'periods' if 'auto' in label else 'iterations'}", fmt_t(t), fmt_t(t_sp),
                     f"{t_sp / t:.0f}× faster", "converged" if r.converged else "NOT converged"))
    dctl = float(np.max(np.abs(sol.x[6:] - ref.controls)))
    rows.append((f"  solve_ivp + optimize.root (hybr): {sol.nfev} periods, residual {resid:.1e}, "
                 f"controls within {dctl:.1e} of rotortrim's", "", fmt_t(t_sp), "", ""))
    return rows


def rk4_closed_form(gamma, steps, P=1.1025):
    g16 = gamma / 16.0
    h = 2 * math.pi / steps
    out = []
    for sg in (1, -1):
        z = (complex(-g16) + sg * np.sqrt(complex(g16 * g16 - P))) * h
        r = 1 + z + z * z / 2 + z ** 3 / 6 + z ** 4 / 24
        out.append(r ** steps)
    return np.array(sorted(out, key=abs, reverse=True))


def row_exact(out, quick):
    rows = [("5. exact Jacobian vs finite differences", "exact", "central | forward", "", "")]
    out["exact"] = {}
    # (a) flap in hover, γ = 40, 64 steps: multipliers 0.23 and ~1e-13, closed form known
    m = rotortrim.models.get("flap", mu=0.0, gamma=40.0)
    want = rk4_closed_form(40.0, 64)
    errs = {}
    for diff in ("exact", "central", "forward"):
        J = rotortrim.jacobian(m, np.zeros(2), np.array([0.1, 0, 0]), difference=diff,
                               steps_per_period=64)
        lam = np.linalg.eigvals(J[:2, :2] + np.eye(2))
        lam = np.array(sorted(lam, key=abs, reverse=True))
        errs[diff] = [float(abs(a - b) / abs(b)) for a, b in zip(lam, want)]
    out["exact"]["flap_hover_gamma40"] = dict(closed_form=[abs(w) for w in want],
                                              relative_errors=errs)
    rows.append((f"  flap hover γ=40, 64 steps: rel. error of Λ₂ = {abs(want[1]):.2e}",
                 f"{errs['exact'][1]:.1e}",
                 f"{errs['central'][1]:.1e} | {errs['forward'][1]:.1e}", "", ""))
    # (b) flap-lag-torsion case 1, trimmed: the pitch pair (smallest multipliers)
    flt = rotortrim.models.get("flap-lag-torsion")
    r = rotortrim.trim(flt, tol=1e-10, floquet=False, method="newton", difference="exact")
    x0, th = r.x0, r.controls
    mults = {}
    for diff, steps in (("exact", None), ("central", None), ("forward", None),
                        ("exact", 4096)):
        J = rotortrim.jacobian(flt, x0, th, difference=diff, steps_per_period=steps)
        lam = np.linalg.eigvals(J[:6, :6] + np.eye(6))
        mults[(diff, steps)] = np.array(sorted(lam, key=lambda z: (-abs(z), -z.imag)))
    ex = mults[("exact", None)]
    dev = {d: float(np.max(np.abs(mults[(d, None)] - ex) / np.abs(ex))) for d in
           ("central", "forward")}
    out["exact"]["flt_case1"] = dict(multipliers_abs=np.abs(ex).tolist(),
                                     max_rel_dev_from_exact=dev)
    rows.append((f"  flap-lag-torsion case 1: |Λ| from {abs(ex[0]):.3f} down to "
                 f"{abs(ex[-1]):.3f} (pitch); max rel. deviation from exact", "0 (reference)",
                 f"{dev['central']:.1e} | {dev['forward']:.1e}", "", ""))
    # (c) cost
    out["exact"]["cost"] = []
    for name, params in (("flap", {}), ("flap-lag-torsion", {}), ("ring", {"n": 100}),
                         ("ring", {"n": 1000})):
        if quick and params.get("n") == 1000:
            continue
        mm = rotortrim.models.get(name, **params)
        z, u = np.zeros(mm.n_states), np.zeros(mm.n_controls)
        ts = {d: best_time(lambda d=d: rotortrim.jacobian(mm, z, u, difference=d),
                           min_total=0.5, repeats=3) for d in ("exact", "central", "forward")}
        label = name + ("" if not params else f" n={params['n']}")
        out["exact"]["cost"].append(dict(model=label, **{f"{k}_s": v for k, v in ts.items()}))
        rows.append((f"  cost of one Jacobian, {label} (2 threads)", fmt_t(ts["exact"]),
                     f"{fmt_t(ts['central'])} | {fmt_t(ts['forward'])}",
                     f"exact {ts['central'] / ts['exact']:.1f}× faster than central", ""))
    return rows


# --------------------------------------------------------------------------- machine
def machine():
    info = {"nproc": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__}
    try:
        cpu = [ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo")
               if ln.startswith("model name")]
        info["cpu"] = cpu[0] if cpu else platform.processor()
    except OSError:
        info["cpu"] = platform.processor()
    for mod in ("scipy", "numba", "control", "slycot", "sympy"):
        try:
            info[mod] = __import__(mod).__version__
        except Exception:  # noqa: BLE001
            info[mod] = None
    info["rotortrim"] = getattr(rotortrim, "__version__", "?")
    try:
        info["rustc"] = subprocess.run(["rustc", "--version"], capture_output=True,
                                       text=True).stdout.strip()
    except OSError:
        info["rustc"] = None
    info["load_average_at_start"] = os.getloadavg()
    info["unset_for_this_run"] = os.environ.get("_COMPARE_REEXEC", "") or "(none were set)"
    try:
        import scipy.linalg  # noqa: F401
        from threadpoolctl import threadpool_info

        info["blas"] = [{k: p.get(k) for k in ("internal_api", "version", "architecture",
                                                "num_threads", "filepath")}
                        for p in threadpool_info()]
    except ImportError:
        info["blas"] = "threadpoolctl not installed"
    return info


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer sizes and shorter timings")
    ap.add_argument("--out", default=str(ROOT / "benches" / "results"))
    ap.add_argument("--only", nargs="*", choices=["period", "threads", "dare", "trim", "exact"])
    args = ap.parse_args(argv)
    out: dict = {"machine": machine()}
    rows = []
    sections = {"period": row_period, "threads": row_threads, "dare": row_dare,
                "trim": row_trim, "exact": row_exact}
    for key, fn in sections.items():
        if args.only and key not in args.only:
            continue
        print(f"... {key}", file=sys.stderr, flush=True)
        rows += fn(out, args.quick)
    md = ["| what | rotortrim | peer | ratio | target |", "|---|---|---|---|---|"]
    md += [f"| {' | '.join(r)} |" for r in rows]
    mach = out["machine"]
    blas = mach["blas"]
    blas_s = (", ".join(f"{b['internal_api']} {b['version']} ({b['architecture']}, "
                        f"{b['num_threads']} threads)" for b in blas)
              if isinstance(blas, list) else blas)
    head = (f"Machine: {mach['cpu']}, {mach['nproc']} cores; Python {mach['python']}, "
            f"NumPy {mach['numpy']}, SciPy {mach['scipy']}, numba {mach['numba']}, "
            f"python-control {mach['control']}, slycot {mach['slycot']}; {mach['rustc']}. "
            f"BLAS kernel: {blas_s}. Unset for this run: {mach['unset_for_this_run']}.")
    out["machine"]["load_average_at_end"] = os.getloadavg()
    head += (f" Load average (1, 5, 15 min) at start {mach['load_average_at_start']}, at end "
             f"{out['machine']['load_average_at_end']} (other jobs share the 2 cores).")
    text = head + "\n\n" + "\n".join(md) + "\n"
    outdir = Path(args.out)
    outdir.mkdir(parents=True, exist_ok=True)
    (outdir / "compare.md").write_text(text)
    (outdir / "compare.json").write_text(json.dumps(out, indent=2, default=str))
    print(text)


if __name__ == "__main__":
    main()
