"""Stabilization of a periodic system with no trim constraints: the same discrete machinery with
Z = Δx = x_n − x_{n−1} and a control held constant over each period, changed once per period."""

from __future__ import annotations

import numpy as np

from ._validate import positive_float, positive_int, vector
from .errors import InputError
from .model import as_model
from .observer import Estimator, measurement_matrix
from .results import StabilizeResult
from .riccati import dlqr, observer_gain
from .simulate import jacobian_full, trajectory

#: Reference magnitudes that make unit Riccati weights sensible for dimensional models:
#: Q = diag(1/s_x²), R = diag(1/s_u²). Models not listed use 1 for everything.
DEFAULT_SCALES: dict[str, dict] = {}


def design_weights(model, Q, R, state_scale, control_scale):
    """Q and R in physical units from unit weights on scaled quantities z/s_x, u/s_u."""
    n, m = model.n_states, model.n_controls
    defaults = DEFAULT_SCALES.get(model.name, {})
    if state_scale is None and "state_scale" in defaults:
        state_scale = defaults["state_scale"](model)
    if control_scale is None and "control_scale" in defaults:
        control_scale = defaults["control_scale"](model)
    sx = np.ones(n) if state_scale is None else np.broadcast_to(
        np.asarray(state_scale, dtype=float), (n,)).copy()
    su = np.ones(m) if control_scale is None else np.broadcast_to(
        np.asarray(control_scale, dtype=float), (m,)).copy()
    if np.any(~np.isfinite(sx)) or np.any(sx <= 0) or np.any(~np.isfinite(su)) or np.any(su <= 0):
        raise InputError("state_scale and control_scale must be finite and positive")
    Qd = np.diag(1.0 / sx**2) if Q is None else Q
    Rd = np.diag(1.0 / su**2) if R is None else R
    return Qd, Rd, sx, su


def stabilize(model, *, measure=None, x0=None, periods=50, control=True, controls0=None, Q=None,
              R=None, state_scale=None, control_scale=None, observer="current", tol=1e-8,
              steps_per_period=None, samples_per_period=1, progress=None) -> StabilizeResult:
    """Fly a system with no trim constraints to a periodic solution by discrete feedback.

    Once per period the change of state Δx_n = x_n − x_{n−1} (or its estimate from the measured
    outputs Y = C Δx) sets the control change Δu_n = −G Δx_n; the control is held constant over
    the next period. G = dlqr(Φ, Γ, Q, R) with Φ = ∂x(τ)/∂x0 (the monodromy matrix) and
    Γ = ∂x(τ)/∂u from the finite-difference Jacobian at ``x0``.

    Parameters
    ----------
    model : Model or str
    measure : None, "all", list of state names, or (p, n) array
        e.g. ``["pitch", "roll"]``.
    x0 : array (n,), optional
        The initial disturbance (default: the model's, else zeros).
    periods : int
        Periods to simulate (default 50).
    control : bool
        False simulates the free response (no feedback).
    Q, R : arrays, optional
        Riccati weights; default from ``state_scale``/``control_scale``:
        Q = diag(1/s_x²), R = diag(1/s_u²) (unit weights on scaled quantities).
    state_scale, control_scale : float or array, optional
        Reference magnitudes (default: the model's entry in ``DEFAULT_SCALES``, else 1).
    observer : {"current", "paper"}
    tol : float
        Periodicity tolerance for ``converged`` (max|Δx| in the last period).
    """
    model = as_model(model)
    n, m = model.n_states, model.n_controls
    if m == 0:
        raise InputError(f"model '{model.name}' has no controls to stabilize with")
    periods = positive_int(periods, "periods")
    tol = positive_float(tol, "tol")
    x = np.zeros(n) if x0 is None else vector(x0, n, "x0")
    u = np.zeros(m) if controls0 is None else vector(controls0, m, "controls0")
    sampling = dict(steps_per_period=steps_per_period, samples_per_period=samples_per_period)
    tau = model.period / samples_per_period
    Qd, Rd, _, _ = design_weights(model, Q, R, state_scale, control_scale)
    jr = jacobian_full(model, x, u, **sampling)
    A = jr.J[:n, :n] + np.eye(n)
    B = jr.J[:n, n:]
    G = L = None
    est = None
    rho_open = float(np.max(np.abs(np.linalg.eigvals(A))))
    rho_closed = rho_obs = None
    C, measure_name = measurement_matrix(measure, model.state_names, n)
    if control:
        lqr = dlqr(A, B, Qd, Rd)
        G = lqr.G
        rho_closed = float(np.max(np.abs(lqr.closed_loop_eigenvalues)))
        if C is not None:
            ob = observer_gain(A, C, Qd, np.eye(C.shape[0]) * _output_weight(C, Qd))
            L = ob.L
            rho_obs = float(np.max(np.abs(ob.error_eigenvalues)))
            est = Estimator(A, B, C, L, observer)
    ts, xs, us, per, hist = [], [], [], [], []
    du = np.zeros(m)
    for k in range(periods):
        tr = trajectory(model, x, u, **sampling)
        start = 0 if k == 0 else 1
        ts.append(tr.t[start:] + k * tau)
        xs.append(tr.x[start:])
        us.append(np.repeat(u[None, :], len(tr.t) - start, axis=0))
        dx = tr.x_end - x
        per.append(float(np.max(np.abs(dx))))
        hist.append(u.copy())
        if progress is not None:
            progress(k + 1, periods, per[-1])
        if control:
            zhat = dx if est is None else est.update(C @ dx, du)
            du = -G @ zhat
            u = u + du
        x = tr.x_end
    periodicity = np.array(per)
    return StabilizeResult(
        model=model.name, converged=bool(periodicity[-1] < tol), periods=periods, control=control,
        periodicity=periodicity, control_history=np.array(hist), t=np.concatenate(ts),
        x=np.vstack(xs), u=np.vstack(us), state_names=model.state_names,
        control_names=model.control_names, parameters=model.parameters, measure=measure_name,
        tol=tol, A=A, B=B, G=G, L=L, spectral_radius_open=rho_open,
        spectral_radius_closed=rho_closed, spectral_radius_observer=rho_obs,
    )


def _output_weight(C, Q):
    """Measurement weight consistent with the state scaling: the mean of Q on measured states."""
    d = np.diag(Q)
    sel = np.abs(C).sum(axis=0) > 0
    return float(np.mean(d[sel])) if sel.any() else 1.0
