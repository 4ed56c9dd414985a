"""The built-in ``flap`` model written by a user three ways — plain Python, vectorized Python,
and a numba ``@cfunc`` — each giving the built-in model's Jacobian to 1e-10.

The rigid flapping blade in forward flight (crates/rotor_core/src/models/flap.rs), ψ = Ωt:

    β'' + (γ/8)(1 + (4/3)μ sinψ) β' + [P + (γ/8)((4/3)μ cosψ + μ² sin2ψ)] β
        = (γ/8)[θ(1 + (8/3)μ sinψ + 2μ² sin²ψ) − λ(4/3 + 2μ sinψ)],
    θ = θ0 + θs sinψ + θc cosψ,

states (β, β'), controls (θ0, θs, θc), constraint integrands (β, 2β cosψ, 2β sinψ) whose means
are the coning β0 and the tip-path-plane tilts β1c, β1s.

Run: python examples/02_flap_user_models.py
"""

import math
import time

import numpy as np
import rotortrim

BUILTIN = rotortrim.models.flap()
p = BUILTIN.parameters
G8, P, MU, LAM = p["gamma"] / 8.0, p["P"], p["mu"], p["lam"]
META = dict(n_states=2, n_controls=3, period=2.0 * math.pi, targets=BUILTIN.targets,
            state_names=["beta", "beta_dot"], control_names=["theta0", "theta_s", "theta_c"],
            constraint_names=["beta0", "beta1c", "beta1s"])


# 1. Plain Python: x (2,), theta (3,) in; dx/dt (2,) out.
def flap(psi, x, th):
    s, c = math.sin(psi), math.cos(psi)
    theta = th[0] + th[1] * s + th[2] * c
    damping = G8 * (1.0 + 4.0 / 3.0 * MU * s)
    stiffness = P + G8 * (4.0 / 3.0 * MU * c + MU * MU * 2.0 * s * c)
    forcing = G8 * (theta * (1.0 + 8.0 / 3.0 * MU * s + 2.0 * MU * MU * s * s)
                    - LAM * (4.0 / 3.0 + 2.0 * MU * s))
    return [x[1], forcing - damping * x[1] - stiffness * x[0]]


def flap_constraints(psi, x, th):
    return [x[0], 2.0 * x[0] * math.cos(psi), 2.0 * x[0] * math.sin(psi)]


# 2. Vectorized Python, as solve_ivp(vectorized=True): x (2, k), theta (3, k) in; (2, k) out.
#    The same code works: every operation on x and theta broadcasts over the k columns.
flap_vectorized, flap_constraints_vectorized = flap, flap_constraints


def numba_cfuncs():
    """3. numba cfuncs int32(t, double* x, double* theta, double* out), 0 on success:
    (rhs, constraints)."""
    import numba
    from rotortrim.user_model import NUMBA_SIGNATURE as sig

    g8, p_, mu, lam = G8, P, MU, LAM  # globals are frozen into the compiled code

    @numba.cfunc(sig, error_model="numpy")
    def rhs(psi, x, th, out):
        s, c = math.sin(psi), math.cos(psi)
        theta = th[0] + th[1] * s + th[2] * c
        damping = g8 * (1.0 + 4.0 / 3.0 * mu * s)
        stiffness = p_ + g8 * (4.0 / 3.0 * mu * c + mu * mu * 2.0 * s * c)
        forcing = g8 * (theta * (1.0 + 8.0 / 3.0 * mu * s + 2.0 * mu * mu * s * s)
                        - lam * (4.0 / 3.0 + 2.0 * mu * s))
        out[0] = x[1]
        out[1] = forcing - damping * x[1] - stiffness * x[0]
        return 0

    @numba.cfunc(sig, error_model="numpy")
    def constraints(psi, x, th, out):
        out[0] = x[0]
        out[1] = 2.0 * x[0] * math.cos(psi)
        out[2] = 2.0 * x[0] * math.sin(psi)
        return 0

    return rhs, constraints


def numba_flap():
    rhs, constraints = numba_cfuncs()
    return rotortrim.Model.from_numba(rhs, constraints=constraints, name="flap-numba", **META)


def best_of(f, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    import rotortrim.user_model  # noqa: F401  (NUMBA_SIGNATURE)

    models = {
        "built-in (Rust)": BUILTIN,
        "plain Python": rotortrim.Model.from_python(
            flap, constraints=flap_constraints, name="flap-python", **META),
        "vectorized Python": rotortrim.Model.from_python(
            flap_vectorized, constraints=flap_constraints_vectorized, vectorized=True,
            name="flap-vectorized", **META),
    }
    try:
        models["numba cfunc"] = numba_flap()
    except ImportError:
        print("numba is not installed (pip install 'rotortrim[numba]'): skipping that one")

    points = [(np.zeros(2), np.zeros(3)), (np.array([0.05, -0.01]), np.array([0.1, 0.02, -0.03]))]
    print("central-difference Jacobians at two points:")
    print(f"{'model':<20} {'max |J − J_builtin|':>20} {'one Jacobian':>14}")
    for name, model in models.items():
        err = max(np.abs(rotortrim.jacobian(model, x0, th, difference="central")
                         - rotortrim.jacobian(BUILTIN, x0, th, difference="central")).max()
                  for x0, th in points)
        t = best_of(lambda: rotortrim.jacobian(model, *points[1], difference="central"))
        print(f"{name:<20} {err:>20.2e} {t * 1e3:>11.3f} ms")
        assert err <= 1e-10, f"{name}: Jacobian differs from the built-in model's by {err:.2e}"

    # And they trim alike.
    ref = rotortrim.trim(BUILTIN, tol=1e-10)
    for name, model in models.items():
        res = rotortrim.trim(model, tol=1e-10)
        assert res.converged and np.allclose(res.controls, ref.controls, atol=1e-9), name
    print(f"every model trims to θ = {np.round(np.degrees(ref.controls), 4)} deg "
          f"in {ref.iterations} periods")
    print("ok")


if __name__ == "__main__":
    main()
