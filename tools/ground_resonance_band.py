"""Ground-resonance instability band of Hammond's rotor (issue 4): scan Ω, bisect the edges.

Prints, at the defaults of docs/models.md §2 (override with ``--set name=value``):

* the band(s) of rotor speed Ω where a Floquet multiplier over one revolution leaves the unit
  circle, with one damper inoperative (``inoperative=1``) and with all dampers working;
* the largest multiplier modulus at Ω = 27 rad/s for both;
* the multiblade eigenvalues with their mode labels (all dampers working) and the Deutsch
  criterion numbers.

The monodromy comes from the Rust model through ``rotortrim.mbc`` (``rotortrim.floquet``; the
NumPy RK4 that once served here is the test oracle ``tests/gr_oracle.py``).

    python tools/ground_resonance_band.py [--lo 5] [--hi 60] [--n-scan 56] [--tol 1e-5]
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np
from rotortrim import mbc, models


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--lo", type=float, default=5.0, help="lowest Ω of the scan, rad/s")
    ap.add_argument("--hi", type=float, default=60.0, help="highest Ω of the scan, rad/s")
    ap.add_argument("--n-scan", type=int, default=56, help="scan points")
    ap.add_argument("--tol", type=float, default=1e-5, help="bisection tolerance, rad/s")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--json", action="store_true", help="print the results as JSON")
    args = ap.parse_args(argv)
    params = {}
    for item in args.set:
        name, value = item.split("=", 1)
        params[name] = float(value)
    params.pop("Omega", None)
    base = models.ground_resonance(**params)

    out: dict = {"params": mbc.resolve({}, model=base)}
    for label, inop in (("one_damper_off", params.get("inoperative", 1) or 1), ("all_working", 0)):
        p = {"inoperative": inop}
        band = mbc.instability_band(args.lo, args.hi, args.n_scan, args.tol, model=base, **p)
        out[label] = {
            "inoperative": int(inop),
            "bands": [[float(a), float(b)] for a, b in band["bands"]],
            "rho_27": mbc.spectral_radius(model=base, Omega=27.0, **p),
        }

    mm = mbc.multiblade_model(**{**params, "Omega": 27.0})
    lam, vec = np.linalg.eig(mm.A)
    keep = lam.imag >= 0
    lam, vec = lam[keep], vec[:, keep]
    order = np.argsort(lam.imag)
    labels = mbc.label_modes(vec[:, order], lam[order], **mm.params)
    out["modes_27_all_working"] = [
        {"label": lab, "eigenvalue": [float(z.real), float(z.imag)]}
        for lab, z in zip(labels, lam[order])
    ]
    out["deutsch"] = mbc.deutsch_criterion(**{**params, "Omega": 27.0})

    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"scan Ω in [{args.lo}, {args.hi}] rad/s, {args.n_scan} points, edges to {args.tol} rad/s")
    for label in ("one_damper_off", "all_working"):
        r = out[label]
        bands = ", ".join(f"{a:.4f} .. {b:.4f} rad/s" for a, b in r["bands"]) or "none"
        print(
            f"{label:>15} (inoperative={r['inoperative']}): unstable band(s) {bands}; "
            f"max |μ| at 27 rad/s = {r['rho_27']:.6f}"
        )
    print("multiblade eigenvalues at 27 rad/s, all dampers working (1/s):")
    for m in out["modes_27_all_working"]:
        print(f"  {m['label']:<18} {m['eigenvalue'][0]:9.4f} {m['eigenvalue'][1]:+9.4f}i")
    d = out["deutsch"]
    print(f"Deutsch criterion (ν = {d['nu']:.5f}):")
    for ax in ("pitch", "roll"):
        e = d[ax]
        verdict = "sufficient" if e["sufficient"] else "INSUFFICIENT"
        print(
            f"  {ax:<5} ω = {e['omega']:.4f} rad/s: required c_ξ ≥ {e['required']:.1f} N·m·s/rad, "
            f"actual {e['actual']:.1f} (×{e['margin']:.3f}) -> {verdict}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
