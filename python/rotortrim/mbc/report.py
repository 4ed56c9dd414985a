"""The Floquet report of the ground resonance model: multipliers in physical units, labelled.

:func:`floquet_report` turns the multipliers and the sampled map of ``rotortrim.floquet`` into
exponents (1/s), fixed-frame frequencies (rad/s, Hz), damping ratios and mode labels;
:func:`format_floquet_report` writes them as the table ``rotortrim floquet`` prints.
"""

from __future__ import annotations

import numpy as np

from .modes import floquet_exponents, label_modes
from .transform import model_to_mbc
from .transform import resolve as _params

__all__ = ["floquet_report", "format_floquet_report"]


def _match(target, values) -> np.ndarray:
    """Indices j(k) pairing each ``target[k]`` with the nearest unused ``values[j]``."""
    target, values = np.asarray(target, dtype=complex), np.asarray(values, dtype=complex)
    cost = np.abs(target[:, None] - values[None, :])
    out, used = np.empty(len(target), dtype=int), np.zeros(len(values), dtype=bool)
    for k in np.argsort(cost.min(axis=1), kind="stable"):
        j = int(np.argmin(np.where(used, np.inf, cost[k])))
        out[k], used[j] = j, True
    return out


def floquet_report(multipliers, monodromy, interval: float, samples_per_period: int = 1, *,
                   model=None, **params) -> dict:
    """The Floquet multipliers of the ground resonance model in physical units, labelled.

    Parameters
    ----------
    multipliers : array_like, shape (2N+4,)
        Multipliers over the sampling interval (e.g. ``rotortrim.floquet(...).multipliers``).
    monodromy : array_like, shape (2N+4, 2N+4)
        The sampled map whose eigenvalues they are (model state order, from t = 0).
    interval : float
        The sampling interval τ, s: one revolution T = 2π/Ω, or one blade passage T/N.
    samples_per_period : int
        T/τ (1, or N per blade passage).
    model : Model, optional
        The model analysed (default the registry's ground resonance model); ``params`` change it.
    **params
        Model parameters.

    Returns
    -------
    dict
        ``modes``: one dict per multiplier, largest modulus first, with ``multiplier`` (over τ),
        ``modulus``, ``label`` (:func:`label_modes`), the exponent ``eta`` = growth rate ± iω in
        1/s (``growth`` = Re η, ``omega`` = Im η rad/s, ``hz`` = ω/2π), ``damping_ratio``
        = −Re η/|η|, ``k`` (whole multiples of Ω added to the principal value); and ``Omega``,
        ``ambiguity`` (= Ω, rad/s), ``ambiguity_hz``, ``interval``, ``samples_per_period``,
        ``spectral_radius``, ``stable``.

    Notes
    -----
    The exponents come from the multipliers over one revolution, Λ_T = Λ_τ^q (q =
    ``samples_per_period``): η = ln(Λ_T)/T + i k Ω. Over one revolution the frequency is known
    only up to whole multiples of 2π/T = Ω; k is chosen so that ω is nearest the estimate
    λ ≈ ⟨q, q̇⟩/⟨q, q⟩ of the eigenvector in multiblade coordinates (:func:`floquet_exponents`),
    i.e. ω is the fixed-frame frequency of the mode. (Sampled per blade passage the exponent
    ln(Λ_τ)/τ would be known up to NΩ, and the differential lag's passage multiplier carries a
    factor −1 from the relabelling of the blades: going through Λ_T avoids both.) The
    eigenvectors are recomputed with NumPy for the labels, since the core's solver returns a
    poor second vector for the repeated collective/differential multiplier.
    """
    p = _params(params, need_mbc=True, model=model)
    om = p["Omega"]
    q = int(samples_per_period)
    period = 2 * np.pi / om
    mu = np.asarray(multipliers, dtype=complex)
    w, V = np.linalg.eig(np.asarray(monodromy, dtype=float))
    V = V[:, _match(mu, w)]
    mu_rev = mu**q
    eta = floquet_exponents(mu_rev, V, period, 0.0, **p)
    labels = label_modes(model_to_mbc(V, 0.0, **p), eta, **p)
    principal = np.log(mu_rev) / period
    modes = []
    for j in range(len(mu)):
        e = complex(eta[j])
        modes.append({
            "multiplier": complex(mu[j]),
            "modulus": float(abs(mu[j])),
            "label": labels[j],
            "eta": e,
            "growth": e.real,
            "omega": e.imag,
            "hz": e.imag / (2 * np.pi),
            "damping_ratio": -e.real / abs(e) if abs(e) > 0 else 0.0,
            "k": int(np.round((e.imag - principal[j].imag) / om)),
        })
    rho = float(np.max(np.abs(mu))) if mu.size else 0.0
    return {
        "modes": modes,
        "Omega": om,
        "N": p["N"],
        "inoperative": p["inoperative"],
        "interval": float(interval),
        "samples_per_period": q,
        "ambiguity": om,
        "ambiguity_hz": om / (2 * np.pi),
        "spectral_radius": rho,
        "stable": rho < 1.0,
    }


def format_floquet_report(report: dict) -> str:
    """A text table of :func:`floquet_report`: one row per conjugate pair (Λ, η written with ±),
    multipliers, exponents in 1/s, frequencies in rad/s and Hz, damping ratio, labels."""
    om, q = report["Omega"], report["samples_per_period"]
    tau = report["interval"]
    off = report["inoperative"]
    lines = [
        f"rotor speed Ω = {om:g} rad/s ({om / (2 * np.pi):.4g} Hz), N = {report['N']} blades, "
        + (f"blade {off}'s lag damper inoperative" if off else "all lag dampers working"),
        ("sampled once per revolution" if q == 1 else
         f"sampled once per blade passage (Λ over τ = T/{q}; Λ^{q} is the revolution's)")
        + f", τ = {tau:.6g} s",
        (f"{'mode':>4}  {'label':<28} {'|Λ|':>9}  {'Λ':<22} {'Re η (1/s)':>10} "
         f"{'ω (rad/s)':>11} {'f (Hz)':>9} {'ζ (%)':>7} {'k':>3}"),
    ]
    shown = 0
    modes = report["modes"]
    skip = set()
    for j, md in enumerate(modes):
        if j in skip:
            continue
        z = md["multiplier"]
        pair = None
        if abs(z.imag) > 1e-12 * max(abs(z), 1.0):
            for i in range(j + 1, len(modes)):
                if i not in skip and abs(modes[i]["multiplier"] - z.conjugate()) < 1e-9 * max(
                        abs(z), 1.0):
                    pair = i
                    break
        if pair is not None:
            skip.add(pair)
        pm = "±" if pair is not None else " "
        shown += 1
        lam = f"{z.real:+.6f} {pm}{abs(z.imag):.6f}i" if pair is not None else \
            f"{z.real:+.6f}{z.imag:+.6f}i"
        w = abs(md["omega"]) if pair is not None else md["omega"]
        k = md["k"] if pair is None or md["omega"] >= 0 else -md["k"]
        lines.append(
            f"{shown:>4}  {md['label']:<28} {md['modulus']:>9.6f}  {lam:<22} "
            f"{md['growth']:>+10.4f} {pm + f'{w:.4f}':>11} {pm + f'{w / (2 * np.pi):.4f}':>9} "
            f"{100 * md['damping_ratio']:>7.2f} {k:>3d}"
        )
    worst = modes[0] if modes else None
    if worst is not None:
        verdict = "UNSTABLE" if not report["stable"] else "stable"
        lines.append(
            f"largest |Λ| = {report['spectral_radius']:.6f}: {verdict} ({worst['label']}"
            + (f", doubles every {np.log(2) / worst['growth']:.3g} s" if worst["growth"] > 0
               else f", halves every {np.log(2) / -worst['growth']:.3g} s"
               if worst["growth"] < 0 else "") + ")"
        )
    lines += [
        (f"η = ln(Λ_T)/T + ikΩ in 1/s, with T = 2π/Ω = {2 * np.pi / om:.6g} s and Λ_T the "
         "multiplier over one revolution; Re η > 0 grows, ζ = −Re η/|η|."),
        (f"The frequency ω = Im η is known only up to whole multiples of Ω = {om:g} rad/s "
         f"({report['ambiguity_hz']:.4g} Hz): ω + nΩ fits the multipliers as well, for any "
         "integer n."),
        ("The ω shown is the fixed-frame frequency picked by the multiblade estimate of each "
         "eigenvector; k is the number of Ω added to the principal value Im ln(Λ_T)/T in "
         "(−Ω/2, Ω/2]."),
    ]
    return "\n".join(lines)
