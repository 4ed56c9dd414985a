"""The discrete auto-pilot: trim a periodic system by feeding back, once per period, the errors
in periodicity and trim (the paper's Eqs. (4)–(19))."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ._validate import positive_float, positive_int, vector
from .blackbox import trim_black_box
from .design import Design
from .errors import InputError, SimulationDiverged, TrimNotConverged, noting
from .floquet import floquet as floquet_analysis
from .jacobian import check_difference, jacobian_full
from .model import as_model
from .observer import check_observer, measurement_matrix
from .period_map import check_steps, period_map
from .results import TrimResult
from .shooting import newton_trim

Progress = Callable[[int, int, float], None]

#: The auto-pilot's strategies (see :func:`trim`).
STRATEGIES = ("paper", "scheduled", "secant")

#: The trust region of the "scheduled" and "secant" strategies: max|ΔΘ| per period.
DEFAULT_MAX_STEP = 0.1

#: The prescribed rate (controller and observer) of the "scheduled" and "secant" strategies:
#: at least 10 % per period; measured on the paper's unstable case 3 and the robustness map
#: (docs/autopilot.md).
DEFAULT_RATE = 0.9


def trim(model, *, measure=None, controls0=None, x0=None, Q=None, R=None, max_periods=100,
         tol=1e-6, observer="current", method="autopilot", steps_per_period=None,
         samples_per_period=1, floquet=True, raise_on_failure=False, observer_start="jacobian",
         relinearize: int | None = None, difference: str = "auto", strategy: str = "paper",
         rate="auto", observer_rate="auto", max_step="auto", black_box: dict | None = None,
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
    model : Model, str or Simulator
        A :class:`~rotortrim.simulator.Simulator` (a simulation whose states are hidden) is
        trimmed from its trim errors and outputs by :func:`rotortrim.blackbox.trim_black_box`
        (identification, then the same loop on the realization); the options that need states
        do not apply to it; ``black_box`` passes options to it (e.g.
        ``{"method": "predictive"}`` for an unstable rotor started off its orbit).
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
        controls every ``relinearize`` periods (gain scheduling; each costs one Jacobian:
        one period with the exact derivative, 2(n+m)+1 with central differences). Default
        None: one design at the initial guess, as in the paper.
    strategy : {"paper", "scheduled", "secant"}
        How the auto-pilot's gains follow the orbit. "paper" (default): one design at the
        initial guess, as in the paper (``relinearize=N`` re-designs every N periods).
        "scheduled": every period is flown with the exact derivative of the RK4 map riding
        along, so each period brings the Jacobian at the point just flown at no extra simulated
        period, and G (and L) are re-designed every period (a design costs less than a period);
        a model without the exact derivative falls back to "secant". "secant": Broyden
        (rank-one) updates of the Jacobian from the observed steps, and a finite-difference
        re-linearization (counted in ``periods_jacobian``) when the secant model's prediction of
        the period's change of F errs by more than :data:`SECANT_THRESHOLD` of it.
    rate, observer_rate : float in (0, 1], or "auto"
        Prescribed rates of the controller and of the observer: the DARE is solved for
        (A/α, B/α), which puts every eigenvalue of A − BG inside |z| < α (likewise A − LCA
        inside |z| < observer_rate); see :mod:`rotortrim.design`. "auto" (default): 1 for
        "paper" (the paper's unit-weight design, unchanged), :data:`DEFAULT_RATE` for the
        strategies whose gains follow the orbit.
    max_step : float, None or "auto"
        The trust region: each period's control change is scaled down to max|ΔΘ| ≤ max_step
        (in the controls' units: radians for pitch); a radius that shrinks when the error
        grows was tried and measured worse on the robustness map (docs/autopilot.md). "auto"
        (default): none for "paper" (the paper's loop), 0.1 for "scheduled" and "secant".
        Those two strategies also re-design from a fresh Jacobian when the error has grown
        for :data:`GROWTH_PERIODS` periods in a row.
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
        With the cost counted separately: ``periods_flown`` (the loop's periods),
        ``periods_jacobian`` (the further periods its Jacobians simulated), ``designs`` (gain
        designs), ``seconds`` (wall time), and ``periods_floquet`` (the Floquet analysis').
    """
    started = time.perf_counter()
    if hasattr(model, "advance"):  # a Simulator: its states are hidden, identify from outputs
        return trim_black_box(model, controls0=controls0, tol=tol, max_periods=max_periods,
                              Q=Q, R=R, raise_on_failure=raise_on_failure, progress=progress,
                              **(black_box or {}))
    model = as_model(model)
    n, m, c = model.n_states, model.n_controls, model.n_constraints
    if c == 0:
        raise InputError(f"model '{model.name}' has no trim constraints: use rotortrim.stabilize")
    max_periods = positive_int(max_periods, "max_periods")
    tol = positive_float(tol, "tol")
    theta = np.zeros(m) if controls0 is None else vector(controls0, m, "controls0")
    x = np.zeros(n) if x0 is None else vector(x0, n, "x0")
    sampling = dict(steps_per_period=steps_per_period, samples_per_period=samples_per_period)
    check_steps(model, steps_per_period, theta)
    jac = dict(sampling, difference=check_difference(difference))  # every Jacobian of the trim
    check_observer(observer)
    if method == "newton":
        res = newton_trim(model, x, theta, tol=tol, max_iter=max_periods, progress=progress,
                          **jac)
    elif method == "autopilot":
        if observer_start not in ("jacobian", "zero"):
            raise InputError(f"observer_start must be 'jacobian' or 'zero', not {observer_start!r}")
        if relinearize is not None:
            relinearize = positive_int(relinearize, "relinearize")
        if strategy not in STRATEGIES:
            raise InputError(f"strategy must be one of {', '.join(STRATEGIES)}, not {strategy!r}")
        used = "secant" if strategy == "scheduled" and not model.has_exact_jacobian else strategy
        if isinstance(max_step, str) and max_step == "auto":
            max_step = None if used == "paper" else DEFAULT_MAX_STEP
        elif max_step is not None:
            max_step = positive_float(max_step, "max_step")
        auto = 1.0 if used == "paper" else DEFAULT_RATE
        rate = auto if isinstance(rate, str) and rate == "auto" else rate
        observer_rate = auto if isinstance(observer_rate, str) and observer_rate == "auto" \
            else observer_rate
        res = _autopilot(model, x, theta, measure, Q, R, max_periods, tol, observer, sampling,
                         jac, progress, observer_start, relinearize, used, rate, observer_rate,
                         max_step)
        res.extra["strategy_asked"] = strategy
    else:
        raise InputError(f"method must be 'autopilot' or 'newton', not {method!r}")
    res.seconds = time.perf_counter() - started
    res.quantities = model.quantities()
    res.interval = model.period / samples_per_period
    if floquet and res.converged:
        with noting(f"while computing the Floquet multipliers of the trim of '{model.name}'"):
            res.floquet = floquet_analysis(model, controls=res.controls, x0=res.x0,
                                           find_orbit=False, **jac)
        res.periods_floquet = res.floquet.periods
    if raise_on_failure and not res.converged:
        raise TrimNotConverged(
            f"trim of '{model.name}' did not converge to {tol:g} in {res.iterations} "
            f"{'periods' if method == 'autopilot' else 'iterations'} (final error "
            f"{res.error_level[-1]:.3e})", res)
    return res


class _Flight:
    """How a strategy flies one period and keeps its Jacobian current.

    ``paper``: one design at the initial guess (``relinearize=N`` re-designs every N periods
    from a new Jacobian). ``scheduled``: each period is flown with the exact derivative of the
    RK4 map riding along, so every flown period brings the Jacobian at the point just flown at no
    extra simulated period, and G (and L) are re-designed every period (a design costs less than a
    period). ``secant``: Broyden's rank-one update of J from the observed steps
    s = [x_k − x_{k−1}; Θ_k − Θ_{k−1}] and y = F_k − F_{k−1}; when its prediction error
    ‖y − J s‖/‖y‖ passes :data:`SECANT_THRESHOLD`, a finite-difference Jacobian at the current
    point replaces it (each counted)."""

    def __init__(self, model, strategy, jac, sampling):
        self.model, self.strategy, self.jac, self.sampling = model, strategy, jac, sampling
        self.periods_jacobian = 0
        self.relinearizations = 0
        self.rescues = 0
        self.J = None
        self._F = None  # Ẑ of the last period learnt
        self._last = None  # (Ẑ_{k−1}, the step [Δx; ΔΘ] after it), for the secant update

    def first(self, x, theta):
        """The initial Jacobian; its base run is period 1."""
        jr = jacobian_full(self.model, x, theta, **self.jac, period=1)
        self.periods_jacobian += jr.periods - 1
        self.J = jr.J
        return jr.x_end, jr.g

    def fly(self, k, x, theta):
        """Period k from (x, Θ): (x(τ), g, whether J changed)."""
        if self.strategy == "scheduled":
            jr = jacobian_full(self.model, x, theta, **dict(self.jac, difference="exact"),
                               period=k)
            self.J = jr.J
            return jr.x_end, jr.g, True
        x_next, g = period_map(self.model, x, theta, **self.sampling, period=k)
        return x_next, g, False

    def learn(self, F, x, theta) -> bool:
        """After a period: Broyden's update of J (secant) from F = Ẑ_k, the period's (estimated)
        Z = [Δx; e], and the step that led to it, [Ẑ_{k−1}[:n]; ΔΘ_{k−1}] (x_k − x_{k−1} is the
        previous period's Δx). Only what the loop measures or estimates is used, so that an
        observer's run learns from its estimates. True if J changed."""
        changed = False
        if self.strategy == "secant" and self._last is not None:
            F_prev, step = self._last
            y = F - F_prev
            ss = float(step @ step)
            if ss > 0:
                r = y - self.J @ step
                if np.linalg.norm(r) > SECANT_THRESHOLD * max(np.linalg.norm(y), 1e-300):
                    self.relinearize_at(x, theta)
                else:
                    self.J = self.J + np.outer(r, step) / ss
                changed = True
        self._F = F
        return changed

    def stepped(self, dtheta) -> None:
        """Record the control change applied after the period whose Ẑ was last learnt."""
        if self.strategy == "secant":
            self._last = (self._F, np.concatenate([self._F[: self.model.n_states], dtheta]))

    def relinearize_at(self, x, theta):
        with noting(f"while re-linearizing '{self.model.name}'"):
            jr = jacobian_full(self.model, x, theta, **self.jac)
        self.periods_jacobian += jr.periods
        self.relinearizations += 1
        self.J = jr.J

    def rescue(self, x, theta):
        """The error grew for :data:`GROWTH_PERIODS` periods: a fresh Jacobian and design."""
        self.rescues += 1
        if self.strategy != "scheduled":
            self.relinearize_at(x, theta)


#: The secant strategy re-linearizes by finite differences when Broyden's model mispredicts the
#: observed change of F by more than this fraction of it.
SECANT_THRESHOLD = 0.5

#: A growing error (each period's above the one before, this many in a row, beyond the first
#: few periods) triggers a re-design from a fresh Jacobian before the simulation blows up.
GROWTH_PERIODS = 3


def _autopilot(model, x, theta, measure, Q, R, max_periods, tol, observer_kind, sampling, jac,
               progress, observer_start="jacobian", relinearize=None, strategy="paper",
               rate=1.0, observer_rate=1.0, max_step=None):
    n, m = model.n_states, model.n_controls
    d = model.targets
    C, measure_name = measurement_matrix(measure, model.z_names, n)
    design = Design(n, Q=Q, R=R, C=C, observer=observer_kind, rate=rate,
                    observer_rate=observer_rate, names=model.z_names)
    flight = _Flight(model, strategy, jac, sampling)
    with noting(f"while computing the Jacobian of '{model.name}' at the initial guess (period 1 "
                f"of the trim)"):
        x_next, g = flight.first(x, theta)
    design.update(flight.J)
    est = design.estimator
    errors, periodicity, history, steps_clipped = [], [], [], 0
    dtheta = np.zeros(m)
    converged = False
    k = grew = 0
    for k in range(1, max_periods + 1):
        changed = False
        if k > 1:
            try:
                with noting(f"in period {k} of the trim of '{model.name}' (controls {theta})"):
                    x_next, g, changed = flight.fly(k, x, theta)
            except SimulationDiverged as exc:
                # keep what was computed: the history up to the period that diverged
                exc.result = _result(model, converged, k - 1, history, x, errors, periodicity,
                                     tol, measure_name, design, observer_kind, flight)
                exc.result.extra["diverged_in_period"] = k
                exc.result.quantities = model.quantities()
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
        if flight.learn(zhat, x, theta) or changed:
            design.update(flight.J)  # from the Jacobian of the period just flown
        dtheta = -design.G @ zhat
        if max_step is not None and np.max(np.abs(dtheta)) > max_step:
            dtheta *= max_step / np.max(np.abs(dtheta))  # the trust region: |ΔΘ|∞ ≤ max_step
            steps_clipped += 1
        flight.stepped(dtheta)
        theta = theta + dtheta
        x = x_next
        grew = grew + 1 if k > 3 and level > _level(errors[-2], periodicity[-2]) else 0
        if grew >= GROWTH_PERIODS and strategy != "paper":
            grew = 0
            flight.rescue(x, theta)  # at the point the next period starts from
            design.update(flight.J)
        elif strategy == "paper" and relinearize and k % relinearize == 0:
            flight.relinearize_at(x, theta)
            design.update(flight.J)
    res = _result(model, converged, k, history, x, errors, periodicity, tol, measure_name,
                  design, observer_kind, flight)
    res.extra["steps_clipped"] = steps_clipped
    return res


def _level(e, periodicity) -> float:
    return max(float(np.max(np.abs(e))), periodicity)


def _result(model, converged, k, history, x, errors, periodicity, tol, measure_name, design,
            observer_kind, flight) -> TrimResult:
    est = design.estimator
    extra = design.summary()
    extra["relinearizations"] = flight.relinearizations
    extra["strategy"] = flight.strategy
    extra["rescues"] = flight.rescues
    return TrimResult(
        model=model.name, method="autopilot", converged=converged, iterations=k,
        controls=history[-1] if history else np.zeros(model.n_controls), x0=x,
        trim_errors=np.array(errors), periodicity=np.array(periodicity),
        control_history=np.array(history), tol=tol, control_names=model.control_names,
        constraint_names=model.constraint_names, state_names=model.state_names,
        parameters=model.parameters, measure=measure_name,
        observer=None if est is None else observer_kind, A=design.A, B=design.B, G=design.G,
        L=design.L, periods_flown=k, periods_jacobian=flight.periods_jacobian,
        designs=design.designs, extra=extra,
    )
