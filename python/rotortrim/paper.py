"""``rotortrim paper --out DIR``: the paper's cases, figures and a summary table.

Flap-lag-torsion (Figs. 1 and 2 of the paper):
  case 1  baseline, all states measured, unit weights, from Θ = 0;
  case 2  the same with only the three trim errors measured (C_z = [0 | I]);
  case 3  the unstable rotor (ω_ζ = 0.70, μ = 0.4, dpl = −0.01), only trim errors measured,
          with the all-states-measured run overlaid.
Ground resonance (Figs. 3 and 4): stabilization from pitch and roll with an observer, and the
free response. Each run's JSON goes to DIR beside the PNGs; a table is printed.
Hidden states (beyond the paper, its reason for the observer): case 1 trimmed and ground
resonance stabilized as black boxes (``Simulator.from_model``: the library never reads the
state; the period map identified from the measured quantities by OKID/ERA), against the
full-state results above.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field

import numpy as np

from . import models
from .autopilot import trim
from .errors import RotortrimError, SimulationDiverged
from .plotting import plot_trim
from .simulator import Simulator
from .stabilize import stabilize

UNSTABLE = dict(omega_zeta=0.70, mu=0.4, dpl=-0.01)


@dataclass
class Case:
    key: str
    title: str
    params: dict
    measure: str
    options: dict = field(default_factory=dict)


#: Case 3 re-linearized every 5 periods: not in the paper (which designs once, at Θ = 0); with
#: this model's weak pitch-to-lag coupling the single design is too fragile (docs/paper_cases.md).
RELIN = {"relinearize": 5}

#: Case 3 with the gains following the orbit: each period's exact Jacobian re-designs G (and L)
#: for the strategy's default rate of 0.9 per period (not in the paper; docs/autopilot.md).
SCHEDULED = {"strategy": "scheduled"}

CASES = [
    Case("case1", "baseline, all states measured", {}, "all"),
    Case("case2", "baseline, trim errors only", {}, "trim-errors"),
    Case("case3", "unstable rotor, trim errors only (observer)", UNSTABLE, "trim-errors"),
    Case("case3-all", "unstable rotor, all states measured", UNSTABLE, "all"),
    Case("case3-relin", "unstable, trim errors only, re-linearized every 5", UNSTABLE,
         "trim-errors", RELIN),
    Case("case3-all-relin", "unstable, all states, re-linearized every 5", UNSTABLE, "all", RELIN),
    Case("case3-scheduled", "unstable, trim errors only, scheduled gains", UNSTABLE,
         "trim-errors", SCHEDULED),
    Case("case3-all-scheduled", "unstable, all states, scheduled gains", UNSTABLE,
         "all", SCHEDULED),
]


def _trim_case(case: Case, max_periods: int):
    model = models.flap_lag_torsion(**case.params)
    note = ""
    try:
        res = trim(model, measure=case.measure, max_periods=max_periods, tol=1e-7, **case.options)
    except SimulationDiverged as exc:
        res = exc.result
        note = f"diverged in period {res.iterations + 1}"
    newton = trim(model, method="newton", tol=1e-10)
    return model, res, newton, note


def run_paper(out: str, quiet: bool = False, max_periods: int = 400) -> int:
    """Run every case, write figures and JSON to ``out``, print the table; return an exit code."""
    os.makedirs(out, exist_ok=True)
    say = (lambda *a: None) if quiet else print
    rows, runs = [], {}
    for case in CASES:
        model, res, newton, note = _trim_case(case, max_periods)
        runs[case.key] = res
        res.to_json(os.path.join(out, f"{case.key}.json"))
        newton.to_json(os.path.join(out, f"{case.key}-newton.json"))
        fl = newton.floquet
        lag = [abs(z) for z, lab in zip(fl.multipliers, fl.labels) if lab == "lag"]
        rows.append({
            "case": case.key, "title": case.title, "measure": case.measure,
            "converged": bool(res.converged), "note": note or ("" if res.converged else
                                                               f"not converged in {res.iterations}"),
            "periods": res.iterations, "periods_to_1e-3": res.periods_to(1e-3),
            "periods_to_1e-6": res.periods_to(1e-6),
            "controls_deg": np.degrees(res.controls).tolist(),
            "newton_controls_deg": np.degrees(newton.controls).tolist(),
            "autopilot_minus_newton": float(np.max(np.abs(res.controls - newton.controls))),
            "max_multiplier": fl.spectral_radius,
            "max_lag_multiplier": max(lag) if lag else None,
            "multipliers": [[z.real, z.imag] for z in fl.multipliers],
            "options": case.options,
            "periods_simulated": res.periods_simulated,
            "periods_flown": res.periods_flown, "periods_jacobian": res.periods_jacobian,
            "designs": res.designs, "seconds": res.seconds,
            "closed_loop_spectral_radius": res.extra.get("closed_loop_spectral_radius"),
            "observer_spectral_radius": res.extra.get("observer_spectral_radius"),
        })
    plot_trim(runs["case1"], os.path.join(out, "fig1_case1.png"),
              title="Fig. 1: trim errors (top) and controls (bottom), flap-lag-torsion, all states "
                    "measured")
    plot_trim(runs["case2"], os.path.join(out, "fig1b_case2_vs_case1.png"), overlay=runs["case1"],
              labels=("trim errors only", "all states"),
              title="Trim-errors-only (observer, solid) against all states measured (dashed)")
    plot_trim(runs["case3"], os.path.join(out, "fig2_case3.png"),
              overlay=[runs["case3-all"], runs["case3-scheduled"], runs["case3-all-scheduled"]],
              labels=("observer, one design", "all states, one design",
                      "observer, scheduled", "all states, scheduled"),
              title="Fig. 2: unstable rotor: the paper's single design and the scheduled gains")
    plot_trim(runs["case3-relin"], os.path.join(out, "fig2b_case3_relinearized.png"),
              overlay=runs["case3-all-relin"], labels=("observer", "all states"),
              title="Unstable rotor, Jacobian and gains re-linearized every 5 periods")
    gr = _ground_resonance(out, say)
    hidden = _hidden_states(out, {r["case"]: r for r in rows}, gr)
    summary = {"flap_lag_torsion": rows, "ground_resonance": gr, "hidden_states": hidden}
    with open(os.path.join(out, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=1)
    say(_table(rows))
    for line in gr.get("lines", []) + hidden.get("lines", []):
        say(line)
    say(f"figures and JSON written to {out}/")
    return 0


def _ground_resonance(out: str, say) -> dict:
    """Figs. 3 and 4; skipped (with a line saying why) if stabilization is not available."""
    try:
        model = models.ground_resonance()
        ctl = stabilize(model, measure=["pitch", "roll"])
        free = stabilize(model, control=False)
    except RotortrimError as exc:
        return {"error": str(exc), "lines": [f"ground resonance: {exc}"]}
    ctl.to_json(os.path.join(out, "fig3_ground_resonance_controlled.json"))
    free.to_json(os.path.join(out, "fig4_ground_resonance_free.json"))
    ctl.plot(os.path.join(out, "fig3_ground_resonance_controlled.png"),
             title="Fig. 3: ground resonance stabilized from pitch and roll (observer)")
    free.plot(os.path.join(out, "fig4_ground_resonance_free.png"),
              title="Fig. 4: ground resonance, no control")
    grow = float(np.max(np.abs(free.state("roll")[-200:])) / max(
        np.max(np.abs(free.state("roll")[:200])), 1e-300))
    info = {
        "converged": ctl.converged, "periods": ctl.periods,
        "periods_to_1e-6": ctl.periods_to(1e-6),
        "tol": ctl.tol, "settled_period": ctl.periods_to(ctl.tol),
        "spectral_radius_open_loop": ctl.spectral_radius_open,
        "spectral_radius_closed_loop": ctl.spectral_radius_closed,
        "spectral_radius_observer": ctl.spectral_radius_observer,
        "free_roll_growth": grow,
    }
    info["lines"] = [
        f"ground resonance (Omega = {model.parameters['Omega']:g} rad/s, blade "
        f"{model.parameters['inoperative']:g} damper off): open-loop max|Λ| = "
        f"{ctl.spectral_radius_open:.4f}; controlled from pitch and roll: "
        f"{'settled' if ctl.converged else 'did not settle'} "
        f"(max|Δx| < {ctl.tol:g} from period {ctl.periods_to(ctl.tol)}, the figure's "
        f"criterion), ρ(A−BG) = "
        f"{ctl.spectral_radius_closed:.4f}, ρ(A−LCA) = {ctl.spectral_radius_observer:.4f}; "
        f"without control the roll amplitude grows ×{grow:.3g} over {free.periods} revolutions",
    ]
    return info


def _hidden_states(out: str, rows: dict, gr: dict) -> dict:
    """Case 1 trimmed from its trim errors and ground resonance stabilized from pitch and roll,
    both through ``Simulator.from_model`` (the state hidden), beside the full-state runs."""
    try:
        flt = models.get("flap-lag-torsion")
        blade = trim(Simulator.from_model(flt, outputs=[]), tol=1e-8)
        model = models.ground_resonance()
        box = Simulator.from_model(model, outputs=["pitch", "roll"], x0=model.default_disturbance)
        held = stabilize(box)
    except RotortrimError as exc:
        return {"error": str(exc), "lines": [f"hidden states: {exc}"]}
    blade.to_json(os.path.join(out, "hidden_case1.json"))
    held.to_json(os.path.join(out, "hidden_ground_resonance.json"))
    newton = np.radians(rows["case1"]["newton_controls_deg"])
    lam = float(np.max(np.abs(held.identification.multipliers)))
    info = {
        "case1": {"converged": bool(blade.converged), "periods_identify": blade.periods_identify,
                  "periods_flown": blade.periods_flown,
                  "minus_newton": float(np.max(np.abs(blade.controls - newton)))},
        "ground_resonance": {"converged": bool(held.converged),
                             "periods_identify": held.periods_identify,
                             "periods_flown": held.periods,
                             "identified_max_multiplier": lam,
                             "full_state_max_multiplier": gr.get("spectral_radius_open_loop")},
    }
    c1, g = info["case1"], info["ground_resonance"]
    info["lines"] = [
        "hidden states (beyond the paper; the state never read, the period map identified by "
        "OKID/ERA from what is measured):",
        f"  case 1 from its trim errors (tol 1e-8): {'converged' if blade.converged else 'NOT converged'} "
        f"in {c1['periods_identify']} periods identifying + {c1['periods_flown']} flown, "
        f"controls {c1['minus_newton']:.1e} rad from Newton's",
        f"  ground resonance from pitch and roll: {'settled' if held.converged else 'NOT settled'}"
        f" in {g['periods_identify']} + {g['periods_flown']} periods, identified max|Λ| = "
        f"{lam:.6f} (full state {g['full_state_max_multiplier'] or float('nan'):.6f})",
    ]
    return info


def _table(rows) -> str:
    head = (f"{'case':<20} {'measured':<12} {'result':<22} {'to 1e-3':>7} {'to 1e-6':>7} "
            f"{'θ0, θs, θc (deg)':>28} {'max|Λ|':>8} {'lag |Λ|':>8}")
    lines = ["flap-lag-torsion (auto-pilot, unit weights, from Θ = 0; multipliers at the Newton trim)",
             head, "-" * len(head)]
    for r in rows:
        res = "converged" if r["converged"] else (r["note"] or "not converged")
        c = ", ".join(f"{v:+.4f}" for v in r["controls_deg"])
        lines.append(f"{r['case']:<20} {r['measure']:<12} {res:<22} "
                     f"{str(r['periods_to_1e-3']):>7} {str(r['periods_to_1e-6']):>7} {c:>28} "
                     f"{r['max_multiplier']:>8.4f} {r['max_lag_multiplier'] or 0:>8.4f}")
    return "\n".join(lines)
