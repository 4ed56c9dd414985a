"""Test oracle: a NumPy assembly and RK4 of the ground-resonance model, independent of the core.

The library (``rotortrim.mbc``) computes with the Rust model; the tests compare it against this
module: the matrices M(t), C(t), K(t), F of the equations of docs/models.md §2 written out in the
model's own coordinates (:func:`rotating_matrices`), their first-order form
(:func:`first_order_matrices`), the step rule of the Rust model (:func:`default_steps_per_period`)
and a plain RK4 monodromy (:func:`monodromy`, :func:`multipliers`). Units: rad, rad/s, s, SI.
The parameter defaults are the core's (``rotortrim.models.ground_resonance().parameters``); the
equations are not.
"""

from __future__ import annotations

import numpy as np
import rotortrim
from rotortrim.errors import InputError


def _params(params: dict) -> dict:
    """The full parameter table (defaults filled in and validated by the core), N as int."""
    p = dict(rotortrim.models.ground_resonance(**params).parameters)
    p["N"], p["inoperative"] = int(p["N"]), int(p["inoperative"])
    return p


def azimuths(t: float, N: int, Omega: float) -> np.ndarray:
    """Blade azimuths ψ_k = Ωt + 2π(k−1)/N, k = 1..N, rad."""
    return Omega * t + 2 * np.pi * np.arange(N) / N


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
    steps = steps_per_period or default_steps_per_period(**p)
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


def multipliers(**params) -> np.ndarray:
    """Floquet multipliers over one revolution: the eigenvalues of :func:`monodromy`."""
    return np.linalg.eigvals(monodromy(**params))
