"""Trim a user's own model to a constraint of the user's own: a flapping blade with a stiffening
hub spring, trimmed to a thrust coefficient (instead of a coning angle) and zero tip-path-plane
tilt.

The blade (ψ = Ωt, uniform inflow λ, advance ratio μ, Lock number γ, no reversed flow):

    β'' + P β + k₃ β³ = (γ/2) M(ψ),
    M = θ(1/4 + (2/3)μ sinψ + (1/2)μ² sin²ψ) − (λ + μβ cosψ)(1/3 + (1/2)μ sinψ)
        − β'(1/4 + (1/3)μ sinψ),

with the blade-element thrust of Q blades, C_T = (σa/2)·mean T(ψ),

    T = θ(1/3 + μ sinψ + μ² sin²ψ) − (λ + μβ cosψ)(1/2 + μ sinψ) − β'(1/3 + (1/2)μ sinψ),

and θ = θ0 + θs sinψ + θc cosψ. The constraint integrands are G = ((σa/2)T, 2β cosψ, 2β sinψ):
their means are C_T and the tilts β1c, β1s; the targets are (C_T*, 0, 0). The cubic spring
makes the periodic orbit depend nonlinearly on the controls; the discrete auto-pilot trims it
from θ = 0 with the Jacobian computed once, and Newton shooting cross-checks the answer.
The thrust error is weighted by Bryson's rule in Q; with unit weights the same trim takes a few
hundred periods (closed-loop spectral radius 0.94 instead of 0.62).

Run: python examples/03_user_trim_constraint.py
"""

import math

import numpy as np
import rotortrim

GAMMA, P, K3, MU, LAM = 5.0, 1.1025, 40.0, 0.3, 0.04
SIGMA, A_LIFT = 0.1, 2.0 * math.pi
CT_TARGET = 0.005


def pitch(psi, th):
    return th[0] + th[1] * math.sin(psi) + th[2] * math.cos(psi)


def rhs(psi, x, th):
    s, c = math.sin(psi), math.cos(psi)
    beta, rate = x[0], x[1]
    up = LAM + MU * beta * c
    moment = (pitch(psi, th) * (0.25 + 2.0 / 3.0 * MU * s + 0.5 * MU**2 * s * s)
              - up * (1.0 / 3.0 + 0.5 * MU * s) - rate * (0.25 + MU * s / 3.0))
    return [rate, 0.5 * GAMMA * moment - P * beta - K3 * beta**3]


def constraints(psi, x, th):
    s, c = math.sin(psi), math.cos(psi)
    beta, rate = x[0], x[1]
    up = LAM + MU * beta * c
    thrust = (pitch(psi, th) * (1.0 / 3.0 + MU * s + MU**2 * s * s)
              - up * (0.5 + MU * s) - rate * (1.0 / 3.0 + 0.5 * MU * s))
    return [0.5 * SIGMA * A_LIFT * thrust, 2.0 * beta * c, 2.0 * beta * s]


def main():
    model = rotortrim.Model.from_python(
        rhs, constraints=constraints, targets=[CT_TARGET, 0.0, 0.0],
        n_states=2, n_controls=3, period=2.0 * math.pi, name="stiff-blade",
        state_names=["beta", "beta_dot"], control_names=["theta0", "theta_s", "theta_c"],
        constraint_names=["CT", "beta1c", "beta1s"])

    # Z = [Δβ, Δβ', C_T − C_T*, β1c, β1s]: C_T errors are about ten times smaller than the
    # angle errors, so weight them by 10² (Bryson's rule) rather than the unit default.
    Q = np.diag([1.0, 1.0, 100.0, 1.0, 1.0])
    res = rotortrim.trim(model, Q=Q, tol=1e-9, max_periods=200)
    print(f"auto-pilot: converged={res.converged} in {res.iterations} periods; "
          f"θ = {np.round(np.degrees(res.controls), 5)} deg; "
          f"periods to 1e-6: {res.periods_to(1e-6)}")
    assert res.converged

    # Check the trim independently: one more period from the orbit at the trimmed controls.
    x1, g = rotortrim.period_map(model, res.x0, res.controls)
    print(f"check: C_T = {g[0]:.8f} (target {CT_TARGET}), β1c = {g[1]:+.2e}, "
          f"β1s = {g[2]:+.2e}, |x(T) − x0| = {np.abs(x1 - res.x0).max():.2e}")
    assert abs(g[0] - CT_TARGET) < 1e-8 and np.abs(g[1:]).max() < 1e-8
    assert np.abs(x1 - res.x0).max() < 1e-8

    newton = rotortrim.trim(model, method="newton", tol=1e-11)
    print(f"Newton shooting: {newton.iterations} iterations, "
          f"max |Δθ| vs auto-pilot = {np.abs(newton.controls - res.controls).max():.1e}")
    assert newton.converged and np.allclose(newton.controls, res.controls, atol=1e-7)

    print(f"the trimmed orbit is stable: largest |Floquet multiplier| = "
          f"{res.floquet.spectral_radius:.4f}; β(ψ=0) = {np.degrees(res.x0[0]):.3f} deg")
    assert res.floquet.stable
    print("ok")


if __name__ == "__main__":
    main()
