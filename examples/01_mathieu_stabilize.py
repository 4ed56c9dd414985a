"""A Mathieu oscillator with a force input, stabilized by a control changed once per period.

    x'' + c x' + (a − 2q cos 2t) x = u,    period T = π.

For a = 1, q = 0.3 the oscillator sits in the first instability tongue: a Floquet multiplier is
about −1.54, so a small disturbance grows by half each period. ``rotortrim.stabilize`` samples it
once per period, builds the discrete model Δx_{n+1} = Φ Δx_n + Γ Δu_n from the finite-difference
Jacobian of the one-period map, and feeds back Δu_n = −G Δx_n with the Riccati gain G, holding u
constant over each period. With only x measured, the current observer estimates Δx.

Run: python examples/01_mathieu_stabilize.py
"""

import math

import numpy as np
import rotortrim

A, Q, C = 1.0, 0.3, 0.02


def mathieu(t, x, u):
    """dx/dt for x = (x, x'), u = (force,)."""
    return np.array([x[1], u[0] - C * x[1] - (A - 2.0 * Q * math.cos(2.0 * t)) * x[0]])


def main():
    model = rotortrim.Model.from_python(
        mathieu, n_states=2, n_controls=1, period=math.pi, steps_per_period=200,
        name="mathieu", state_names=["x", "x_dot"], control_names=["u"])

    fl = rotortrim.floquet(model)
    print(f"{model}\nFloquet multipliers at rest: {np.round(fl.multipliers, 6)}")
    # Liouville: det Φ = exp(∫ tr A dt) = exp(−cT).
    assert abs(np.prod(fl.multipliers).real - math.exp(-C * math.pi)) < 1e-8
    assert fl.spectral_radius > 1.0, "expected an unstable oscillator"

    free = rotortrim.stabilize(model, x0=[0.1, 0.0], periods=15, control=False)
    print(f"free response:  |Δx| per period {free.periodicity[0]:.3e} → "
          f"{free.periodicity[-1]:.3e} in {free.periods} periods")

    for measure in ("all", ["x"]):
        res = rotortrim.stabilize(model, x0=[0.1, 0.0], periods=60, measure=measure)
        print(f"controlled (measured: {res.measure:>3}): ρ(Φ) = {res.spectral_radius_open:.4f}, "
              f"ρ(Φ − ΓG) = {res.spectral_radius_closed:.4f}"
              + (f", ρ(Φ − LCΦ) = {res.spectral_radius_observer:.4f}"
                 if res.spectral_radius_observer is not None else "")
              + f"; |Δx| {res.periodicity[0]:.3e} → {res.periodicity[-1]:.3e}, "
              f"final u = {res.control_history[-1, 0]:+.6f}")
        assert res.converged and res.spectral_radius_closed < 1.0
    assert free.periodicity[-1] > 100 * free.periodicity[0]
    print("ok")


if __name__ == "__main__":
    main()
