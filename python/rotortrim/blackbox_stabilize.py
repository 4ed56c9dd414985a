"""Stabilization of a black box: the paper's stabilization (Z = Δx, no trim constraints) on a
:class:`~rotortrim.simulator.Simulator` whose state is hidden.

Once per period the simulator reports its outputs y (and any constraint averages g); the library
sees only the measured increments w_k = [Δg_k; Δy_k]. The loop

1. excites the controls (a random-sign sequence of ``amplitude``) and identifies the incremental
   model s_{k+1} = A s_k + B ΔΘ_k, w_k = C s_k + D ΔΘ_k by OKID + ERA
   (:func:`rotortrim.identify.realize`), or by pulses from one saved state
   (:func:`rotortrim.identify.identify_pulses`). OKID's observer order p is *grown* on the same
   record until the realization predicts the held-out periods (relative one-step error below
   ``prediction_tol``): too small a p cannot represent the system, its least squares absorbs
   the missing dynamics into a large residual, and the order chosen from that residual misses
   modes (on ground resonance, p = 3 misses the unstable one);
2. designs G = dlqr(A, B, Q, R) with Q = Σ_{j<r} (C A^j)ᵀ W (C A^j) — the measured increments
   of the next r periods weighted by W = diag(1/s_w²), r the order — and R = diag(1/s_u²):
   unit weights on the scaled outputs and controls, as the full-state stabilization weighs
   scaled states (the realization's coordinates have no physical scale of their own);
3. estimates ŝ with the current estimator (gain L from the dual Riccati equation, unit weights on
   the realization's balanced coordinates and a measurement weight ``observer_noise`` times the
   output each coordinate produces, diag(C Cᵀ), floored at 10⁻⁶ of its largest) and feeds
   ΔΘ = −G ŝ back once per period;
4. stops when max|Δy| (and max|Δg|) are below ``tol`` and the estimator predicts the next
   increment below ``tol`` too; re-identifies around the current controls when the one-step
   innovation stays above half the measured increment (the realization no longer describes the
   loop).

As with the full-state stabilization, the loop settles on a periodic solution of the controlled
system (Δx = 0) at whatever constant control it reaches; constraints, if the simulator has any,
are measured but not held (that is :func:`rotortrim.trim`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ._validate import positive_float, positive_int, vector
from .errors import InputError, RiccatiError, SimulationDiverged, StabilizationFailed, noting
from .identify import Identification, identify_pulses, realize, required_samples
from .results import jsonable
from .riccati import dlqr, observer_gain
from .simulator import advance, can_save, check_simulator

Progress = Callable[[int, int, float], None]

#: The loop gives up when, after its last re-identification, the measured increments have grown
#: this many times over their level when it was designed.
GROWTH_LIMIT = 1e4


@dataclass
class BlackBoxStabilizeResult:
    """What :func:`stabilize_black_box` did.

    ``outputs[k]`` (p,) are the outputs at the end of flown period k+1 and ``periodicity[k]`` the
    largest measured increment max|[Δg; Δy]| there; ``control_history[k]`` the controls held in
    it. ``periods_identify`` periods went to identification experiments (saved-state pulses
    included), ``periods`` to the loop.
    """

    model: str
    converged: bool
    periods: int
    periodicity: np.ndarray  # (k,)
    control_history: np.ndarray  # (k, m)
    outputs: np.ndarray  # (k, p)
    control_names: list[str]
    output_names: list[str]
    tol: float
    identification: Identification
    periods_identify: int
    A: np.ndarray  # the realization's A and B the design used last
    B: np.ndarray
    G: np.ndarray
    L: np.ndarray
    spectral_radius_closed: float
    spectral_radius_observer: float
    reidentifications: int = 0
    seconds: float = 0.0
    interval: float | None = None
    extra: dict = field(default_factory=dict)
    first_identification: Identification | None = None  # the initial one (re-identified later)

    @property
    def controls(self) -> np.ndarray:
        """The controls held at the end."""
        return self.control_history[-1] if len(self.control_history) else np.zeros(0)

    @property
    def periods_flown(self) -> int:
        return self.periods

    @property
    def periods_simulated(self) -> int:
        """Every period simulated: identification and loop."""
        return self.periods_identify + self.periods

    def periods_to(self, tol: float) -> int | None:
        """The first flown period whose measured increments are all below ``tol``."""
        below = np.flatnonzero(self.periodicity < tol)
        return int(below[0]) + 1 if below.size else None

    def to_dict(self) -> dict:
        return jsonable({
            "model": self.model, "method": "black-box stabilization",
            "converged": self.converged, "periods": self.periods,
            "periods_identify": self.periods_identify, "tol": self.tol,
            "controls": dict(zip(self.control_names, self.controls)),
            "periodicity": self.periodicity, "control_history": self.control_history,
            "outputs": self.outputs, "output_names": self.output_names,
            "spectral_radius_closed": self.spectral_radius_closed,
            "spectral_radius_observer": self.spectral_radius_observer,
            "reidentifications": self.reidentifications, "seconds": self.seconds,
            "identification": self.identification.to_dict(), "extra": self.extra,
            "first_identification": (None if self.first_identification is None
                                     else self.first_identification.to_dict()),
        })

    def to_json(self, path=None, **kw) -> str:
        import json

        text = json.dumps(self.to_dict(), indent=kw.pop("indent", 2), **kw)
        if path is not None:
            with open(path, "w", encoding="utf-8") as f:
                f.write(text + "\n")
        return text


def _scales(sim, value, attr: str, names: list[str], what: str) -> np.ndarray:
    """Reference magnitudes: the argument, else the simulator's ``attr``, else 1."""
    if value is None:
        value = getattr(sim, attr, None)
    if value is None:
        return np.ones(len(names))
    s = np.broadcast_to(np.asarray(value, dtype=float), (len(names),)).copy()
    if not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise InputError(f"{what} must be finite and positive; found {value!r}")
    return s


def same_modes(a: np.ndarray, b: np.ndarray, rtol: float = 1e-3) -> bool:
    """Whether two sets of multipliers agree on the least stable mode: each multiplier within 1 %
    of the largest modulus of either set has one in the other within ``rtol`` × max(1, |Λ|).
    (Weaker modes are not compared: a larger observer order adds spurious, well-damped ones.)"""
    def dominant(z):
        return z[np.abs(z) >= 0.99 * np.max(np.abs(z), initial=0.0)]

    def covered(x, y):
        return all(y.size and np.min(np.abs(y - v)) <= rtol * max(1.0, abs(v)) for v in x)

    return bool(a.size and b.size and covered(dominant(a), b) and covered(dominant(b), a))


def identify_growing(sim, controls0, *, amplitude: float, observer_order: int | None = None,
                     max_observer_order: int = 16, prediction_tol: float = 1e-2,
                     held_out: int = 2, order: int | None = None,
                     seed: int = 0) -> Identification:
    """OKID + ERA on one excitation record, its observer order p grown (p → p + ⌊p/2⌋) until
    the realization predicts the ``held_out`` last periods to ``prediction_tol`` (relative), or
    its least stable multiplier agrees with the previous p's (:func:`same_modes`: the
    realization has stopped changing where it matters), or p reaches ``max_observer_order``; the
    last realization is kept.

    Either test alone can be fooled: a disturbance-driven free response that the estimator has
    not caught up with spoils the held-out prediction of a right realization (ground resonance at
    Ω = 50 rad/s, stable: ~100 % error at every p, the modes right from p = 13), and too small
    a p fits the record exactly with the wrong modes (p = 6 there: least-squares residual 1e-13,
    |Λ| 0.941 against 0.914).

    The record is extended as p grows (1.25 × the samples OKID needs for p, plus the held-out
    ones), so earlier periods are reused: the cost is that of the largest p tried, plus the
    baseline period. ``Identification.extra``-like facts go to the caller's log: the orders
    tried are in ``observer_order`` (the last) and ``periods``.
    """
    m, c, p_out = len(sim.control_names), len(sim.constraint_names), len(sim.output_names)
    q = c + p_out
    if q == 0:
        raise InputError("identification needs measured quantities: the simulator has no "
                         "constraints and no outputs")
    targets = np.asarray(sim.targets, dtype=float).reshape(-1)
    rng = np.random.default_rng(seed)
    p = observer_order or max(2, -(-6 // q))
    thetas, meas = [], []

    def fly(th):
        k = len(thetas)
        with noting(f"in period {k} of the identification experiment (controls {th})"):
            g, y = advance(sim, th, k)
        thetas.append(th)
        meas.append(np.concatenate([g - targets, y]))

    fly(controls0.copy())
    previous = None
    while True:
        n_fit = -(-5 * required_samples(m, q, p) // 4)
        while len(thetas) < n_fit + held_out + 1:
            fly(controls0 + amplitude * np.where(rng.random(m) < 0.5, -1.0, 1.0))
        u = np.diff(np.array(thetas), axis=0)
        w = np.diff(np.array(meas), axis=0)
        ident = realize(u, w, n_fit, p, order=order)
        settled = previous is not None and same_modes(previous.multipliers, ident.multipliers)
        if ident.prediction_error <= prediction_tol or settled or p >= max_observer_order:
            break
        previous = ident
        p = min(max_observer_order, p + max(1, p // 2))
    ident.periods = len(thetas)
    ident.amplitude = amplitude
    ident.measured_names = [f"Δ{s}" for s in list(sim.constraint_names) + list(sim.output_names)]
    ident.control_names = list(sim.control_names)
    ident.n_constraints = c
    ident.controls = np.array(thetas[-1], dtype=float)
    ident.last_error = meas[-1][:c].copy()
    ident.last_output = meas[-1][c:].copy()
    return ident


def design(ident: Identification, sw: np.ndarray, su: np.ndarray, observer_noise: float):
    """(G, L, ρ(A − BG), ρ(A − LCA)) on a realization (see the module docstring)."""
    A, B, C = ident.A, ident.B, ident.C
    r = A.shape[0]
    W = np.diag(1.0 / sw**2)
    Q, CA = np.zeros((r, r)), C.copy()
    for _ in range(r):
        Q += CA.T @ W @ CA
        CA = CA @ A
    lqr = dlqr(A, B, Q, np.diag(1.0 / su**2))
    seen = np.diag(C @ C.T)
    Ro = observer_noise * np.diag(np.maximum(seen, 1e-6 * np.max(seen, initial=0.0)))
    ob = observer_gain(A, C, np.eye(r), Ro)
    return (lqr.G, ob.L, float(np.max(np.abs(lqr.closed_loop_eigenvalues))),
            float(np.max(np.abs(ob.error_eigenvalues))))


def stabilize_black_box(sim, controls0=None, *, periods: int = 300, tol: float = 1e-8,
                        identification: str = "okid", amplitude: float | None = None,
                        observer_order: int | None = None, max_observer_order: int = 16,
                        prediction_tol: float = 1e-2, hankel: int = 6, order: int | None = None,
                        output_scale=None, control_scale=None, observer_noise: float = 1e-6,
                        reidentify: bool = True, reidentify_threshold: float = 0.5,
                        reidentify_window: int = 5, max_reidentifications: int = 3,
                        seed: int = 0, progress: Progress | None = None
                        ) -> BlackBoxStabilizeResult:
    """Stabilize a :class:`~rotortrim.simulator.Simulator` from its outputs alone.

    Parameters
    ----------
    sim : Simulator
        With p ≥ 1 outputs (or constraints) that see the modes to stabilize.
    controls0 : array (m,), optional
        The controls held at the start (default 0), in the simulator's units.
    periods : int
        Bound on the flown periods after the identification (default 300).
    tol : float
        Tolerance on the measured increments max|Δy| (outputs' units), default 1e-8.
    identification : {"okid", "pulses"}
        "okid" (default): one excitation record, observer order grown (see
        :func:`identify_growing`). "pulses": m + 1 runs of 2·``hankel`` + 1 periods from one
        saved state (needs ``save``/``restore``; the simulator's own timeline advances one
        period while the experiments run).
    amplitude : float, optional
        The excitation, in the controls' units; default 1e-5 × the control scale.
    observer_order, max_observer_order, prediction_tol
        OKID's initial observer order (default max(2, ⌈6/q⌉)), its bound (16) and the held-out
        prediction error at which growing it stops (1e-2).
    hankel : int
        Hankel blocks of the pulse identification (default 6).
    output_scale, control_scale : float or array, optional
        Reference magnitudes s_y (outputs; constraints, if any, first) and s_u: the design's unit
        weights are on w/s_w and ΔΘ/s_u. Default: the simulator's ``output_scales`` /
        ``control_scales`` attributes (``Simulator.from_model`` sets them from the model's
        ``state_scales``/``control_scales``), else 1.
    observer_noise : float
        The observer's measurement weight relative to the output of each realization coordinate
        (default 1e-6: a fast estimator, as the identified model is exact to first order).

    Returns
    -------
    BlackBoxStabilizeResult

    Raises
    ------
    InputError
        No outputs and no constraints; ``identification="pulses"`` without save/restore.
    RiccatiError
        The identified realization cannot be stabilized by the controls (their effect on the
        unstable modes is not seen in the outputs) — the message gives the multipliers.
    SimulationDiverged
        The simulation blew up; ``.result`` holds the history.
    """
    t0 = time.perf_counter()
    check_simulator(sim)
    m, c, p_out = len(sim.control_names), len(sim.constraint_names), len(sim.output_names)
    if c + p_out == 0:
        raise InputError("stabilization from outputs needs measured quantities: the simulator "
                         "has no outputs and no constraints")
    if identification not in ("okid", "pulses"):
        raise InputError(f"identification must be 'okid' or 'pulses', not {identification!r}")
    if identification == "pulses" and not can_save(sim):
        raise InputError("identification='pulses' needs a simulator with save() and restore()")
    periods = positive_int(periods, "periods")
    tol = positive_float(tol, "tol")
    observer_noise = positive_float(observer_noise, "observer_noise")
    theta = np.zeros(m) if controls0 is None else vector(controls0, m, "controls0")
    su = _scales(sim, control_scale, "control_scales", list(sim.control_names), "control_scale")
    names = list(sim.constraint_names) + list(sim.output_names)
    sw = _scales(sim, output_scale, "output_scales", names, "output_scale")
    amplitude = 1e-5 * float(np.min(su)) if amplitude is None else positive_float(
        amplitude, "amplitude")
    targets = np.asarray(sim.targets, dtype=float).reshape(-1)

    def identify_here(th, last, k_seed):
        if identification == "pulses":
            return identify_pulses(sim, controls0=th, amplitude=amplitude, hankel=hankel,
                                   order=order, baseline=last is None, last=last)
        return identify_growing(sim, th, amplitude=amplitude, observer_order=observer_order,
                                max_observer_order=max_observer_order,
                                prediction_tol=prediction_tol, order=order, seed=k_seed)

    def designed(ident, k):
        try:
            G, L, rho_c, rho_o = design(ident, sw, su, observer_noise)
        except RiccatiError as exc:
            raise RiccatiError(
                f"the realization identified at period {k} cannot be stabilized by the controls: "
                f"multipliers |Λ| = {np.round(np.abs(ident.multipliers), 6).tolist()}; {exc}"
            ) from exc
        log.append({"period": k, "order": ident.order, "observer_order": ident.observer_order,
                    "prediction_error": ident.prediction_error, "closed_loop_spectral_radius":
                    rho_c, "observer_spectral_radius": rho_o, "multipliers": ident.multipliers})
        return G, L, rho_c, rho_o

    log: list[dict] = []
    first = ident = identify_here(theta, None, seed)
    periods_identify = ident.periods
    G, L, rho_c, rho_o = designed(ident, 0)
    theta = ident.controls.copy()
    last = np.concatenate([ident.last_error, ident.last_output])
    sbar = ident.state_prediction.copy()
    hist, outs, per, ratios = [], [], [], []
    diagnosis: dict = {}
    level_at_design = None
    redone, designed_at, converged, k = 0, 0, False, 0

    def result() -> BlackBoxStabilizeResult:
        return BlackBoxStabilizeResult(
            model=getattr(getattr(sim, "model", None), "name", None) or type(sim).__name__,
            converged=converged, periods=len(per), periodicity=np.array(per),
            control_history=np.array(hist).reshape(len(hist), m),
            outputs=np.array(outs).reshape(len(outs), p_out), control_names=list(
                sim.control_names), output_names=list(sim.output_names), tol=tol,
            identification=ident, periods_identify=periods_identify, A=ident.A, B=ident.B,
            G=G, L=L, spectral_radius_closed=rho_c, spectral_radius_observer=rho_o,
            reidentifications=redone, seconds=time.perf_counter() - t0,
            interval=float(sim.period), extra={"designs": log, "innovation_ratio":
                                               np.array(ratios), **diagnosis},
            first_identification=first)

    for k in range(1, periods + 1):
        du = -G @ sbar
        theta = theta + du
        try:
            with noting(f"in flown period {k} of the black-box stabilization (controls {theta})"):
                g, y = advance(sim, theta, k)
        except SimulationDiverged as exc:
            exc.result = result()
            raise
        now = np.concatenate([g - targets, y])
        w = now - last
        last = now
        nu = w - ident.C @ sbar - ident.D @ du
        sbar = ident.A @ (sbar + L @ nu) + ident.B @ du
        wn = float(np.linalg.norm(w / sw))
        ratios.append(float(np.linalg.norm(nu / sw)) / wn if wn > 0 else 0.0)
        per.append(float(np.max(np.abs(w))))
        hist.append(theta.copy())
        outs.append(y.copy())
        if progress is not None:
            progress(k, periods, per[-1])
        if per[-1] < tol and float(np.max(np.abs(ident.C @ sbar))) < tol:
            converged = True
            break
        if level_at_design is None:
            level_at_design = per[-1]
        if redone >= max_reidentifications and per[-1] > GROWTH_LIMIT * level_at_design:
            break  # growing past every redesign: see below
        W = reidentify_window
        if (reidentify and redone < max_reidentifications and len(ratios) - designed_at >= W
                and min(ratios[-W:]) > reidentify_threshold and per[-1] > 100 * tol):
            ident = identify_here(theta, last, seed + 1 + redone)
            periods_identify += ident.periods
            redone += 1
            G, L, rho_c, rho_o = designed(ident, k)
            theta = ident.controls.copy()
            last = np.concatenate([ident.last_error, ident.last_output])
            sbar = ident.state_prediction.copy()
            designed_at = len(ratios)
            level_at_design = None
    if not converged and len(per) > 10 and per[-1] > 10 * min(per):
        rate = float((per[-1] / per[-11]) ** 0.1)
        diagnosis = {"growth_per_period": rate}
        raise StabilizationFailed(
            f"the outputs of {type(sim).__name__} keep growing ({rate:.4g} per period over the "
            f"last 10 of {len(per)} flown periods, max|Δw| {per[-1]:.3e}) after "
            f"{redone} re-identification(s): a growing mode that the controls do not reach, or "
            "that the realization misses (multipliers |Λ| identified: "
            f"{np.round(np.abs(ident.multipliers), 6).tolist()})", result())
    return result()


__all__ = ["BlackBoxStabilizeResult", "identify_growing", "stabilize_black_box"]
