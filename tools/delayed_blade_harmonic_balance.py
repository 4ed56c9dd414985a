"""The trim of the delayed-inflow flap blade (examples/05_delayed_inflow_blade.py) by harmonic
balance: an independent reference, exact to round-off and to the (exponentially small) tail of
the truncated Fourier series.

The equation (ψ the nondimensional time, ()' = d/dψ, λ(ψ) = λ0 + k_λ β(ψ − τ)):

    β'' + d(ψ) β' + s(ψ) β + (γ/8) k_λ w(ψ) β(ψ − τ) = (γ/8)[θ(ψ) a(ψ) − λ0 w(ψ)],
    d = (γ/8)(1 + (4/3)μ sinψ),  s = P + (γ/8)((4/3)μ cosψ + μ² sin2ψ),
    a = 1 + (8/3)μ sinψ + 2μ² sin²ψ,  w = 4/3 + 2μ sinψ,  θ = θ0 + θs sinψ + θc cosψ,

is linear in β and in Θ, with coefficients that are trigonometric polynomials. Its 2π-periodic
orbit β = Σ_{|k|≤K} b_k e^{ikψ} therefore solves one complex linear system per right-hand side,
L b = f0 + F Θ, where L holds −k², ik·d, s and the delay exactly as e^{−ikτ}. The constraint means
are linear in b: mean β = b_0, mean 2β cosψ = 2 Re b_1, mean 2β sinψ = −2 Im b_1; so the trim Θ is
one 3×3 solve. The periodic orbit exists whether or not it is stable (no multiplier equal to 1).

Run: python tools/delayed_blade_harmonic_balance.py
"""

from __future__ import annotations

import math

import numpy as np

DEFAULTS = dict(gamma=5.0, P=1.05**2, mu=0.3, lam0=0.03, k_lambda=0.5, tau=math.pi / 2)
TARGETS = np.array([0.05, 0.0, 0.0])


def _mult(coeffs, K):
    """Matrix of multiplication by Σ_j c_j e^{ijψ} on the coefficients b_{−K..K}, truncated."""
    n = 2 * K + 1
    M = np.zeros((n, n), complex)
    for j, c in coeffs.items():
        for k in range(-K, K + 1):
            if -K <= k + j <= K:
                M[k + j + K, k + K] += c
    return M


def _trig(const=0.0, sin=0.0, cos=0.0, sin2=0.0, sinsq=0.0):
    """Fourier coefficients {j: c_j} of const + sin·sinψ + cos·cosψ + sin2·sin2ψ + sinsq·sin²ψ."""
    c = {0: const + sinsq / 2.0}
    c[1] = cos / 2.0 + sin / 2j
    c[-1] = cos / 2.0 - sin / 2j
    c[2] = sin2 / 2j - sinsq / 4.0
    c[-2] = -sin2 / 2j - sinsq / 4.0
    return c


def periodic_orbit(theta, harmonics=20, **params):
    """Fourier coefficients b_k, k = −K..K, of the 2π-periodic β(ψ) (rad) for the controls
    ``theta`` = (θ0, θs, θc), rad."""
    p = {**DEFAULTS, **params}
    K, g8, mu = harmonics, p["gamma"] / 8.0, p["mu"]
    k = np.arange(-K, K + 1)
    D = np.diag(1j * k)
    d, s, wk = _operators(K, p)
    w = _trig(const=4.0 / 3.0, sin=2.0 * mu)
    L = D @ D + d @ D + s + wk @ np.diag(np.exp(-1j * k * p["tau"]))
    a = _trig(const=1.0, sin=8.0 / 3.0 * mu, sinsq=2.0 * mu * mu)
    th0, ths, thc = theta
    rhs = g8 * (_mult(a, K) @ _unit(_trig(const=th0, sin=ths, cos=thc), K)
                - p["lam0"] * _unit(w, K))
    return np.linalg.solve(L, rhs)


def _unit(coeffs, K):
    """The coefficient vector (k = −K..K) of a trigonometric polynomial {j: c_j}."""
    v = np.zeros(2 * K + 1, complex)
    for j, c in coeffs.items():
        v[j + K] += c
    return v


def constraint_means(b):
    """(mean β, mean 2β cosψ, mean 2β sinψ), rad, from the coefficients b_{−K..K}."""
    K = (len(b) - 1) // 2
    return np.array([b[K].real, 2.0 * b[K + 1].real, -2.0 * b[K + 1].imag])


def trim(harmonics=20, targets=TARGETS, **params):
    """The controls Θ = (θ0, θs, θc), rad, whose periodic orbit meets the three constraint
    ``targets`` (mean β, mean 2β cosψ, mean 2β sinψ), rad. The means are affine in Θ, so three
    unit solves and one 3×3 solve give it exactly."""
    g0 = constraint_means(periodic_orbit((0.0, 0.0, 0.0), harmonics, **params))
    G = np.column_stack([constraint_means(periodic_orbit(e, harmonics, **params)) - g0
                         for e in np.eye(3)])
    return np.linalg.solve(G, np.asarray(targets, float) - g0)


def evaluate(b, psi):
    """β(ψ) and β'(ψ), rad, from the coefficients b_{−K..K}; ``psi`` scalar or array, rad."""
    K = (len(b) - 1) // 2
    k = np.arange(-K, K + 1)
    e = np.exp(1j * np.multiply.outer(np.asarray(psi, float), k))
    return (e @ b).real, (e @ (1j * k * b)).real


def _operators(harmonics, p):
    K, g8, mu = harmonics, p["gamma"] / 8.0, p["mu"]
    d = _mult(_trig(const=g8, sin=g8 * 4.0 / 3.0 * mu), K)
    s = _mult(_trig(const=p["P"], cos=g8 * 4.0 / 3.0 * mu, sin2=g8 * mu * mu), K)
    w = g8 * p["k_lambda"] * _mult(_trig(const=4.0 / 3.0, sin=2.0 * mu), K)
    return d, s, w


def characteristic_exponent(guess, harmonics=20, iterations=50, **params):
    """A characteristic exponent σ (per radian of ψ; Floquet multiplier e^{2πσ}) of the delayed
    blade, refined by Newton from ``guess``: the homogeneous equation has the solution
    e^{σψ} Σ c_k e^{ikψ} when M(σ) c = 0,

        M(σ) = S² + d S + s + (γ/8) k_λ w E(σ),  S = diag(σ + ik),  E = diag(e^{−(σ+ik)τ}),

    a nonlinear eigenvalue problem (the delay makes it transcendental in σ). Newton runs on
    (M(σ) c = 0, ĉ·c = 1) from the smallest singular vector at the guess. Returns (σ, the final
    residual |M(σ) c| / |c|)."""
    p = {**DEFAULTS, **params}
    K, tau = harmonics, p["tau"]
    d, s, w = _operators(K, p)
    k = np.arange(-K, K + 1)

    def M(sig):
        S = np.diag(sig + 1j * k)
        E = np.diag(np.exp(-(sig + 1j * k) * tau))
        return S @ S + d @ S + s + w @ E, 2.0 * S + d - tau * (w @ E)

    sig = complex(guess)
    c = np.linalg.svd(M(sig)[0])[2][-1].conj()
    c_hat = c.conj() / np.vdot(c, c).real
    for _ in range(iterations):
        Ms, dM = M(sig)
        n = len(c)
        J = np.zeros((n + 1, n + 1), complex)
        J[:n, :n], J[:n, n], J[n, :n] = Ms, dM @ c, c_hat
        r = np.concatenate([Ms @ c, [c_hat @ c - 1.0]])
        step = np.linalg.solve(J, -r)
        c, sig = c + step[:n], sig + step[n]
        if abs(step[n]) < 1e-15 * max(1.0, abs(sig)):
            break
    return sig, np.linalg.norm(M(sig)[0] @ c) / np.linalg.norm(c)


def main():
    for k_lambda in (0.5, 0.8):
        theta = trim(k_lambda=k_lambda)
        b = periodic_orbit(theta, k_lambda=k_lambda)
        theta40 = trim(harmonics=40, k_lambda=k_lambda)
        print(f"k_λ = {k_lambda}: θ = {np.round(np.degrees(theta), 6)} deg; constraint means "
              f"{constraint_means(b)}; |b_20| = {abs(b[-1]):.1e}; K = 20 vs 40: "
              f"{np.abs(theta - theta40).max():.1e} rad")


if __name__ == "__main__":
    main()
