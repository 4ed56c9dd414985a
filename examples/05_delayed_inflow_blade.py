"""A flapping blade whose inflow lags its own flapping by a quarter revolution, written as a user
would write a simulation code: its own fixed-step RK4 and its own history buffer, inside a
``rotortrim.Simulator``. The library sees controls in, period averages and outputs out; the
state (β, β' and the whole history of β over the last τ) stays hidden, and it is infinite
dimensional.

The ``flap`` model of docs/models.md §0 with the uniform inflow λ replaced by a delayed one,
ψ = Ωt the nondimensional time, ()' = d/dψ:

    β'' + (γ/8)(1 + (4/3)μ sinψ) β' + [P + (γ/8)((4/3)μ cosψ + μ² sin2ψ)] β
        = (γ/8)[θ(1 + (8/3)μ sinψ + 2μ² sin²ψ) − λ(ψ)(4/3 + 2μ sinψ)],
    θ = θ0 + θs sinψ + θc cosψ,      λ(ψ) = λ0 + k_λ β(ψ − τ),

with τ = π/2, λ0 = 0.03, γ = 5, P = 1.05², μ = 0.3; one period is one revolution, 2π in ψ.
Controls Θ = (θ0, θs, θc), rad. Constraints, each a mean over one period: β, 2β cosψ, 2β sinψ
(coning β0 and the tip-path-plane tilts β1c, β1s, rad), with targets (0.05, 0, 0): the trim
errors are mean β − 0.05, mean 2β cosψ, mean 2β sinψ. Outputs at the end of each period:
β and β' (rad, rad per radian of ψ).

k_λ = 0.5 leaves the orbit stable; k_λ = 0.8 destabilizes the flap mode (``main`` prints the
largest multiplier of the discretized delay equation for both).

The integrator: classical RK4 with h = 2π/N (N = ``steps_per_period``, a multiple of 4 so that
τ = π/2 is D = N/4 steps). The delayed value at a step's ends is a stored grid value; at its
midpoint it is the cubic Hermite interpolant of the stored (β, β') at the two grid points around
ψ − τ, which keeps the scheme fourth order. The constraint means are RK4 quadratures of their
integrands along the same stages. tests/fmu/delayed_blade.c is the same algorithm in C, as an
FMU; tools/delayed_blade_harmonic_balance.py is the independent, exact reference for the trim.

Run: python examples/05_delayed_inflow_blade.py
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
from rotortrim.blackbox import trim_black_box
from rotortrim.simulator import Simulator, check_simulator

DEFAULTS = dict(gamma=5.0, P=1.05**2, mu=0.3, lam0=0.03, k_lambda=0.5, tau=math.pi / 2)
TARGETS = (0.05, 0.0, 0.0)


class DelayedInflowBlade(Simulator):
    """The delayed-inflow flap blade as a black-box simulation (see the module docstring).

    Parameters
    ----------
    k_lambda : float
        Inflow feedback gain k_λ, dimensionless (0.5 stable, 0.8 unstable).
    steps_per_period : int
        RK4 steps per revolution, N; a positive multiple of 4 such that τ·N/(2π) is an integer.
    history : callable, optional
        ``history(psi) -> (beta, beta_dot)`` for ψ in [−τ, 0], rad; the initial history. Default:
        the blade at rest, β = β' = 0.
    outputs : sequence of str
        Which of ``"beta"``, ``"beta_dot"`` to report at the end of each period (default both).
    gamma, P, mu, lam0, tau : float
        Lock number, flap frequency squared (per rev²), advance ratio, mean inflow ratio, delay
        (rad of ψ).
    """

    period = 2.0 * math.pi
    control_names = ["theta0", "theta_s", "theta_c"]
    constraint_names = ["beta0", "beta1c", "beta1s"]

    def __init__(self, k_lambda=0.5, steps_per_period=256, history=None, outputs=("beta", "beta_dot"),
                 **params):
        unknown = set(params) - set(DEFAULTS)
        if unknown:
            raise ValueError(f"unknown parameter(s) {sorted(unknown)}; valid: {sorted(DEFAULTS)}")
        p = {**DEFAULTS, **params, "k_lambda": float(k_lambda)}
        self.params = p
        n = int(steps_per_period)
        delay_steps = p["tau"] * n / (2.0 * math.pi)
        if n <= 0 or n != steps_per_period or abs(delay_steps - round(delay_steps)) > 1e-9 \
                or round(delay_steps) < 1:
            raise ValueError(f"steps_per_period = {steps_per_period} must be a positive integer N "
                             f"with τ·N/(2π) a whole number ≥ 1 (τ = {p['tau']})")
        bad = [o for o in outputs if o not in ("beta", "beta_dot")]
        if bad:
            raise ValueError(f"unknown output(s) {bad}; valid: 'beta', 'beta_dot'")
        self.output_names = list(outputs)
        self.targets = np.array(TARGETS)
        self.n, self.d = n, int(round(delay_steps))
        self.h = 2.0 * math.pi / n
        # Ring buffers of β and β' at the grid points ψ_j, j = step − D .. step, index j mod (D + 1).
        self.buf_b = [0.0] * (self.d + 1)
        self.buf_v = [0.0] * (self.d + 1)
        self.step = 0  # absolute RK4 step count; ψ = (step mod N)·h
        for j in range(-self.d, 1):
            b, v = history(j * self.h) if history is not None else (0.0, 0.0)
            self.buf_b[j % (self.d + 1)], self.buf_v[j % (self.d + 1)] = float(b), float(v)

    def state(self):
        """(β, β') now, rad and rad per radian of ψ: for tests; the trim never calls it."""
        j = self.step % (self.d + 1)
        return self.buf_b[j], self.buf_v[j]

    def save(self):
        return (self.step, list(self.buf_b), list(self.buf_v))

    def restore(self, token):
        self.step, b, v = token
        self.buf_b, self.buf_v = list(b), list(v)

    def advance(self, controls):
        """Run one revolution with Θ = ``controls`` (rad) held; return (g, y), see the class doc."""
        th0, ths, thc = (float(c) for c in controls)
        p, h, n, d1 = self.params, self.h, self.n, self.d + 1
        g8, mu, P, lam0, kl = p["gamma"] / 8.0, p["mu"], p["P"], p["lam0"], p["k_lambda"]
        bb, bv = self.buf_b, self.buf_v

        def accel(psi, b, v, bd):
            s, c = math.sin(psi), math.cos(psi)
            theta = th0 + ths * s + thc * c
            lam = lam0 + kl * bd
            damping = g8 * (1.0 + 4.0 / 3.0 * mu * s)
            stiffness = P + g8 * (4.0 / 3.0 * mu * c + mu * mu * 2.0 * s * c)
            forcing = g8 * (theta * (1.0 + 8.0 / 3.0 * mu * s + 2.0 * mu * mu * s * s)
                            - lam * (4.0 / 3.0 + 2.0 * mu * s))
            return forcing - damping * v - stiffness * b

        q0 = q1 = q2 = 0.0
        for _ in range(n):
            k = self.step
            psi = (k % n) * h
            i0, i1 = (k - self.d) % d1, (k - self.d + 1) % d1
            bd0, bd1 = bb[i0], bb[i1]
            bdm = 0.5 * (bd0 + bd1) + h * (bv[i0] - bv[i1]) / 8.0
            b, v = bb[k % d1], bv[k % d1]
            pm, pe = psi + 0.5 * h, psi + h
            a1 = accel(psi, b, v, bd0)
            b2, v2 = b + 0.5 * h * v, v + 0.5 * h * a1
            a2 = accel(pm, b2, v2, bdm)
            b3, v3 = b + 0.5 * h * v2, v + 0.5 * h * a2
            a3 = accel(pm, b3, v3, bdm)
            b4, v4 = b + h * v3, v + h * a3
            a4 = accel(pe, b4, v4, bd1)
            cm, sm = math.cos(pm), math.sin(pm)
            w1, w4 = b, b4
            w23 = b2 + b3
            q0 += h / 6.0 * (w1 + 2.0 * w23 + w4)
            q1 += h / 6.0 * (2.0 * w1 * math.cos(psi) + 4.0 * w23 * cm + 2.0 * w4 * math.cos(pe))
            q2 += h / 6.0 * (2.0 * w1 * math.sin(psi) + 4.0 * w23 * sm + 2.0 * w4 * math.sin(pe))
            nb = b + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)
            nv = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            self.step = k + 1
            bb[self.step % d1], bv[self.step % d1] = nb, nv
        if not (math.isfinite(q0) and math.isfinite(nb) and math.isfinite(nv)):
            raise FloatingPointError(f"the delayed blade diverged by step {self.step}")
        g = np.array([q0, q1, q2]) / self.period
        now = {"beta": nb, "beta_dot": nv}
        return g, np.array([now[o] for o in self.output_names])


def discrete_multipliers(k_lambda, steps_per_period=256, **params):
    """Eigenvalues of the one-period map of the discretized delay equation (its Floquet
    multipliers), largest modulus first: the map is linear in the 2(D + 1) stored values of β, β'
    (with Θ = 0, λ0 = 0), so its matrix is built column by column from unit histories."""
    sim = DelayedInflowBlade(k_lambda, steps_per_period, outputs=(), **{**params, "lam0": 0.0})
    d1 = sim.d + 1
    start = sim.save()
    cols = []
    for e in range(2 * d1):
        sim.restore(start)
        sim.buf_b, sim.buf_v = [0.0] * d1, [0.0] * d1
        (sim.buf_b if e < d1 else sim.buf_v)[e % d1] = 1.0
        sim.step = 0
        sim.advance((0.0, 0.0, 0.0))
        # After N steps the ring holds steps N − D .. N; read it in the same order as at step 0.
        order = [(sim.n + j) % d1 for j in range(d1)]
        cols.append([sim.buf_b[i] for i in order] + [sim.buf_v[i] for i in order])
    mult = np.linalg.eigvals(np.array(cols).T)
    return mult[np.argsort(-np.abs(mult))]


def _harmonic_balance():
    path = Path(__file__).resolve().parents[1] / "tools" / "delayed_blade_harmonic_balance.py"
    spec = importlib.util.spec_from_file_location("delayed_blade_harmonic_balance", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main():
    for k_lambda in (0.5, 0.8):
        rho = discrete_multipliers(k_lambda)
        print(f"k_λ = {k_lambda}: largest |multiplier| of the discretized delay equation "
              f"{abs(rho[0]):.4f} ({'stable' if abs(rho[0]) < 1 else 'UNSTABLE'})")
    hb = _harmonic_balance()
    theta = hb.trim(k_lambda=0.5)
    sim = DelayedInflowBlade(0.5)
    for _ in range(150):
        g, y = sim.advance(theta)
    err = np.abs(g - sim.targets).max()
    print(f"harmonic-balance trim θ = {np.round(np.degrees(theta), 5)} deg; the RK4 blade flown "
          f"150 periods with it: max |g − target| = {err:.2e} rad")
    assert err < 1e-6, err
    # The library trims the black box from its constraint means and outputs alone. tol bounds the
    # trim errors (rad of β); the controls then sit within a few tol of the exact trim.
    for k_lambda in (0.5, 0.8):
        res = trim_black_box(check_simulator(DelayedInflowBlade(k_lambda)), tol=1e-8)
        err = np.abs(np.asarray(res.controls) - hb.trim(k_lambda=k_lambda)).max()
        print(f"k_λ = {k_lambda}: black-box trim − harmonic balance: {err:.2e} rad "
              f"({res.periods_identify} periods identifying, {res.periods_flown} flying; "
              f"identified |multipliers| {np.round(np.abs(res.identification.multipliers), 4)})")
        assert res.converged and err < 1e-6, err
    print("ok")


if __name__ == "__main__":
    main()
