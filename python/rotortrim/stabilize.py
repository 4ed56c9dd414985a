"""Stabilization of a periodic system with no trim constraints: the same discrete machinery with
Z = Δx = x_n − x_{n−1} and a control held constant over each period, changed once per period."""

from __future__ import annotations

import numpy as np

from ._validate import positive_float, positive_int, vector
from .blackbox_stabilize import stabilize_black_box
from .discrete import discrete_model, state_model
from .errors import InputError, SimulationDiverged, noting
from .jacobian import check_difference, jacobian_full
from .model import as_model
from .observer import Estimator, check_observer, measurement_matrix
from .period_map import check_steps, trajectory
from .results import StabilizeResult
from .riccati import dlqr, observer_gain


def initial_state(model, x0=None) -> np.ndarray:
    """The initial state of a stabilization run.

    ``None``: the model's ``default_disturbance`` (zeros unless the model declares one); a
    mapping ``{state name: value}``: those states (model units, rad and rad/s), the rest zero;
    else an array of length n_states.
    """
    n = model.n_states
    if x0 is None:
        return vector(model.default_disturbance, n, "default x0")
    if isinstance(x0, dict):
        x = np.zeros(n)
        for name, value in x0.items():
            if name not in model.state_names:
                raise InputError(f"unknown state {name!r} in x0; choose from: "
                                 f"{', '.join(model.state_names)}")
            x[model.state_names.index(name)] = vector(value, 1, f"x0[{name!r}]")[0]
        return x
    return vector(x0, n, "x0")


def _measured_scale(C, state_scale) -> np.ndarray:
    """s_y,i = √(Σ_j C_ij² s_x,j²): the reference of each measured combination."""
    return np.sqrt((np.asarray(C) ** 2) @ (np.asarray(state_scale) ** 2))


def observer_weights(model, C, state_scale, *, Q=None, observer_Q=None, observer_R=None):
    """Weights (Q_o, R_o) of the observer's Riccati problem, the dual LQR on (Aᵀ, (CA)ᵀ).

    The observer gain is the transpose of an LQR gain for the dual system, so its weights are
    the duals of the controller's: where the controller weighs deviations by 1/s² (unit weights
    on z/s_x), the observer weighs by s² (the expected size of the estimation error, as the
    process-noise covariance of a Kalman filter): Q_o = diag(s_x²), R_o = diag(s_y²), with
    s_y the measurement reference: the reference of the measured combination,
    √(Σ_j C_ij² s_x,j²), times the model's ``output_scale_factor`` when it declares one. This
    rule applies when the model declares ``state_scales`` or ``state_scale`` was given (and
    ``Q`` was not); ``state_scale`` is the argument of :func:`stabilize` (None: the model's
    ``state_scales``).

    Otherwise (unscaled models, or an explicit controller ``Q``) the legacy rule holds:
    Q_o = Q and R_o = (mean of Q's diagonal on the measured states)·1.

    ``observer_Q`` / ``observer_R`` given explicitly override either rule.
    """
    p = C.shape[0]
    scaled = Q is None and (model.state_scales is not None or state_scale is not None)
    sx = design_weights(model, Q, None, state_scale, None)[2]
    if scaled:
        Qo = np.diag(sx**2)
        sy = _measured_scale(C, sx) * (model.output_scale_factor or 1.0)
        Ro = np.diag(np.asarray(sy, dtype=float) ** 2)
    else:
        Qo = np.diag(1.0 / sx**2) if Q is None else Q
        Ro = np.eye(p) * _output_weight(C, Qo)
    return (Qo if observer_Q is None else observer_Q), (Ro if observer_R is None else observer_R)


def design_weights(model, Q, R, state_scale, control_scale):
    """Q and R in physical units from unit weights on scaled quantities z/s_x, u/s_u."""
    n, m = model.n_states, model.n_controls
    if state_scale is None:
        state_scale = model.state_scales
    if control_scale is None:
        control_scale = model.control_scales
    sx = np.ones(n) if state_scale is None else np.broadcast_to(
        np.asarray(state_scale, dtype=float), (n,)).copy()
    su = np.ones(m) if control_scale is None else np.broadcast_to(
        np.asarray(control_scale, dtype=float), (m,)).copy()
    if np.any(~np.isfinite(sx)) or np.any(sx <= 0) or np.any(~np.isfinite(su)) or np.any(su <= 0):
        raise InputError("state_scale and control_scale must be finite and positive")
    Qd = np.diag(1.0 / sx**2) if Q is None else Q
    Rd = np.diag(1.0 / su**2) if R is None else R
    return Qd, Rd, sx, su


def stabilize(model, *, measure=None, x0=None, periods=None, control=True, controls0=None,
              Q=None, R=None, state_scale=None, control_scale=None, observer="current",
              observer_Q=None, observer_R=None, tol=1e-8, steps_per_period=None,
              samples_per_period=1, difference="auto", hold=None, black_box=None,
              progress=None) -> StabilizeResult:
    """Fly a system with no trim constraints to a periodic solution by discrete feedback.

    Once per period the change of state Δx_n = x_n − x_{n−1} (or its estimate from the measured
    outputs Y = C Δx) sets the control change Δu_n = −G Δx_n; the control is held constant over
    the next period. G = dlqr(Φ, Γ, Q, R) with Φ = ∂x(τ)/∂x0 (the monodromy matrix) and
    Γ = ∂x(τ)/∂u from the Jacobian at ``x0`` (Eq. (11) with no constraints).

    Parameters
    ----------
    model : Model, str or Simulator
        A :class:`~rotortrim.simulator.Simulator` (a simulation whose states are hidden) is
        stabilized from its outputs by
        :func:`rotortrim.blackbox_stabilize.stabilize_black_box`: ``periods`` (default 300),
        ``controls0``, ``tol``, ``state_scale`` (taken as the output scale), ``control_scale``
        and ``progress`` pass to it, ``black_box`` passes its other options; the options that
        need the state (``measure``, ``x0``, ``hold``, ``Q``, ``R``, ``observer``, …) are refused.
    measure : None, "all", list of state names, or (p, n) array
        e.g. ``["pitch", "roll"]``.
    x0 : array (n,) or dict {state name: value}, optional
        The initial disturbance (default: the model's ``default_disturbance``, e.g. a roll step
        of 1° for ground resonance); a dict sets the named states, the rest zero.
    periods : int, optional
        Periods to simulate (default: the model's ``default_periods``, controlled or free;
        50 unless the model declares otherwise).
    control : bool
        False simulates the free response (no feedback).
    Q, R : arrays, optional
        Riccati weights; default from ``state_scale``/``control_scale``:
        Q = diag(1/s_x²), R = diag(1/s_u²) (unit weights on scaled quantities).
    state_scale, control_scale : float or array, optional
        Reference magnitudes (default: the model's ``state_scales``/``control_scales``, else 1).
    observer : {"current", "paper"}
    observer_Q, observer_R : arrays, optional
        Weights of the observer's dual Riccati problem (n × n, p × p); default from
        :func:`observer_weights`: Q_o = diag(s_x²), R_o = diag(s_y²) for scaled models.
    tol : float
        Periodicity tolerance for ``converged`` (max|Δx| in the last period).
    difference : {"auto", "exact", "central", "forward"}
        How the Jacobian is computed (see :func:`rotortrim.jacobian`); "auto": exact when the
        model provides it.
    hold : dict {state name: value}, optional
        Stabilize to a chosen equilibrium: the mean of each named state over a period is held
        at its value. The means become trim constraints e = mean − value whose integral enters
        Z = [Δx; e] as in the paper's Eq. (11), so the loop brings, e.g., the ground-resonance
        body back upright (``hold={"roll": 0.0}``) instead of settling where Δx = 0 happens to
        be reached. The means are taken as measured (they come from the held quantities over the
        period). Default None: the paper's Z = Δx.
    """
    if hasattr(model, "advance"):  # a Simulator: its states are hidden, identify from outputs
        state_only = {"measure": measure, "x0": x0, "hold": hold, "Q": Q, "R": R,
                      "observer_Q": observer_Q, "observer_R": observer_R,
                      "steps_per_period": steps_per_period}
        given = [k for k, v in state_only.items() if v is not None]
        given += [k for k, v, d in (("control", control, True), ("observer", observer, "current"),
                                    ("samples_per_period", samples_per_period, 1),
                                    ("difference", difference, "auto")) if v != d]
        if given:
            raise InputError(f"{', '.join(given)} need(s) the model's state: a Simulator shows "
                             "only its outputs (pass black-box options in black_box={...})")
        opts = dict(black_box or {})
        if state_scale is not None:
            opts.setdefault("output_scale", state_scale)
        if control_scale is not None:
            opts.setdefault("control_scale", control_scale)
        return stabilize_black_box(model, controls0, periods=300 if periods is None else periods,
                                   tol=tol, progress=progress, **opts)
    if black_box is not None:
        raise InputError("black_box options are for a Simulator; this is a Model")
    model = as_model(model)
    n, m = model.n_states, model.n_controls
    if m == 0:
        raise InputError(f"model '{model.name}' has no controls to stabilize with")
    if periods is None:
        periods = model.default_periods[0 if control else 1]
    periods = positive_int(periods, "periods")
    tol = positive_float(tol, "tol")
    x = initial_state(model, x0)
    x_start = x.copy()
    u = np.zeros(m) if controls0 is None else vector(controls0, m, "controls0")
    sampling = dict(steps_per_period=steps_per_period, samples_per_period=samples_per_period)
    tau = model.period / samples_per_period
    check_observer(observer)
    check_difference(difference)
    check_steps(model, steps_per_period, u)
    flown, held = model, None
    if hold:
        if not isinstance(hold, dict):
            raise InputError(f"hold must be a dict {{state name: value}}; found {hold!r}")
        flown = held = model.with_hold(hold)
    with noting(f"while computing the Jacobian of '{model.name}' at x0"):
        jr = jacobian_full(flown, x, u, difference=difference, **sampling)
    # A = Φ, B = Γ; with holds, Eq. (11): Z = [Δx; e], e the held means' errors, integrated
    A, B = discrete_model(jr.J, n) if held is not None else state_model(jr.J, n)
    G = L = None
    est = None
    rho_open = float(np.max(np.abs(np.linalg.eigvals(A[:n, :n]))))
    rho_closed = rho_obs = None
    C, measure_name = measurement_matrix(measure, model.state_names, n)
    if control:
        Qd, Rd, Qo, Ro, C = _weights(model, held, C, Q, R, state_scale, control_scale,
                                     observer_Q, observer_R)
        lqr = dlqr(A, B, Qd, Rd)
        G = lqr.G
        rho_closed = float(np.max(np.abs(lqr.closed_loop_eigenvalues)))
        if C is not None:
            ob = observer_gain(A, C, Qo, Ro, names=flown.z_names)
            L = ob.L
            rho_obs = float(np.max(np.abs(ob.error_eigenvalues)))
            est = Estimator(A, B, C, L, observer)
    ts, xs, us, per, hist, errs = [], [], [], [], [], []
    d = flown.targets
    du = np.zeros(m)

    def result(k: int) -> StabilizeResult:
        periodicity = np.array(per)
        extra = {"periods_jacobian": jr.periods}
        if held is not None:
            extra["hold"] = dict(hold)
            extra["hold_errors"] = np.array(errs)
        settled = bool(periodicity.size and periodicity[-1] < tol) and \
            (not errs or bool(np.max(np.abs(errs[-1])) < tol))
        return StabilizeResult(
            model=model.name, converged=settled, periods=k, control=control,
            periodicity=periodicity, control_history=np.array(hist).reshape(-1, m),
            t=np.concatenate(ts) if ts else np.zeros(0),
            x=np.vstack(xs) if xs else np.zeros((0, n)),
            u=np.vstack(us) if us else np.zeros((0, m)), state_names=model.state_names,
            control_names=model.control_names, parameters=model.parameters,
            measure=measure_name, tol=tol, A=A, B=B, G=G, L=L, spectral_radius_open=rho_open,
            spectral_radius_closed=rho_closed, spectral_radius_observer=rho_obs, x0=x_start,
            interval=tau, time_unit=model.time_unit, quantities=model.quantities(),
            extra=extra)

    for k in range(periods):
        try:
            with noting(f"in period {k + 1} of the stabilization of '{model.name}'"):
                tr = trajectory(flown, x, u, **sampling, period=k + 1)
        except SimulationDiverged as exc:
            exc.result = result(k)  # the history up to the period that diverged
            exc.result.extra["diverged_in_period"] = k + 1
            raise
        start = 0 if k == 0 else 1
        ts.append(tr.t[start:] + k * tau)
        xs.append(tr.x[start:])
        us.append(np.repeat(u[None, :], len(tr.t) - start, axis=0))
        dx = tr.x_end - x
        per.append(float(np.max(np.abs(dx))))
        hist.append(u.copy())
        if progress is not None:
            progress(k + 1, periods, per[-1])
        z = dx
        if held is not None:
            errs.append(tr.g - d)
            z = np.concatenate([dx, errs[-1]])
        if control:
            zhat = z if est is None else est.update(C @ z, du)
            du = -G @ zhat
            u = u + du
        x = tr.x_end
    return result(periods)


def _weights(model, held, C, Q, R, state_scale, control_scale, observer_Q, observer_R):
    """The controller's (Q, R) and the observer's (Q_o, R_o) and C, for Z = Δx or, with holds,
    Z = [Δx; e]: each held mean weighted like its state (the same reference s_x,i), and measured
    (C gains an identity block for the means)."""
    Qd, Rd, sx, _ = design_weights(model, Q if held is None else None, R, state_scale,
                                   control_scale)
    if held is None:
        Qo = Ro = None
        if C is not None:
            Qo, Ro = observer_weights(model, C, state_scale, Q=Q, observer_Q=observer_Q,
                                      observer_R=observer_R)
        return Qd, Rd, Qo, Ro, C
    index = [model.state_names.index(name[len("mean_"):]) for name in held.constraint_names]
    c = len(index)
    sz = np.concatenate([sx, sx[index]])
    Qd = np.diag(1.0 / sz**2) if Q is None else Q
    Qo = Ro = None
    if C is not None:
        p = C.shape[0]
        C = np.block([[C, np.zeros((p, c))], [np.zeros((c, model.n_states)), np.eye(c)]])
        scaled = Q is None and (model.state_scales is not None or state_scale is not None)
        if scaled:
            sy = _measured_scale(C, sz) * (model.output_scale_factor or 1.0)
            Qo, Ro = np.diag(sz**2), np.diag(sy**2)
        else:
            Qo, Ro = Qd, np.eye(C.shape[0]) * _output_weight(C, Qd)
        Qo = Qo if observer_Q is None else observer_Q
        Ro = Ro if observer_R is None else observer_R
    return Qd, Rd, Qo, Ro, C


def _output_weight(C, Q):
    """Measurement weight consistent with the state scaling: the mean of Q on measured states."""
    d = np.diag(Q)
    sel = np.abs(C).sum(axis=0) > 0
    return float(np.mean(d[sel])) if sel.any() else 1.0
