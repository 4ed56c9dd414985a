"""The discrete auto-pilot: trim a periodic system by feeding back, once per period, the errors
in periodicity and trim (the paper's Eqs. (4)–(19))."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ._validate import positive_float, positive_int, vector
from .errors import InputError, SimulationDiverged, TrimNotConverged, noting
from .floquet import floquet_of_monodromy
from .model import as_model
from .observer import Estimator, measurement_matrix
from .results import TrimResult
from .riccati import dlqr, observer_gain
from .simulate import DIFFERENCES, discrete_model, jacobian_full, period_map

Progress = Callable[[int, int, float], None]


def trim(model, *, measure=None, controls0=None, x0=None, Q=None, R=None, max_periods=100,
         tol=1e-6, observer="current", method="autopilot", steps_per_period=None,
         samples_per_period=1, floquet=True, raise_on_failure=False, observer_start="jacobian",
         relinearize: int | None = None, difference: str = "auto",
         progress: Progress | None = None) -> TrimResult:
    """Trim ``model``: find controls Θ and a periodic orbit x0 with x(τ) = x0 and g = d.

    The auto-pilot (``method="autopilot"``) linearizes once at the initial guess: the
    finite-difference Jacobian J of F(x0, Θ) = [x(τ) − x0; g − d] gives the discrete model
    Z_{n+1} = A Z_n + B ΔΘ_n of Eq. (11) with Z_n = [x_n − x_{n−1}; g_n − d]. The gain
    G = dlqr(A, B, Q, R) is then applied to the *nonlinear* simulation once per period,
    ΔΘ_n = −G Z_n (or −G Ẑ_n from an observer when only Y = C Z is measured), until
    max|e| and max|Δx| fall below ``tol``.

    Parameters
    ----------
    model : Model or str
    measure : None, "all", "trim-errors", list of names, or (p, n+c) array
        What of Z is measured. "trim-errors" is C = [0 | I], the constraint errors only.
    controls0, x0 : array, optional
        Initial controls (default 0) and initial state (default 0).
    Q, R : array or scalar, optional
        Riccati weights on Z (n+c) and ΔΘ (m); default identity (the paper's unit weights).
    max_periods : int
        Bound on the simulated periods (default 100).
    tol : float
        Convergence tolerance on max|g − d| and max|Δx| (default 1e-6).
    observer : {"current", "paper"}
        The estimator when not everything is measured; see :mod:`rotortrim.observer`.
    observer_start : {"jacobian", "zero"}
        The estimate the observer starts from. "jacobian" (default): Ẑ_1 = Z_1, which the
        Jacobian's base run measured in full (the paper assumes the Jacobian is available even
        when the states are not measurable in the loop); "zero": Ẑ_0 = 0.
    relinearize : int, optional
        Recompute the Jacobian, the gain G and the observer gain L at the current state and
        controls every ``relinearize`` periods (gain scheduling; each costs 2(n+m) extra
        simulated periods). Default None: one design at the initial guess, as in the paper.
    method : {"autopilot", "newton"}
        "newton" is Newton periodic shooting on the same map and Jacobian (a cross-check).
    steps_per_period, samples_per_period : int, optional
    floquet : bool
        Compute the Floquet multipliers of the trimmed orbit (default True).
    raise_on_failure : bool
        Raise :class:`TrimNotConverged` instead of returning ``converged=False``.
    progress : callable(period, max_periods, error_level), optional
    difference : {"auto", "exact", "central", "forward"}
        How every Jacobian of the trim is computed (the design's, Newton's, the Floquet
        analysis'). "auto" (default): the exact derivative of the RK4 map when the model
        provides it (the built-in models do), else central differences; see
        :func:`rotortrim.jacobian`.

    Returns
    -------
    TrimResult
    """
    model = as_model(model)
    n, m, c = model.n_states, model.n_controls, model.n_constraints
    if c == 0:
        raise InputError(f"model '{model.name}' has no trim constraints: use rotortrim.stabilize")
    max_periods = positive_int(max_periods, "max_periods")
    tol = positive_float(tol, "tol")
    theta = np.zeros(m) if controls0 is None else vector(controls0, m, "controls0")
    x = np.zeros(n) if x0 is None else vector(x0, n, "x0")
    sampling = dict(steps_per_period=steps_per_period, samples_per_period=samples_per_period)
    if difference not in DIFFERENCES:
        raise InputError(f"difference must be one of {', '.join(DIFFERENCES)}, not {difference!r}")
    jac = dict(sampling, difference=difference)  # every Jacobian of the trim
    if observer not in ("current", "paper"):
        raise InputError(f"observer must be 'current' or 'paper', not {observer!r}")
    if method == "newton":
        from .shooting import newton_trim

        res = newton_trim(model, x, theta, tol=tol, max_iter=max_periods, progress=progress,
                          **jac)
    elif method == "autopilot":
        if observer_start not in ("jacobian", "zero"):
            raise InputError(f"observer_start must be 'jacobian' or 'zero', not {observer_start!r}")
        if relinearize is not None:
            relinearize = positive_int(relinearize, "relinearize")
        res = _autopilot(model, x, theta, measure, Q, R, max_periods, tol, observer, sampling,
                         jac, progress, observer_start, relinearize)
    else:
        raise InputError(f"method must be 'autopilot' or 'newton', not {method!r}")
    if floquet and res.converged:
        with noting(f"while computing the Floquet multipliers of the trim of '{model.name}'"):
            jr = jacobian_full(model, res.x0, res.controls, **jac)
        res.periods_simulated += 2 * (n + m) + 1
        res.floquet = floquet_of_monodromy(jr.J[:n, :n] + np.eye(n),
                                           model.period / samples_per_period, model.state_names)
        res.floquet.x0, res.floquet.controls = res.x0, res.controls
    if raise_on_failure and not res.converged:
        raise TrimNotConverged(
            f"trim of '{model.name}' did not converge to {tol:g} in {res.iterations} "
            f"{'periods' if method == 'autopilot' else 'iterations'} (final error "
            f"{res.error_level[-1]:.3e})", res)
    return res


def _autopilot(model, x, theta, measure, Q, R, max_periods, tol, observer_kind, sampling, jac,
               progress, observer_start="jacobian", relinearize=None):
    n, m = model.n_states, model.n_controls
    d = model.targets
    with noting(f"while computing the Jacobian of '{model.name}' at the initial guess (period 1 "
                f"of the trim)"):
        jr = jacobian_full(model, x, theta, **jac)
    A, B = discrete_model(jr.J, n)
    lqr = dlqr(A, B, Q, R)
    G = lqr.G
    C, measure_name = measurement_matrix(measure, model.z_names, n)
    est = None
    L = None
    if C is not None:
        L = observer_gain(A, C).L
        est = Estimator(A, B, C, L, observer_kind)
    errors, periodicity, history = [], [], []
    # Period 1 is the Jacobian's base integration.
    x_next, g = jr.x_end, jr.g
    dtheta = np.zeros(m)
    converged = False
    redesigns = 0
    k = 0
    for k in range(1, max_periods + 1):
        if k > 1:
            try:
                with noting(f"in period {k} of the trim of '{model.name}' (controls {theta})"):
                    x_next, g = period_map(model, x, theta, **sampling)
            except SimulationDiverged as exc:
                # keep what was computed: the history up to the period that diverged
                exc.result = _result(model, "autopilot", False, k - 1, history, x, errors,
                                     periodicity, tol, measure_name, est, observer_kind, A, B, G,
                                     L, lqr)
                raise
        e = g - d
        dx = x_next - x
        errors.append(e)
        periodicity.append(float(np.max(np.abs(dx), initial=0.0)))
        history.append(theta.copy())
        level = max(float(np.max(np.abs(e))), periodicity[-1])
        if progress is not None:
            progress(k, max_periods, level)
        if level < tol:
            converged = True
            break
        z = np.concatenate([dx, e])
        if est is None:
            zhat = z
        elif k == 1 and observer_start == "jacobian":
            zhat = est.start(z)
        else:
            zhat = est.update(C @ z, dtheta)
        dtheta = -G @ zhat
        theta = theta + dtheta
        x = x_next
        if relinearize and k % relinearize == 0:
            with noting(f"while re-linearizing '{model.name}' after period {k} of the trim"):
                jr = jacobian_full(model, x, theta, **jac)
            A, B = discrete_model(jr.J, n)
            lqr = dlqr(A, B, Q, R)
            G = lqr.G
            redesigns += 1
            if est is not None:
                L = observer_gain(A, C).L
                est.retune(A, B, L)
    res = _result(model, "autopilot", converged, k, history, x, errors, periodicity, tol,
                  measure_name, est, observer_kind, A, B, G, L, lqr)
    res.periods_simulated += redesigns * 2 * (n + m)
    res.extra["relinearizations"] = redesigns
    return res


def _result(model, method, converged, k, history, x, errors, periodicity, tol, measure_name, est,
            observer_kind, A, B, G, L, lqr) -> TrimResult:
    n, m = model.n_states, model.n_controls
    extra = {"closed_loop_spectral_radius": float(np.max(np.abs(lqr.closed_loop_eigenvalues))),
             "gain_max": float(np.abs(G).max())}
    if est is not None:
        extra["observer_spectral_radius"] = float(np.max(np.abs(np.linalg.eigvals(est.Ac))))
    return TrimResult(
        model=model.name, method=method, converged=converged, iterations=k,
        controls=history[-1] if history else np.zeros(m), x0=x, trim_errors=np.array(errors),
        periodicity=np.array(periodicity), control_history=np.array(history), tol=tol,
        control_names=model.control_names, constraint_names=model.constraint_names,
        state_names=model.state_names, parameters=model.parameters, measure=measure_name,
        observer=None if est is None else observer_kind, A=A, B=B, G=G, L=L,
        periods_simulated=k + 2 * (n + m), extra=extra,
    )
