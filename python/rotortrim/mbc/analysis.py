"""Multiblade (Coleman) analysis of Hammond's ground resonance model, computed with the core.

Hammond's model (``docs/ground_resonance.md``, ``docs/models.md`` §2): N blades lag by ξ_k about
hinges at offset e, blade k = 1..N at azimuth ψ_k = Ωt + 2π(k−1)/N (blade 1 at ψ = Ωt), on a hub at
height h above the body's pivot, x = h·pitch, y = −h·roll, with a base roll moment M as the control.

This module offers

* the constant-coefficient fixed-frame model valid when every damper works
  (:func:`multiblade_model`);
* the periodic model as the core has it: A(t), B(t) from the Rust right-hand side
  (:func:`first_order_matrices`), the monodromy and multipliers from ``rotortrim.floquet``
  (:func:`monodromy`, :func:`spectral_radius`) and the core's step rule
  (:func:`default_steps_per_period`);
* Deutsch's damping criterion (:func:`deutsch_criterion`);
* the band of rotor speeds with a multiplier outside the unit circle (:func:`instability_band`).

Parameters are passed by their public names (``**params``) and completed and validated by the
core's model (``rotortrim.models.ground_resonance``, or the ``model=`` given): one parameter
table, the Rust model's. MBC state order (length 2N + 4): ``xi_0, xi_1c, xi_1s, [xi_2c, xi_2s,
...], [xi_d], pitch, roll``, then the same names with ``_dot``; the model's own state order is
``xi1..xiN, pitch, roll, xi1_dot..xiN_dot, pitch_dot, roll_dot``. Units: rad, rad/s, s, SI.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..floquet import floquet as _floquet
from ..model import Model
from .transform import build, mbc_names
from .transform import resolve as _params

__all__ = [
    "MultibladeModel",
    "default_steps_per_period",
    "deutsch_criterion",
    "first_order_matrices",
    "instability_band",
    "monodromy",
    "multiblade_model",
    "spectral_radius",
]


@dataclass
class MultibladeModel:
    """Constant-coefficient fixed-frame model z' = A z + B M (all dampers working).

    Attributes
    ----------
    A : ndarray, shape (2N+4, 2N+4)
        State matrix, 1/s, in the MBC state order of :attr:`state_names`.
    B : ndarray, shape (2N+4, 1)
        Input matrix of the base roll moment M, per N·m·s².
    M, C, K : ndarray, shape (N+2, N+2)
        Second-order matrices of M q̈ + C q̇ + K q = F M_roll (rows: the projected blade
        equations in the order of q, then the pitch and roll moment equations).
    F : ndarray, shape (N+2, 1)
        Control distribution.
    state_names : list of str
    params : dict
        The parameter values used.
    """

    A: np.ndarray
    B: np.ndarray
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    F: np.ndarray
    state_names: list[str]
    params: dict = field(default_factory=dict)

    def eigvals(self) -> np.ndarray:
        """Eigenvalues of A, 1/s."""
        return np.linalg.eigvals(self.A)

    def multipliers(self) -> np.ndarray:
        """Floquet multipliers over one revolution, exp(T·eig A), T = 2π/Ω, largest first."""
        mu = np.exp(2 * np.pi / self.params["Omega"] * self.eigvals())
        return mu[np.argsort(-np.abs(mu), kind="stable")]


def multiblade_model(**params) -> MultibladeModel:
    """The constant-coefficient multiblade (fixed-frame) model, valid when all dampers work.

    With c_k = c_ξ for all blades and N ≥ 3, projecting the blade equations on the multiblade
    basis (K_ξ = k_ξ + e S_b Ω², n = cyclic order) gives::

        collective, differential:  I_b ξ̈ + c_ξ ξ̇ + K_ξ ξ = 0
        n-cosine: I_b(ξ̈_nc + 2nΩ ξ̇_ns − n²Ω² ξ_nc) + c_ξ(ξ̇_nc + nΩ ξ_ns) + K_ξ ξ_nc
                  − δ_n1 S_b h roll'' = 0
        n-sine:   I_b(ξ̈_ns − 2nΩ ξ̇_nc − n²Ω² ξ_ns) + c_ξ(ξ̇_ns − nΩ ξ_nc) + K_ξ ξ_ns
                  − δ_n1 S_b h pitch'' = 0
        pitch: (m_x + N m_b) h² pitch'' + c_x h² pitch' + k_x h² pitch − (N/2) S_b h ξ̈_1s = 0
        roll:  (m_y + N m_b) h² roll''  + c_y h² roll'  + k_y h² roll  − (N/2) S_b h ξ̈_1c = M

    because Σ_k sinψ_k ξ_k = (N/2) ξ_1s and Σ_k cosψ_k ξ_k = (N/2) ξ_1c for N ≥ 3. Only the
    n = 1 cyclic lag couples to the body; collective, differential and n ≥ 2 cyclic lag are
    reactionless and decoupled.

    Parameters
    ----------
    **params
        Model parameters (:data:`DEFAULTS`); ``inoperative`` is validated, then taken as 0.

    Returns
    -------
    MultibladeModel
        A = [[0, 1], [−M⁻¹K, −M⁻¹C]], B = [0; M⁻¹F], MBC state order of :func:`mbc_names` +
        (pitch, roll), then rates.
    """
    _params(params, need_mbc=True)  # validate what was given, `inoperative` included
    p = _params({**params, "inoperative": 0}, need_mbc=True)
    n, om, ib, sb, h = p["N"], p["Omega"], p["I_b"], p["S_b"], p["h"]
    c, kxi = p["c_xi"], p["k_xi"] + p["e"] * sb * om**2
    m = n + 2
    ip, ir = n, n + 1
    M, C, K = np.zeros((m, m)), np.zeros((m, m)), np.zeros((m, m))
    F = np.zeros((m, 1))
    reactionless = [0] + ([n - 1] if n % 2 == 0 else [])
    for j in reactionless:
        M[j, j], C[j, j], K[j, j] = ib, c, kxi
    for order in range(1, (n - 1) // 2 + 1):
        jc, js = 2 * order - 1, 2 * order
        w = order * om
        for j in (jc, js):
            M[j, j], C[j, j], K[j, j] = ib, c, kxi - ib * w**2
        C[jc, js], K[jc, js] = 2 * w * ib, c * w
        C[js, jc], K[js, jc] = -2 * w * ib, -c * w
    M[1, ir] = M[2, ip] = -sb * h
    _body_terms(M, C, K, p, ip, ir)
    M[ip, 2] = M[ir, 1] = -n / 2 * sb * h
    F[ir, 0] = 1.0
    A, B = _first_order(M, C, K, F)
    names = mbc_names(n) + ["pitch", "roll"]
    return MultibladeModel(A, B, M, C, K, F, names + [s + "_dot" for s in names], p)


def _body_terms(M, C, K, p, ip, ir):
    """The body's pitch and roll diagonal terms (x and y hub equations times h²), in place."""
    n, h = p["N"], p["h"]
    M[ip, ip], C[ip, ip], K[ip, ip] = (p["m_x"] + n * p["m_b"]) * h**2, p["c_x"] * h**2, p["k_x"] * h**2
    M[ir, ir], C[ir, ir], K[ir, ir] = (p["m_y"] + n * p["m_b"]) * h**2, p["c_y"] * h**2, p["k_y"] * h**2


def _first_order(M, C, K, F):
    m = M.shape[0]
    Mi_K, Mi_C, Mi_F = np.linalg.solve(M, K), np.linalg.solve(M, C), np.linalg.solve(M, F)
    A = np.block([[np.zeros((m, m)), np.eye(m)], [-Mi_K, -Mi_C]])
    B = np.vstack([np.zeros((m, F.shape[1])), Mi_F])
    return A, B


def first_order_matrices(t: float, *, model: Model | None = None, **params):
    """x' = A(t) x + B(t) M_roll in the model's state order, from the core's right-hand side.

    The model is linear in x and M_roll, so column j of A(t) is f(t, e_j, 0) and B(t) is
    f(t, 0, 1) (``t`` in s; A in 1/s, B per N·m·s²).

    Parameters
    ----------
    t : float
        Time, s.
    model : Model, optional
        The base model (default the registry's ground resonance model); ``params`` change it.
    **params
        Model parameters.

    Returns
    -------
    A : ndarray, shape (2N+4, 2N+4)
    B : ndarray, shape (2N+4, 1)
    """
    m = build(params, model)
    n, k = m.n_states, m.n_controls
    zero_u = np.zeros(k)
    A = np.column_stack([m.rhs(t, e, zero_u) for e in np.eye(n)])
    B = np.column_stack([m.rhs(t, np.zeros(n), u) for u in np.eye(k)])
    return A, B


def default_steps_per_period(*, model: Model | None = None, **params) -> int:
    """The core model's default RK4 steps per revolution (the rule of docs/ground_resonance.md)."""
    return build(params, model).default_steps_per_period


def monodromy(steps_per_period: int | None = None, samples_per_period: int = 1, *,
              model: Model | None = None, **params) -> np.ndarray:
    """The core's monodromy of the model over one revolution or one blade passage.

    Φ = ∂x(τ)/∂x(0), τ = T/q (T = 2π/Ω, q = ``samples_per_period``), from
    :func:`rotortrim.floquet` (exact tangent of the RK4 map when the model provides it). For q > 1
    it is the blade-relabelled passage map, whose q-th power is the one-revolution monodromy when
    every damper works.

    Parameters
    ----------
    steps_per_period : int, optional
        RK4 steps per revolution; default :func:`default_steps_per_period`.
    samples_per_period : int
        1, or N (needs ``inoperative=0``).
    model : Model, optional
        The base model (default the registry's ground resonance model); ``params`` change it.
    **params
        Model parameters.
    """
    m = build(params, model)
    res = _floquet(m, steps_per_period=steps_per_period, samples_per_period=samples_per_period,
                   find_orbit=False)
    return np.asarray(res.monodromy)


def spectral_radius(floquet=None, *, model: Model | None = None, **params) -> float:
    """Largest Floquet multiplier modulus over one revolution.

    Parameters
    ----------
    floquet : callable, optional
        ``floquet(**params) -> multipliers``; default: the eigenvalues of the core's
        :func:`monodromy`.
    model : Model, optional
        The base model for the default (the registry's ground resonance model when omitted).
    """
    if floquet is None:
        mu = np.linalg.eigvals(monodromy(model=model, **params))
    else:
        mu = np.asarray(floquet(**params))
    return float(np.max(np.abs(mu)))


def deutsch_criterion(**params) -> dict:
    """Deutsch's criterion for the lag damping needed against ground resonance.

    For each hub direction (x ↔ pitch, y ↔ roll)::

        c_ξ ≥ (N/4) ((1 − ν)/ν) S_b² ω² / c_hub,
        ν² = e S_b / I_b + k_ξ / (I_b Ω²),   ω² = k_hub / (m_hub + N m_b).

    Valid for a soft-inplane rotor (0 < ν < 1) with all dampers working; it is the
    product-of-dampings condition at the coalescence of the regressing lag and body frequencies
    (for ν ≥ 1, a stiff-inplane rotor, the required damping is ≤ 0: no coalescence).

    Returns
    -------
    dict
        ``{"nu": ν, "pitch": {...}, "roll": {...}}``, each direction with ``omega`` (rad/s),
        ``c_hub`` (N·s/m), ``required`` and ``actual`` lag damping (N·m·s/rad), ``margin``
        (actual/required) and ``sufficient`` (bool).
    """
    p = _params(params)
    nu = np.sqrt(_nu2(p))
    out: dict = {"nu": float(nu)}
    for label, ax in (("pitch", "x"), ("roll", "y")):
        omega2 = p[f"k_{ax}"] / (p[f"m_{ax}"] + p["N"] * p["m_b"])
        c_hub = p[f"c_{ax}"]
        if c_hub > 0 and nu > 0:
            req = p["N"] / 4 * (1 - nu) / nu * p["S_b"] ** 2 * omega2 / c_hub
        else:  # no hub damping, or no lag stiffness at all: no lag damping suffices
            req = np.inf
        out[label] = {
            "omega": float(np.sqrt(omega2)),
            "c_hub": float(c_hub),
            "required": float(req),
            "actual": float(p["c_xi"]),
            "margin": float(p["c_xi"] / req) if req > 0 else np.inf,
            "sufficient": bool(p["c_xi"] >= req),
        }
    return out


def _nu2(p: dict) -> float:
    """Rotating lag frequency squared, per rev²: ν² = e S_b / I_b + k_ξ / (I_b Ω²)."""
    return p["e"] * p["S_b"] / p["I_b"] + p["k_xi"] / (p["I_b"] * p["Omega"] ** 2)


def instability_band(
    lo: float = 5.0,
    hi: float = 60.0,
    n_scan: int = 111,
    tol: float = 1e-4,
    floquet=None,
    *,
    model: Model | None = None,
    **params,
) -> dict:
    """Rotor speeds Ω where a Floquet multiplier leaves the unit circle: scan, then bisection.

    Parameters
    ----------
    lo, hi : float
        Scan range of Ω, rad/s.
    n_scan : int
        Scan points (uniform in Ω).
    tol : float
        Bisection tolerance on each edge, rad/s.
    floquet : callable, optional
        ``floquet(**params) -> multipliers`` over one revolution; default the eigenvalues of
        the core's :func:`monodromy`.
    model : Model, optional
        The base model of the default (the registry's ground resonance model when omitted).
    **params
        Other model parameters (default: one damper inoperative).

    Returns
    -------
    dict
        ``{"bands": [(Ω_start, Ω_end), ...], "scan": (Ω array, max |μ| array)}``; an edge at
        ``lo`` or ``hi`` means the band continues past the scan range.
    """
    params = {k: v for k, v in params.items() if k != "Omega"}

    def rho(om):
        return spectral_radius(floquet, model=model, Omega=om, **params) - 1.0

    oms = np.linspace(lo, hi, n_scan)
    r = np.array([rho(o) for o in oms])

    def bisect(a, b, fa):
        while b - a > tol:
            mid = 0.5 * (a + b)
            fm = rho(mid)
            if (fm > 0) == (fa > 0):
                a, fa = mid, fm
            else:
                b = mid
        return 0.5 * (a + b)

    bands, start = [], (lo if r[0] > 0 else None)
    for i in range(1, n_scan):
        if (r[i] > 0) != (r[i - 1] > 0):
            edge = bisect(oms[i - 1], oms[i], r[i - 1])
            if r[i] > 0:
                start = edge
            else:
                bands.append((start, edge))
                start = None
    if start is not None:
        bands.append((start, hi))
    return {"bands": bands, "scan": (oms, r + 1.0)}
