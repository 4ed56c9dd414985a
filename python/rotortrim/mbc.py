"""Multiblade (Coleman) analysis of the ``ground-resonance`` model.

Hammond's model (``docs/ground_resonance.md``): N blades lag by ξ_k about hinges at offset e,
blade k = 1..N at azimuth ψ_k = Ωt + 2π(k−1)/N (blade 1 at ψ = Ωt), on a hub at height h above
the body's pivot, x = h·pitch, y = −h·roll, with a base roll moment M as the control.

This module is pure NumPy. It offers

* the multiblade transformation of the blade coordinates and rates (:func:`to_multiblade`,
  :func:`from_multiblade`, :func:`mbc_basis`) and of the whole model state
  (:func:`state_transformation`, :func:`model_to_mbc`, :func:`mbc_to_model`);
* the constant-coefficient fixed-frame model valid when every damper works
  (:func:`multiblade_model`);
* a reference assembly of the periodic model in the rotating blade coordinates
  (:func:`rotating_matrices`, :func:`first_order_matrices`) and a NumPy RK4 monodromy
  (:func:`monodromy`), used to cross-check the Rust model and to scan rotor speeds;
* Deutsch's damping criterion (:func:`deutsch_criterion`);
* mode labels from eigenvectors (:func:`mode_participation`, :func:`label_modes`,
  :func:`label_model_modes`);
* the band of rotor speeds with a multiplier outside the unit circle (:func:`instability_band`);
* a Floquet report in physical units with mode labels (:func:`floquet_report`,
  :func:`format_floquet_report`), which ``rotortrim floquet ground-resonance`` prints.

Multiblade coordinates, for N ≥ 3 blades (ν_n below is the cyclic order n = 1..⌊(N−1)/2⌋)::

    ξ_0  = (1/N) Σ_k ξ_k                         collective
    ξ_nc = (2/N) Σ_k ξ_k cos nψ_k                 cyclic, cosine
    ξ_ns = (2/N) Σ_k ξ_k sin nψ_k                 cyclic, sine
    ξ_d  = (1/N) Σ_k ξ_k (−1)^(k−1)               differential (even N only)
    ξ_k  = ξ_0 + Σ_n (ξ_nc cos nψ_k + ξ_ns sin nψ_k) + ξ_d (−1)^(k−1)

MBC state order (length 2N + 4): ``xi_0, xi_1c, xi_1s, [xi_2c, xi_2s, ...], [xi_d], pitch,
roll``, then the same names with ``_dot``. The model's own state order is ``xi1..xiN, pitch,
roll, xi1_dot..xiN_dot, pitch_dot, roll_dot``. Units: rad, rad/s, seconds, SI parameters.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import InputError, ParameterError

__all__ = [
    "DEFAULTS",
    "MultibladeModel",
    "azimuths",
    "default_steps_per_period",
    "deutsch_criterion",
    "first_order_matrices",
    "floquet_exponents",
    "floquet_report",
    "format_floquet_report",
    "from_multiblade",
    "instability_band",
    "label_model_modes",
    "label_modes",
    "mbc_basis",
    "mbc_names",
    "mbc_to_model",
    "mode_participation",
    "model_to_mbc",
    "monodromy",
    "multiblade_model",
    "rotating_matrices",
    "spectral_radius",
    "state_transformation",
    "to_multiblade",
]

#: Parameters of the ``ground-resonance`` model and their defaults (docs/models.md §2), SI.
DEFAULTS: dict[str, float] = {
    "N": 4,
    "m_b": 94.9,
    "S_b": 289.1,
    "I_b": 1084.7,
    "e": 0.3048,
    "k_xi": 0.0,
    "c_xi": 4067.5,
    "m_x": 8026.6,
    "m_y": 3283.6,
    "k_x": 1240481.8,
    "k_y": 1240481.8,
    "c_x": 51078.7,
    "c_y": 25539.35,
    "Omega": 27.0,
    "inoperative": 1,
    "h": 1.0,
}

#: Physical ranges, as in the Rust model's parameter table (inclusive).
_RANGES: dict[str, tuple[float, float]] = {
    "N": (1, 8),
    "m_b": (0.0, 1e5),
    "S_b": (0.0, 1e6),
    "I_b": (1e-6, 1e7),
    "e": (0.0, 100.0),
    "k_xi": (0.0, 1e10),
    "c_xi": (0.0, 1e9),
    "m_x": (0.0, 1e8),
    "m_y": (0.0, 1e8),
    "k_x": (0.0, 1e11),
    "k_y": (0.0, 1e11),
    "c_x": (0.0, 1e10),
    "c_y": (0.0, 1e10),
    "Omega": (0.1, 1e3),
    "inoperative": (0, 8),
    "h": (1e-3, 100.0),
}


def _params(params: dict, *, need_mbc: bool = False) -> dict:
    """Merge ``params`` into the defaults and validate them like the Rust model does."""
    unknown = set(params) - set(DEFAULTS)
    if unknown:
        raise ParameterError(
            f"unknown parameter(s) {sorted(unknown)} for model 'ground-resonance'; "
            f"valid parameters: {', '.join(DEFAULTS)}"
        )
    p = {**DEFAULTS, **params}
    for name, (lo, hi) in _RANGES.items():
        v = float(p[name])
        if not np.isfinite(v) or v < lo or v > hi:
            raise InputError(f"parameter '{name}' = {v} is outside its physical range [{lo}, {hi}]")
    for name in ("N", "inoperative"):
        if float(p[name]) != int(p[name]):
            raise InputError(f"parameter '{name}' = {p[name]} is not an integer")
        p[name] = int(p[name])
    if p["inoperative"] > p["N"]:
        raise InputError(
            f"parameter 'inoperative' = {p['inoperative']}: no such blade (N = {p['N']})"
        )
    n = p["N"]
    lam = n / 2 if n >= 3 else n
    if min(p["m_x"], p["m_y"]) + n * p["m_b"] <= lam * p["S_b"] ** 2 / p["I_b"]:
        raise InputError(
            "the mass matrix is not positive definite (min(m_x, m_y) + N m_b too small)"
        )
    if need_mbc and n < 3:
        raise InputError(f"the multiblade transformation needs N >= 3 blades, got N = {n}")
    return p


def _nu2(p: dict) -> float:
    """Rotating lag frequency squared, per rev²: ν² = e S_b / I_b + k_ξ / (I_b Ω²)."""
    return p["e"] * p["S_b"] / p["I_b"] + p["k_xi"] / (p["I_b"] * p["Omega"] ** 2)


def azimuths(t: float, N: int = 4, Omega: float = 27.0) -> np.ndarray:
    """Blade azimuths ψ_k = Ωt + 2π(k−1)/N, k = 1..N (rad; ``t`` in s, ``Omega`` in rad/s)."""
    return Omega * t + 2 * np.pi * np.arange(N) / N


def mbc_names(N: int = 4) -> list[str]:
    """Names of the multiblade lag coordinates, in order: xi_0, xi_1c, xi_1s, ..., [xi_d]."""
    names = ["xi_0"]
    for n in range(1, (N - 1) // 2 + 1):
        names += [f"xi_{n}c", f"xi_{n}s"]
    if N % 2 == 0:
        names.append("xi_d")
    return names


def mbc_basis(psi: float, N: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """The multiblade basis at blade-1 azimuth ``psi`` and its ψ-derivative.

    Returns
    -------
    L, dL : ndarray, shape (N, N)
        ξ = L q with q the multiblade coordinates (order of :func:`mbc_names`), and
        dL/dψ, so that ξ̇ = L q̇ + Ω (dL/dψ) q. ``L⁻¹ = diag(1/N, 2/N, ..., 1/N) Lᵀ``.
    """
    if N < 3:
        raise InputError(f"the multiblade transformation needs N >= 3 blades, got N = {N}")
    psi_k = psi + 2 * np.pi * np.arange(N) / N
    cols, dcols = [np.ones(N)], [np.zeros(N)]
    for n in range(1, (N - 1) // 2 + 1):
        cols += [np.cos(n * psi_k), np.sin(n * psi_k)]
        dcols += [-n * np.sin(n * psi_k), n * np.cos(n * psi_k)]
    if N % 2 == 0:
        cols.append((-1.0) ** np.arange(N))
        dcols.append(np.zeros(N))
    return np.column_stack(cols), np.column_stack(dcols)


def _mbc_weights(N: int) -> np.ndarray:
    """diag of L⁻¹ Lᵀ⁻¹ scaling: 1/N for collective and differential, 2/N for cyclic."""
    w = np.full(N, 2.0 / N)
    w[0] = 1.0 / N
    if N % 2 == 0:
        w[-1] = 1.0 / N
    return w


def to_multiblade(xi, psi: float, xi_dot=None, Omega: float = 27.0):
    """Rotating blade coordinates → multiblade coordinates.

    q = L(ψ)⁻¹ ξ and q̇ = L⁻¹ (ξ̇ − Ω L'(ψ) q), with L from :func:`mbc_basis`.

    Parameters
    ----------
    xi : array_like, shape (N,) or (N, k)
        Blade lag angles ξ_1..ξ_N, rad.
    psi : float
        Azimuth of blade 1, rad.
    xi_dot : array_like, optional
        Lag rates, rad/s; when given the multiblade rates are returned too.
    Omega : float
        Rotor speed, rad/s (only for the rates).

    Returns
    -------
    q or (q, q_dot)
    """
    xi = np.asarray(xi)
    n_b = xi.shape[0]
    L, dL = mbc_basis(psi, n_b)
    Linv = _mbc_weights(n_b)[:, None] * L.T
    q = Linv @ xi
    if xi_dot is None:
        return q
    return q, Linv @ (np.asarray(xi_dot) - Omega * (dL @ q))


def from_multiblade(q, psi: float, q_dot=None, Omega: float = 27.0):
    """Multiblade coordinates → rotating blade coordinates: ξ = L q, ξ̇ = L q̇ + Ω L' q.

    Parameters and shapes as in :func:`to_multiblade` (``q`` of length N).
    """
    q = np.asarray(q)
    L, dL = mbc_basis(psi, q.shape[0])
    xi = L @ q
    if q_dot is None:
        return xi
    return xi, L @ np.asarray(q_dot) + Omega * (dL @ q)


def state_transformation(t: float, **params) -> np.ndarray:
    """The matrix T(t) with x_model = T(t) z_mbc.

    x_model = (ξ_1..ξ_N, pitch, roll, ξ̇_1..ξ̇_N, pitch', roll'),
    z_mbc = (q, pitch, roll, q̇, pitch', roll'), q as in :func:`mbc_names`::

        T = [ diag(L, 1, 1)       0            ]
            [ Ω diag(L', 0, 0)    diag(L, 1, 1) ]

    T has period 2π/Ω; its inverse is :func:`model_to_mbc` applied to the identity.
    """
    p = _params(params, need_mbc=True)
    n, om = p["N"], p["Omega"]
    L, dL = mbc_basis(om * t, n)
    m = n + 2
    T = np.zeros((2 * m, 2 * m))
    T[:n, :n] = L
    T[m : m + n, m : m + n] = L
    T[m : m + n, :n] = om * dL
    for j in (n, n + 1):
        T[j, j] = T[m + j, m + j] = 1.0
    return T


def model_to_mbc(x, t: float = 0.0, **params) -> np.ndarray:
    """Model state(s) at time ``t`` (s) → MBC state(s); ``x`` of shape (2N+4,) or (2N+4, k)."""
    return np.linalg.solve(state_transformation(t, **params), np.asarray(x))


def mbc_to_model(z, t: float = 0.0, **params) -> np.ndarray:
    """MBC state(s) → model state(s) at time ``t`` (s)."""
    return state_transformation(t, **params) @ np.asarray(z)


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


def rotating_matrices(t: float, **params):
    """Second-order matrices of the model in its own coordinates q = (ξ_1..ξ_N, pitch, roll).

    M(t) q̈ + C(t) q̇ + K(t) q = F·M_roll, with s_k = sinψ_k, c_k = cosψ_k, K_ξ = k_ξ + e S_b Ω²::

        blade k: I_b ξ̈_k + c_k ξ̇_k + K_ξ ξ_k − S_b h (s_k pitch'' + c_k roll'') = 0
        pitch:   M_x h² pitch'' + c_x h² pitch' + k_x h² pitch
                 − S_b h Σ_k (s_k ξ̈_k + 2Ω c_k ξ̇_k − Ω² s_k ξ_k) = 0
        roll:    M_y h² roll'' + c_y h² roll' + k_y h² roll
                 − S_b h Σ_k (c_k ξ̈_k − 2Ω s_k ξ̇_k − Ω² c_k ξ_k) = M_roll

    (Hammond's x and y equations times h and −h, with x = h pitch, y = −h roll; M is symmetric.)
    M_x = m_x + N m_b, M_y = m_y + N m_b; c_k = c_ξ except 0 for blade ``inoperative``.

    Returns
    -------
    M, C, K : ndarray, shape (N+2, N+2)
    F : ndarray, shape (N+2, 1)
    """
    p = _params(params)
    n, om, ib, sb, h = p["N"], p["Omega"], p["I_b"], p["S_b"], p["h"]
    psi = azimuths(t, n, om)
    s, c = np.sin(psi), np.cos(psi)
    ck = np.full(n, float(p["c_xi"]))
    if p["inoperative"]:
        ck[p["inoperative"] - 1] = 0.0
    m = n + 2
    ip, ir = n, n + 1
    M, C, K = np.zeros((m, m)), np.zeros((m, m)), np.zeros((m, m))
    b = np.arange(n)
    M[b, b] = ib
    C[b, b] = ck
    K[b, b] = p["k_xi"] + p["e"] * sb * om**2
    M[b, ip] = M[ip, b] = -sb * h * s
    M[b, ir] = M[ir, b] = -sb * h * c
    C[ip, b], K[ip, b] = -2 * om * sb * h * c, om**2 * sb * h * s
    C[ir, b], K[ir, b] = 2 * om * sb * h * s, om**2 * sb * h * c
    _body_terms(M, C, K, p, ip, ir)
    F = np.zeros((m, 1))
    F[ir, 0] = 1.0
    return M, C, K, F


def first_order_matrices(t: float, **params):
    """x' = A(t) x + B(t) M_roll in the model's state order; see :func:`rotating_matrices`."""
    return _first_order(*rotating_matrices(t, **params))


def default_steps_per_period(**params) -> int:
    """The Rust model's default RK4 steps per revolution (same rule, see the docs)."""
    p = _params(params)
    n, om, ib, sb, h = p["N"], p["Omega"], p["I_b"], p["S_b"], p["h"]
    lam = n / 2 if n >= 3 else n
    g = (sb * h) ** 2 / ib
    mx, my = (p["m_x"] + n * p["m_b"]) * h**2, (p["m_y"] + n * p["m_b"]) * h**2
    i_eff = ib - lam * (sb * h) ** 2 / min(mx, my)
    c_max = p["c_xi"] if (n > 1 or p["inoperative"] == 0) else 0.0

    def rate(mass, damp, stiff):
        return damp / mass + np.sqrt(stiff / mass)

    w_lag = rate(i_eff, c_max, p["k_xi"] + p["e"] * sb * om**2)
    w_body = max(
        rate(mx - lam * g, p["c_x"] * h**2, p["k_x"] * h**2),
        rate(my - lam * g, p["c_y"] * h**2, p["k_y"] * h**2),
    )
    steps = max(256, int(np.ceil(16 * (om + max(w_lag, w_body)) * 2 * np.pi / om)))
    q = 8 * n
    return -(-steps // q) * q


def monodromy(
    steps_per_period: int | None = None, samples_per_period: int = 1, **params
) -> np.ndarray:
    """NumPy RK4 reference monodromy of the model (over one revolution or one blade passage).

    Integrates X' = A(t) X, X(0) = 1, with :func:`first_order_matrices`, over τ = T/q
    (T = 2π/Ω, q = ``samples_per_period``). For q > 1 the result is relabel ∘ Φ(τ, 0) (the
    blade coordinates shifted cyclically, as the Rust model's ``relabel_passage``), whose
    q-th power is the one-revolution monodromy when every damper works.

    Parameters
    ----------
    steps_per_period : int, optional
        RK4 steps per revolution; default :func:`default_steps_per_period`.
    samples_per_period : int
        1, or N (needs ``inoperative=0``).
    **params
        Model parameters.
    """
    p = _params(params)
    n, om = p["N"], p["Omega"]
    q = int(samples_per_period)
    if q not in (1, n) or (q == n > 1 and p["inoperative"] != 0):
        raise InputError(f"samples_per_period must be 1 (or N = {n} with inoperative=0), got {q}")
    steps = steps_per_period or default_steps_per_period(**params)
    if steps % q:
        raise InputError(
            f"steps_per_period = {steps} is not a multiple of samples_per_period = {q}"
        )
    T = 2 * np.pi / om
    dt = T / steps
    X = np.eye(2 * n + 4)

    def a(t):
        return first_order_matrices(t, **p)[0]

    for j in range(steps // q):
        t = j * dt
        ah = a(t + 0.5 * dt)
        k1 = a(t) @ X
        k2 = ah @ (X + 0.5 * dt * k1)
        k3 = ah @ (X + 0.5 * dt * k2)
        k4 = a(t + dt) @ (X + dt * k3)
        X = X + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    if q > 1:
        perm = np.arange(2 * n + 4)
        perm[:n] = np.roll(np.arange(n), 1)
        perm[n + 2 : 2 * n + 2] = n + 2 + np.roll(np.arange(n), 1)
        X = X[perm]
    return X


def spectral_radius(floquet=None, **params) -> float:
    """Largest Floquet multiplier modulus over one revolution.

    Parameters
    ----------
    floquet : callable, optional
        ``floquet(**params) -> multipliers``; default: eigenvalues of :func:`monodromy`.
    """
    if floquet is None:
        mu = np.linalg.eigvals(monodromy(**params))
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


def instability_band(
    lo: float = 5.0,
    hi: float = 60.0,
    n_scan: int = 111,
    tol: float = 1e-4,
    floquet=None,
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
        ``floquet(**params) -> multipliers`` over one revolution; default the NumPy RK4
        :func:`monodromy`.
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
        return spectral_radius(floquet, Omega=om, **params) - 1.0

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


def _match(target, values) -> np.ndarray:
    """Indices j(k) pairing each ``target[k]`` with the nearest unused ``values[j]``."""
    target, values = np.asarray(target, dtype=complex), np.asarray(values, dtype=complex)
    cost = np.abs(target[:, None] - values[None, :])
    out, used = np.empty(len(target), dtype=int), np.zeros(len(values), dtype=bool)
    for k in np.argsort(cost.min(axis=1), kind="stable"):
        j = int(np.argmin(np.where(used, np.inf, cost[k])))
        out[k], used[j] = j, True
    return out


def floquet_report(multipliers, monodromy, interval: float, samples_per_period: int = 1,
                   **params) -> dict:
    """The Floquet multipliers of the ``ground-resonance`` model in physical units, labelled.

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
    p = _params(params, need_mbc=True)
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
