"""The auto-pilot on a black box: identify, augment the trim errors' integrator (Eq. (11)),
design the controller and the observer on the realization, fly once per period, re-identify
from the loop's own data when the prediction error grows.

With the realization s_{k+1} = A s_k + B ΔΘ_k, [Δe_k; Δy_k] = C s_k + D ΔΘ_k of
:func:`rotortrim.identify` (s the hidden state increment), the state the controller feeds back
after period k is Z_k = [s_{k+1}; e_k]; with ΔΘ_{k+1} the next control change,

    Z_{k+1} = [[A, 0], [C_e, I]] Z_k + [[B], [D_e]] ΔΘ_{k+1}          (the paper's Eq. (11))

where C_e, D_e are the trim-error rows of C and D. G = dlqr of this pair (unit weights by
default, as in the paper), ΔΘ_{k+1} = −G Ẑ_k; e_k is measured, s_{k+1} is predicted by the
current estimator of the realization (gain L: eig(A − LCA) from the dual Riccati equation).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from ._validate import positive_float, positive_int
from .errors import InputError, LinearAlgebraError, SimulationDiverged, TrimNotConverged, noting
from .identify import (
    Identification,
    default_observer_order,
    identify,
    identify_pulses,
    realize,
    required_samples,
)
from .predictive import predictive_move, trim_predictive
from .results import BlackBoxTrimResult
from .riccati import dlqr
from .simulator import Simulator, advance, can_save, check_simulator

Progress = Callable[[int, int, float], None]


def _design(ident: Identification, Q, R):
    c = ident.n_constraints
    r = ident.order
    A, B, C, D = ident.A, ident.B, ident.C, ident.D
    Aa = np.block([[A, np.zeros((r, c))], [C[:c], np.eye(c)]])
    Ba = np.vstack([B, D[:c]])
    return Aa, Ba, dlqr(Aa, Ba, Q, R)


def _log_entry(period: int, ident, lqr, amplitude: float, fit: float) -> dict:
    """What the run's log keeps of a design on a realization."""
    return {"period": period, "order": ident.order, "amplitude": amplitude, "fit_residual": fit,
            "closed_loop_spectral_radius": float(np.max(np.abs(lqr.closed_loop_eigenvalues))),
            "multipliers": ident.multipliers}


def trim_black_box(sim, x0=None, controls0=None, *, tol: float = 1e-6, max_periods: int = 300,
                   Q=None, R=None, amplitude: float = 1e-5, periods: int | None = None,
                   order: int | None = None, observer_order: int | None = None,
                   held_out: int = 2, seed: int = 0, reidentify: bool = True,
                   reidentify_threshold: float = 0.5, reidentify_window: int = 3,
                   max_reidentifications: int = 5, stall_window: int = 5,
                   reidentify_from: str = "experiment", method: str = "auto",
                   reidentify_every: int | None = None, pulse_threshold: float = 1e-6,
                   horizon: int = 30, moves: int = 2, rate: float = 0.8,
                   max_step: float | None = 0.03, workers: int = 1, executor=None,
                   raise_on_failure: bool = False,
                   progress: Progress | None = None) -> BlackBoxTrimResult:
    """Trim a :class:`~rotortrim.simulator.Simulator` from its trim errors and outputs alone.

    1. :func:`rotortrim.identify` excites the controls around ``controls0`` for a bounded
       number of periods and realizes (A, B, C, D) by OKID + ERA.
    2. The trim errors' integrator is augmented as in Eq. (11); G by DLQR (weights ``Q`` on
       Z = [s; e], ``R`` on ΔΘ, identity by default); the observer gain L on (A, C).
    3. The loop flies once per period: ΔΘ = −G Ẑ, one ``sim.advance``, the estimator's update.
       It stops when max|e| and max|Δy| are below ``tol`` and the estimator predicts the next
       increment of e below ``tol`` too.
    4. When the one-step innovation exceeds ``reidentify_threshold`` times the measured
       increment for ``reidentify_window`` periods running, or the error level of the last
       ``stall_window`` periods is not below 0.9 times that of the ``stall_window`` before
       (the loop stopped converging), and the error is still above 100 tol, the loop adds a
       dither of random signs to ΔΘ for 1.25 × as many periods as OKID needs, re-identifies
       from those periods of its own data, and redesigns G and L there.

    Parameters
    ----------
    sim : Simulator or Model
        A Model is wrapped by ``Simulator.from_model(sim, outputs=[], x0=x0)``.
    x0 : array, optional
        Initial state, for a Model only.
    controls0 : array (m,), optional
        Initial controls (default 0), in the controls' units (rad for the blade models).
    tol : float
        Tolerance on max|e| and max|Δy| (default 1e-6).
    max_periods : int
        Bound on the flown periods (after the identification), default 300.
    amplitude, periods, order, observer_order, held_out, seed
        The identification experiment's options (see :func:`rotortrim.identify`).
    reidentify : bool
        Allow re-identification (default True).
    method : {"auto", "okid", "pulses", "predictive"}
        "auto" (default): "okid" when the simulator cannot save/restore; with save/restore,
        "okid" from a saved start and, if that loop diverges, realizes no model or does not
        converge, the simulator restored there and "predictive" (the failed attempt's periods
        are counted in ``periods_identify``; ``extra["route"]`` and ``extra["first_route"]``
        say which route trimmed and why the first failed). "predictive" needs
        ``save``/``restore`` and identifies no realization: every period it
        measures the free response and the control step responses over ``horizon`` periods
        from a saved state (:func:`rotortrim.identify.step_responses`) and flies the first
        move of a rate-weighted least-squares plan on them — the route that trims an unstable
        rotor from a cold start (docs/black_box.md, case b).
        How the realization is identified: "okid" — :func:`rotortrim.identify`, one
        excitation sequence; "pulses" — :func:`rotortrim.identify.identify_pulses`, m + 1 runs
        of 2·``observer_order`` + 1 periods from one saved state (needs ``save``/``restore``;
        ``observer_order`` is then the Hankel block count h, default 3, and ``pulse_threshold``
        the relative order threshold, default 1e-6). A re-identification by pulses restores the
        simulator afterwards: the loop continues where it was.
    reidentify_from : {"experiment", "loop"}
        With "okid": a fresh excitation around the current controls (default), or the loop's
        own data with a random-sign dither added to ΔΘ.
    reidentify_every : int, optional
        Also re-identify every so many flown periods (gain scheduling, like
        ``trim(..., relinearize=)``); default None.
    horizon, moves, rate, max_step, workers
        ``method="predictive"`` only (see :func:`rotortrim.predictive.trim_predictive`): the horizon N of the
        experiments (default 30 periods), the move times M (default 2), the prescribed rate α
        (default 0.8: period k of the horizon weighted α^−k), the trust region max|ΔΘ| per
        period (default 0.03, in the controls' units; None: none) and the threads of the
        experiments (default 1; more need ``sim.clone()``).
    executor : concurrent.futures.Executor or dask.distributed.Client, optional
        ``method="predictive"`` and ``"pulses"``: fly the runs of the experiments from a saved
        state there, each shipped as the simulator pickled at that state (it must pickle, e.g.
        an FMU that can serialize its state); see :mod:`rotortrim.experiments`.

    Returns
    -------
    BlackBoxTrimResult
    """
    options = dict(locals())
    if not isinstance(sim, Simulator) and not hasattr(sim, "advance"):
        sim = Simulator.from_model(sim, outputs=[], x0=x0)
        x0 = None
    check_simulator(sim)
    if reidentify_from not in ("experiment", "loop"):
        raise InputError(f"reidentify_from must be 'experiment' or 'loop', not {reidentify_from!r}")
    if method not in ("auto", "okid", "pulses", "predictive"):
        raise InputError(f"method must be 'auto', 'okid', 'pulses' or 'predictive', not "
                         f"{method!r}")
    if method == "auto":
        if can_save(sim):
            return _okid_then_predictive(sim, {**options, "sim": sim, "x0": None})
        method = "okid"
    if reidentify_every is not None:
        reidentify_every = positive_int(reidentify_every, "reidentify_every")
    tol = positive_float(tol, "tol")
    max_periods = positive_int(max_periods, "max_periods")
    reidentify_window = positive_int(reidentify_window, "reidentify_window")
    reidentify_threshold = positive_float(reidentify_threshold, "reidentify_threshold")
    c, p_out = len(sim.constraint_names), len(sim.output_names)
    m = len(sim.control_names)
    if c == 0:
        raise InputError("the simulator has no trim constraints: there is nothing to trim")
    d = np.asarray(sim.targets, dtype=float).reshape(-1)
    if method == "predictive":
        return trim_predictive(sim, controls0, tol=tol, max_periods=max_periods,
                                amplitude=amplitude, horizon=horizon, moves=moves, rate=rate,
                                max_step=max_step, workers=workers,
                                raise_on_failure=raise_on_failure, progress=progress,
                                executor=executor)
    if method == "pulses":
        if not isinstance(sim, Simulator) and x0 is not None:
            raise InputError("x0 can be given only with a Model")
        ident = identify_pulses(sim, controls0=controls0, amplitude=amplitude,
                                hankel=observer_order or 3, order=order,
                                threshold=pulse_threshold, executor=executor)
    else:
        ident = identify(sim, x0=x0, controls0=controls0, periods=periods, amplitude=amplitude,
                         order=order, observer_order=observer_order, held_out=held_out,
                         seed=seed)
    first = ident
    p_obs = ident.observer_order
    theta = ident.controls.copy()
    e, y = ident.last_error.copy(), ident.last_output.copy()
    rng = np.random.default_rng(seed + 1)
    errors, dys, history, ratios = [], [], [], []
    dither_left, dither_u, dither_w, dither_amp = 0, [], [], 0.0
    redone = 0
    periods_reidentify = 0
    log: list[dict] = []
    # the realization flown on, its design and estimator (set by adopt)
    Aa = Ba = lqr = G = A = B = C = D = L = sbar = None
    designed_at = 0

    def adopt(new, k, amplitude_used, fit):
        """Fly on ``new`` from here: its design, its estimator's prediction, a log entry."""
        nonlocal ident, Aa, Ba, lqr, G, A, B, C, D, L, sbar, designed_at
        ident = new
        Aa, Ba, lqr = _design(new, Q, R)
        G = lqr.G
        A, B, C, D, L = new.A, new.B, new.C, new.D, new.L
        sbar = new.state_prediction.copy()
        designed_at = len(ratios)
        log.append(_log_entry(k, new, lqr, amplitude_used, fit))

    adopt(ident, 0, ident.amplitude, ident.fit_residual)
    stall_window = positive_int(stall_window, "stall_window")
    converged = False
    k = 0
    for k in range(1, max_periods + 1):
        du = -G @ np.concatenate([sbar, e])
        if dither_left:
            du = du + dither_amp * np.where(rng.random(m) < 0.5, -1.0, 1.0)
        theta = theta + du
        try:
            with noting(f"in flown period {k} of the black-box trim (controls {theta})"):
                g, y_new = advance(sim, theta, k)
        except SimulationDiverged as exc:
            exc.result = _result(sim, False, k - 1, history, errors, dys, tol, first, ident, Aa,
                                 Ba, G, L, lqr, redone, ratios, log, periods_reidentify)
            raise
        e_new = g - d
        w = np.concatenate([e_new - e, y_new - y])
        nu = w - C @ sbar - D @ du
        sbar = A @ (sbar + L @ nu) + B @ du
        wn = float(np.linalg.norm(w))
        ratios.append(float(np.linalg.norm(nu)) / wn if wn > 0 else 0.0)
        e, y = e_new, y_new
        errors.append(e.copy())
        dys.append(float(np.max(np.abs(w[c:]), initial=0.0)))
        history.append(theta.copy())
        level = max(float(np.max(np.abs(e))), dys[-1])
        if progress is not None:
            progress(k, max_periods, level)
        if dither_left:
            dither_u.append(du)
            dither_w.append(w)
            dither_left -= 1
            if dither_left == 0:
                U, W = np.array(dither_u), np.array(dither_w)
                ident = realize(U, W, U.shape[0], p_obs, order=order)
                ident.n_constraints, ident.periods = c, U.shape[0]
                ident.control_names = list(sim.control_names)
                ident.measured_names = first.measured_names
                ident.amplitude = dither_amp
                adopt(ident, k, dither_amp, ident.fit_residual)
                redone += 1
            continue
        if level < tol and float(np.max(np.abs(C[:c] @ sbar))) < tol:
            converged = True
            break
        since = len(ratios) - designed_at
        W = reidentify_window
        levels = np.array([max(float(np.max(np.abs(ee))), dd) for ee, dd in
                           zip(errors[-2 * stall_window:], dys[-2 * stall_window:])])
        # the prediction error grew: the realization no longer describes the loop
        drift = since >= W and min(ratios[-W:]) > reidentify_threshold
        # or the loop stopped converging (a design with too thin a margin for this point)
        stall = (since >= 2 * stall_window
                 and levels[stall_window:].max() > 0.9 * levels[:stall_window].max())
        every = reidentify_every is not None and since >= reidentify_every
        if (reidentify and redone < max_reidentifications and (drift or stall or every)
                and level > 100 * tol):
            if method == "pulses":
                try:
                    new = identify_pulses(sim, controls0=theta, amplitude=amplitude,
                                          hankel=p_obs, order=order, threshold=pulse_threshold,
                                          baseline=False, last=np.concatenate([e, y]),
                                          executor=executor)
                except (InputError, LinearAlgebraError) as exc:
                    log.append({"period": k, "failed": str(exc)})
                    redone = max_reidentifications
                    continue
                periods_reidentify += new.periods
                adopt(new, k, amplitude, new.prediction_error)
                redone += 1
            elif reidentify_from == "loop":
                q = c + p_out
                dither_left = -(-5 * required_samples(m, q, p_obs) // 4)
                recent = np.abs(np.diff(np.array(history[-reidentify_window - 1:]), axis=0))
                dither_amp = max(amplitude, 0.3 * float(recent.max(initial=0.0)))
                dither_u, dither_w = [], []
            else:
                try:
                    new = identify(sim, controls0=theta, periods=periods, amplitude=amplitude,
                                   order=order, observer_order=p_obs, held_out=held_out,
                                   seed=seed + 1 + redone)
                except (InputError, LinearAlgebraError) as exc:
                    # the experiment ran but no model came of it: keep the design, stop trying
                    log.append({"period": k, "failed": str(exc)})
                    redone = max_reidentifications
                    periods_reidentify += required_samples(m, c + p_out, p_obs)
                    continue
                periods_reidentify += new.periods
                adopt(new, k, amplitude, new.fit_residual)
                theta = new.controls.copy()  # the experiment flew on from here
                e, y = new.last_error.copy(), new.last_output.copy()
                redone += 1
    res = _result(sim, converged, k, history, errors, dys, tol, first, ident, Aa, Ba, G, L, lqr,
                  redone, ratios, log, periods_reidentify)
    if raise_on_failure and not converged:
        raise TrimNotConverged(f"black-box trim did not converge to {tol:g} in {k} flown periods "
                               f"(final error {res.error_level[-1]:.3e})", res)
    return res


class _Counted:
    """A simulator whose ``advance`` calls are counted (the cost of a route that failed)."""

    def __init__(self, sim):
        self._sim, self.calls = sim, 0

    def advance(self, controls):
        self.calls += 1
        return self._sim.advance(controls)

    def __getattr__(self, name):
        return getattr(self._sim, name)


def _okid_then_predictive(sim, options) -> BlackBoxTrimResult:
    """``method="auto"`` with save/restore: the OKID/ERA loop from a saved start; if it diverges,
    fails to realize a model or does not converge, the simulator is restored to that start and
    trimmed by the predictive route. The failed attempt's periods count in
    ``periods_identify`` (and ``extra["first_route"]`` says what happened)."""
    token = sim.save()
    counted = _Counted(sim)
    try:
        first = trim_black_box(**{**options, "sim": counted, "method": "okid",
                                  "raise_on_failure": False})
        if first.converged:
            first.extra["route"] = "okid"
            return first
        reason = f"not converged in {first.periods_flown} flown periods"
    except (SimulationDiverged, LinearAlgebraError) as exc:
        reason = f"{type(exc).__name__}: {str(exc).splitlines()[0]}"
    spent = counted.calls
    sim.restore(token)
    res = trim_black_box(**{**options, "method": "predictive"})
    res.extra["route"] = "okid, then predictive"
    res.extra["first_route"] = {"method": "okid", "failed": reason, "periods": spent}
    res.periods_identify += spent
    if hasattr(res, "periods_jacobian"):
        res.periods_jacobian = res.periods_identify
    return res


def _result(sim, converged, k, history, errors, dys, tol, first, ident, Aa, Ba, G, L, lqr, redone,
            ratios, log, periods_reidentify=0) -> BlackBoxTrimResult:
    m = len(sim.control_names)
    c = len(sim.constraint_names)
    extra = {"closed_loop_spectral_radius": float(np.max(np.abs(lqr.closed_loop_eigenvalues))),
             "order": ident.order, "observer_order": ident.observer_order,
             "prediction_error": first.prediction_error, "designs": log}
    res = BlackBoxTrimResult(
        model=getattr(sim, "name", None) or getattr(getattr(sim, "model", None), "name", None)
        or type(sim).__name__,
        method="black-box", converged=converged, iterations=k,
        controls=history[-1] if history else first.controls.copy(), x0=np.zeros(0),
        trim_errors=np.array(errors).reshape(len(errors), c), periodicity=np.array(dys),
        control_history=np.array(history).reshape(len(history), m), tol=tol,
        control_names=list(sim.control_names), constraint_names=list(sim.constraint_names),
        state_names=[], parameters=dict(getattr(getattr(sim, "model", None), "parameters", {})
                                        or {}),
        measure=",".join(first.measured_names), observer="current", A=Aa, B=Ba, G=G, L=L,
        extra=extra, identification=ident, periods_identify=first.periods + periods_reidentify,
        periods_flown=k,
        reidentifications=redone, innovation_ratio=np.array(ratios),
    )
    # the identification is this trim's "Jacobian by some other method"
    names = {f.name for f in dataclasses.fields(res)}
    if "periods_jacobian" in names:
        res.periods_jacobian = res.periods_identify
    else:  # a TrimResult whose periods_simulated is a field
        res.periods_simulated = res.periods_identify + k
    return res


__all__ = ["trim_black_box", "BlackBoxTrimResult", "default_observer_order", "predictive_move"]
