#!/usr/bin/env python3
"""The paper's flap-lag-torsion cases 1 and 3 by every auto-pilot strategy and by Newton
shooting, from Θ = 0, x0 = 0 to tol 1e-6: a markdown table on stdout (docs/autopilot.md).
Usage: ``python benches/paper_strategies.py``."""

import numpy as np
import rotortrim
from rotortrim.paper import UNSTABLE

HEAD = ["case", "strategy", "measured", "result", "periods to 1e-3", "to 1e-6", "flown",
        "on Jacobians", "designs", "s", "− Newton (rad)"]


def row(*cells) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def main() -> None:
    rows = []
    for name, params in [("1 baseline", {}), ("3 unstable", UNSTABLE)]:
        m = rotortrim.models.flap_lag_torsion(**params)
        newton = rotortrim.trim(m, method="newton", tol=1e-10)
        for strategy in ["paper", "scheduled", "secant"]:
            for measure in ["all", "trim-errors"]:
                try:
                    r = rotortrim.trim(m, measure=measure, strategy=strategy, max_periods=400,
                                       floquet=False)
                except rotortrim.SimulationDiverged as exc:
                    k = exc.result.extra["diverged_in_period"]
                    rows.append(row(name, strategy, measure, f"diverged in period {k}",
                                    *["—"] * 7))
                    continue
                result = "converged" if r.converged else f"not converged in {r.periods_flown}"
                diff = f"{np.max(np.abs(r.controls - newton.controls)):.1e}" if r.converged \
                    else "—"
                rows.append(row(name, strategy, measure, result, r.periods_to(1e-3),
                                r.periods_to(1e-6), r.periods_flown, r.periods_jacobian,
                                r.designs, f"{r.seconds:.3f}", diff))
        rows.append(row(name, "Newton", "all", "converged", "—", "—", newton.periods_flown,
                        newton.periods_jacobian, "—", f"{newton.seconds:.3f}", 0))
    print(row(*HEAD))
    print(row(*["---"] * len(HEAD)))
    print("\n".join(rows))


if __name__ == "__main__":
    main()
