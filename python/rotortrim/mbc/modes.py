"""Mode labels of the ground resonance model from eigenvectors in multiblade coordinates.

Kinetic-energy participation of each coordinate group (:func:`mode_participation`), labels
(regressing/advancing lag, body pitch/roll, collective/differential lag, :func:`label_modes`,
:func:`label_model_modes`) and Floquet exponents with the frequency ambiguity resolved by the
multiblade estimate of each eigenvector (:func:`floquet_exponents`). Units: rad, rad/s, s, SI.
"""

from __future__ import annotations

import numpy as np

from .transform import model_to_mbc
from .transform import resolve as _params

__all__ = ["floquet_exponents", "label_model_modes", "label_modes", "mode_participation"]


def _groups(N: int) -> dict[str, list[int]]:
    g: dict[str, list[int]] = {"collective": [0], "cyclic": [1, 2]}
    for order in range(2, (N - 1) // 2 + 1):
        g[f"cyclic n={order}"] = [2 * order - 1, 2 * order]
    if N % 2 == 0:
        g["differential"] = [N - 1]
    g["pitch"], g["roll"] = [N], [N + 1]
    return g


def _inertia_weights(p: dict) -> np.ndarray:
    """Inertia of each MBC displacement coordinate (kinetic energy = ½ Σ w_i q̇_i² for the
    blades' relative motion and the body): the blades' (I_b/2) Σ_k ξ̇_k² = (I_b/2) q̇ᵀ LᵀL q̇
    with LᵀL = diag(N, N/2, ..., N/2, [N])."""
    n, h = p["N"], p["h"]
    w = p["I_b"] * np.full(n, n / 2)
    w[0] = p["I_b"] * n
    if n % 2 == 0:
        w[-1] = p["I_b"] * n
    return np.concatenate([w, [(p["m_x"] + n * p["m_b"]) * h**2, (p["m_y"] + n * p["m_b"]) * h**2]])


def mode_participation(z, **params) -> list[dict[str, float]]:
    """Kinetic-energy fractions of MBC eigenvector(s) ``z`` (shape (2N+4,) or (2N+4, k)).

    The displacement part of each vector is weighted by the inertia of each coordinate:
    N I_b for ξ_0 and ξ_d, (N/2) I_b for each cyclic component, (m_x + N m_b) h² for pitch,
    (m_y + N m_b) h² for roll. Groups: ``collective``, ``cyclic`` (n = 1), ``cyclic n=2``…,
    ``differential`` (even N), ``pitch``, ``roll``; the fractions of a vector sum to 1.
    """
    p = _params(params, need_mbc=True)
    n = p["N"]
    z = np.asarray(z, dtype=complex)
    Z = z[:, None] if z.ndim == 1 else z
    w = _inertia_weights(p)
    e = w[:, None] * np.abs(Z[: n + 2]) ** 2
    e = e / e.sum(axis=0, keepdims=True)
    return [{g: float(e[idx, j].sum()) for g, idx in _groups(n).items()} for j in range(Z.shape[1])]


def _exponent_estimate(z, w) -> complex:
    """λ ≈ ⟨q, q̇⟩_w / ⟨q, q⟩_w, exact for an eigenvector of the constant-coefficient model."""
    m = len(w)
    q, qd = z[:m], z[m:]
    return complex(np.sum(w * np.conj(q) * qd) / np.sum(w * np.abs(q) ** 2))


def label_modes(z, eigvals=None, **params) -> list[str]:
    """Label MBC eigenvector(s): regressing/advancing lag, body pitch/roll, collective lag, ...

    Parameters
    ----------
    z : array_like, shape (2N+4,) or (2N+4, k)
        Eigenvectors in the MBC state order (columns).
    eigvals : array_like, optional
        Their continuous-time eigenvalues λ (1/s). Default: estimated from each vector as
        λ ≈ ⟨q, q̇⟩/⟨q, q⟩ (exact for eigenvectors of :func:`multiblade_model`, a good guide
        for Floquet eigenvectors mapped by :func:`model_to_mbc`).
    **params
        Model parameters.

    Returns
    -------
    list of str
        Per vector: ``"regressing lag"``, ``"advancing lag"``, ``"body pitch"``, ``"body roll"``,
        ``"collective lag"``, ``"differential lag"``, ``"collective+differential lag"`` (a mixture
        of the two, which share their eigenvalue), ``"cyclic lag n=2"``…, or
        ``"cyclic lag (non-oscillatory)"``.

    Notes
    -----
    The cyclic lag whirl: the rotor's centre of mass moves as z_cg ∝ −ξ_1s + i ξ_1c in the hub
    plane (x + iy). For a mode q ∝ Re(v e^{iωt}), ω > 0, its forward (with the rotor) and backward
    whirl amplitudes are |v_1s − i v_1c| and |v_1s + i v_1c|; the signed fixed-frame whirl rate
    ω_w = ±ω, and ω_w − Ω < 0 (the whirl lags behind the rotor) is the regressing lag mode,
    > 0 the advancing one.
    """
    p = _params(params, need_mbc=True)
    om = p["Omega"]
    z = np.asarray(z, dtype=complex)
    Z = z[:, None] if z.ndim == 1 else z
    w = _inertia_weights(p)
    parts = mode_participation(Z, **p)
    lam = [None] * Z.shape[1] if eigvals is None else list(np.atleast_1d(eigvals))
    labels = []
    for j, frac in enumerate(parts):
        v = Z[:, j]
        group = max(frac, key=frac.get)
        if group in ("pitch", "roll"):
            labels.append(f"body {group}")
        elif group == "cyclic":
            lj = _exponent_estimate(v, w) if lam[j] is None else complex(lam[j])
            if abs(lj.imag) <= 1e-9 * max(abs(lj), 1.0):
                labels.append("cyclic lag (non-oscillatory)")
                continue
            if lj.imag < 0:
                v, lj = np.conj(v), np.conj(lj)
            fwd, bwd = abs(v[2] - 1j * v[1]), abs(v[2] + 1j * v[1])
            whirl = lj.imag if fwd >= bwd else -lj.imag
            labels.append("regressing lag" if whirl - om < 0 else "advancing lag")
        elif (
            group in ("collective", "differential")
            and min(frac["collective"], frac.get("differential", 0.0)) > 0.01
        ):
            # Collective and differential lag obey the same equation (a double eigenvalue), so
            # an eigen-solver may return any mixture of the two.
            labels.append("collective+differential lag")
        else:
            labels.append(f"{group} lag")
    return labels


def floquet_exponents(
    multipliers, eigenvectors, interval: float | None = None, t: float = 0.0, **params
):
    """Characteristic exponents η = ln(μ)/τ with the frequency ambiguity resolved.

    ``Im ln(μ)/τ`` is known only modulo 2π/τ. The eigenvector (model state order, at time ``t``)
    mapped to MBC coordinates gives an estimate λ ≈ ⟨q, q̇⟩/⟨q, q⟩ of the exponent; the integer
    k in η = ln(μ)/τ + i k 2π/τ is chosen to bring Im η nearest to Im λ.

    Parameters
    ----------
    multipliers : array_like, shape (k,)
    eigenvectors : array_like, shape (2N+4, k)
        Floquet eigenvectors in the model's state order.
    interval : float, optional
        τ, s; default one revolution 2π/Ω.
    t : float
        Time at which the eigenvectors are given (the monodromy's start), s.

    Returns
    -------
    ndarray of complex, 1/s
    """
    p = _params(params, need_mbc=True)
    tau = 2 * np.pi / p["Omega"] if interval is None else float(interval)
    Z = model_to_mbc(np.asarray(eigenvectors, dtype=complex), t, **p)
    w = _inertia_weights(p)
    out = []
    for j, mu in enumerate(np.atleast_1d(multipliers)):
        eta = np.log(complex(mu)) / tau
        est = _exponent_estimate(Z[:, j], w)
        k = np.round((est.imag - eta.imag) * tau / (2 * np.pi))
        out.append(eta + 1j * k * 2 * np.pi / tau)
    return np.array(out)


def label_model_modes(
    x, t: float = 0.0, eigvals=None, *, multipliers=None, interval=None, **params
) -> list[str]:
    """Label eigenvectors given in the model's state order at time ``t`` (e.g. Floquet
    eigenvectors of the monodromy from t = 0): maps them with :func:`model_to_mbc`, then
    :func:`label_modes`. With ``multipliers`` (and ``interval``, default 2π/Ω) the exponents
    come from :func:`floquet_exponents`."""
    if multipliers is not None and eigvals is None:
        eigvals = floquet_exponents(multipliers, x, interval, t, **params)
    return label_modes(model_to_mbc(np.asarray(x, dtype=complex), t, **params), eigvals, **params)
