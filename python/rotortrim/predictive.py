"""The black-box trim by measured step responses (``trim_black_box(..., method="predictive")``):
no realization is identified; before each flown period, runs from the saved state measure the
free response and the step responses along the path the simulation is on, and a least-squares
plan over a horizon, weighted by the prescribed rate, gives the move (docs/black_box.md)."""

from __future__ import annotations

import numpy as np

from ._validate import positive_float
from .errors import InputError, SimulationDiverged, TrimNotConverged, noting
from .experiments import step_responses
from .results import BlackBoxTrimResult
from .simulator import advance, can_save


def predictive_move(resp, *, rate: float = 0.8, last_output=None, n_constraints: int,
                    regularization: float = 0.0) -> np.ndarray:
    """The control moves δ_0 … δ_{M−1} (M × m) that minimize, over the horizon of ``resp``,

        Σ_k α^−2k (|e_k(δ)|² + |y_k(δ) − y_{k−1}(δ)|²) + ``regularization`` · Σ_j |δ_j|²,

    with [e_k; y_k](δ) = free_k + Σ_{j ≤ k} steps_{j,k} δ_j the first-order prediction of
    :class:`rotortrim.experiments.StepResponses` (δ_j a step of the controls at period j, held
    after it) and α = ``rate``. Weighting period k by α^−k is the prescribed rate of
    :mod:`rotortrim.design` in a least-squares plan: a mode that the measurements see only
    weakly but that grows (the lag mode of an unstable rotor) weighs in as the horizon goes on,
    so the plan damps it instead of leaving it to grow. ``last_output`` (p,) is y of the period
    before the horizon (the first increment is left out without it)."""
    M, N, q, m = resp.steps.shape
    c = n_constraints
    a = float(rate)
    rows, rhs = [], []
    for k in range(N):
        w = a ** (-k)
        Sk = np.zeros((q, M * m))
        for j in range(min(M, k + 1)):
            Sk[:, j * m:(j + 1) * m] = resp.steps[j, k]
        rows.append(w * Sk[:c])
        rhs.append(-w * resp.free[k, :c])
        if q > c and (k or last_output is not None):
            prev_free = resp.free[k - 1, c:] if k else np.asarray(last_output, dtype=float)
            prev_S = np.zeros((q - c, M * m))
            if k:
                for j in range(min(M, k)):
                    prev_S[:, j * m:(j + 1) * m] = resp.steps[j, k - 1, c:]
            rows.append(w * (Sk[c:] - prev_S))
            rhs.append(-w * (resp.free[k, c:] - prev_free))
    if regularization > 0:
        rows.append(np.sqrt(regularization) * np.eye(M * m))
        rhs.append(np.zeros(M * m))
    delta, *_ = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)
    return delta.reshape(M, m)


def trim_predictive(sim, controls0, *, tol, max_periods, amplitude, horizon, moves, rate,
                     max_step, workers, raise_on_failure, progress,
                     executor=None) -> BlackBoxTrimResult:
    """The black-box loop of ``method="predictive"`` (receding horizon on measured step
    responses).

    Before each flown period: :func:`rotortrim.experiments.step_responses` from the current state
    (N + m Σ_j (N − j) periods, the simulator restored afterwards); if the last flown period's
    trim errors (and output increments), those of the first three held periods and the planned
    first move max|δ_0| are all below ``tol``, the trim has converged (the controls hold the
    rotor on its orbit, measured and predicted, and the plan asks for no further move).
    Otherwise :func:`predictive_move` plans M moves; the first is scaled into the trust region
    |ΔΘ|∞ ≤ ``max_step`` and flown. The stepped runs go to ``workers`` threads on clones, or
    to ``executor`` (a ``concurrent.futures.Executor`` or a ``dask.distributed.Client``; each
    run shipped as the simulator pickled at its saved state), as in ``step_responses``.
    """
    from .design import _rate

    if not can_save(sim):
        raise InputError("method='predictive' needs a simulator with save() and restore(token)")
    rate = _rate(rate, "rate")
    if max_step is not None:
        max_step = positive_float(max_step, "max_step")
    m, c = len(sim.control_names), len(sim.constraint_names)
    p_out = len(sim.output_names)
    d = np.asarray(sim.targets, dtype=float).reshape(-1)
    theta = np.zeros(m) if controls0 is None else np.array(controls0, dtype=float).reshape(-1)
    if theta.shape != (m,):
        raise InputError(f"controls0 must have {m} values; found {theta.shape}")
    errors, dys, history = [], [], []
    y_last = None
    periods_identify = 0
    converged = False
    radius = []
    k = 0
    held = min(3, horizon)
    for k in range(1, max_periods + 2):
        try:
            resp = step_responses(sim, theta, horizon=horizon, moves=moves, amplitude=amplitude,
                                  workers=workers, executor=executor)
        except SimulationDiverged as exc:
            exc.add_note(f"in the experiments before flown period {k} of the black-box trim")
            raise
        periods_identify += resp.periods
        free_e = resp.free[:held, :c]
        free_y = resp.free[:held, c:]
        if y_last is not None:
            free_dy = np.diff(np.vstack([y_last, free_y]), axis=0)
        else:
            free_dy = np.diff(free_y, axis=0)
        delta = predictive_move(resp, rate=rate, last_output=y_last, n_constraints=c)
        du = delta[0]
        big = float(np.max(np.abs(du)))
        if errors and max(float(np.max(np.abs(errors[-1]))), dys[-1], big) < tol and max(
                float(np.max(np.abs(free_e))), float(np.max(np.abs(free_dy), initial=0.0))) < tol:
            converged = True
            k -= 1
            break
        if k > max_periods:
            k = max_periods
            break
        if max_step is not None and big > max_step:
            du = du * (max_step / big)  # the trust region: |ΔΘ|∞ ≤ max_step
        theta = theta + du
        try:
            with noting(f"in flown period {k} of the black-box trim (controls {theta})"):
                g, y = advance(sim, theta, k)
        except SimulationDiverged as exc:
            exc.result = predictive_result(sim, False, k - 1, history, errors, dys, tol,
                                            periods_identify, horizon, moves, rate, max_step,
                                            amplitude, theta)
            raise
        e = g - d
        dy = float(np.max(np.abs(y - y_last), initial=0.0)) if (
            y_last is not None and p_out) else (0.0 if not p_out else float("inf"))
        y_last = y.copy()
        errors.append(e.copy())
        dys.append(dy)
        history.append(theta.copy())
        radius.append(big)
        if progress is not None:
            progress(k, max_periods, max(float(np.max(np.abs(e))), dy))
    res = predictive_result(sim, converged, k, history, errors, dys, tol, periods_identify,
                             horizon, moves, rate, max_step, amplitude, theta)
    if raise_on_failure and not converged:
        raise TrimNotConverged(f"black-box trim did not converge to {tol:g} in {k} flown periods "
                               f"(final error {res.error_level[-1]:.3e})", res)
    return res


def predictive_result(sim, converged, k, history, errors, dys, tol, periods_identify, horizon,
                       moves, rate, max_step, amplitude, theta) -> BlackBoxTrimResult:
    m, c = len(sim.control_names), len(sim.constraint_names)
    res = BlackBoxTrimResult(
        model=getattr(sim, "name", None) or getattr(getattr(sim, "model", None), "name", None)
        or type(sim).__name__,
        method="black-box", converged=converged, iterations=k,
        controls=history[-1].copy() if history else np.array(theta, dtype=float),
        x0=np.zeros(0), trim_errors=np.array(errors).reshape(len(errors), c),
        periodicity=np.array(dys), control_history=np.array(history).reshape(len(history), m),
        tol=tol, control_names=list(sim.control_names),
        constraint_names=list(sim.constraint_names), state_names=[],
        parameters=dict(getattr(getattr(sim, "model", None), "parameters", {}) or {}),
        measure=",".join(list(sim.constraint_names) + [f"Δ{s}" for s in sim.output_names]),
        observer=None, extra={"strategy": "predictive", "horizon": horizon, "moves": moves,
                              "rate": rate, "max_step": max_step, "amplitude": amplitude},
        identification=None, periods_identify=periods_identify, periods_flown=k,
    )
    res.periods_jacobian = periods_identify
    return res


