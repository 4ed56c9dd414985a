"""Identification of a simulator's once-per-period linear model from its outputs (OKID + ERA).

The simulator is sampled once per period with the controls Θ_k held over period k. Near a
periodic orbit its sampled dynamics are, to first order,

    x_{k+1} = Φ x_k + Γ Θ_k + f,    g_k = H x_k + K Θ_k + h,    y_k = S x_{k+1} (+ terms in Θ_k),

with x_k the hidden state at the start of period k, Φ the monodromy matrix, g_k the constraint
averages over period k and y_k the outputs at its end. The constants f and h (the unknown
equilibrium) cancel from the increments: with u_k = ΔΘ_k = Θ_k − Θ_{k−1}, s_k = Δx_k and the
measured increments w_k = [Δe_k; Δy_k] (e = g − d),

    s_{k+1} = Φ s_k + Γ u_k,    w_k = C s_k + D u_k.

OKID and ERA (in the Rust core, :mod:`rotor_core::identify`) realize this map from u to w from
one bounded excitation: A is similar to Φ restricted to the modes that both the controls reach
and the measurements see, so eig(A) are those modes' Floquet multipliers.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _core
from ._validate import positive_float, positive_int, vector
from .errors import InputError, noting
from .experiments import (
    Run,
    StepResponses,
    check_executor,
    fly_runs,
    measure_periods,
    step_responses,
)
from .results import jsonable
from .riccati import observer_gain
from .simulator import Simulator, advance, can_save, check_simulator


@dataclass
class Identification:
    """The realization identified by :func:`identify` (or re-identified by the black-box loop).

    ``A`` (r × r), ``B`` (r × m), ``C`` (q × r), ``D`` (q × m): s_{k+1} = A s_k + B ΔΘ_k,
    [Δe_k; Δy_k] = C s_k + D ΔΘ_k, with q = c + p measured quantities (the trim errors first,
    then the outputs), in the simulator's units (controls in rad for the blade models).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    order: int
    singular_values: np.ndarray
    multipliers: np.ndarray  # eig(A), largest modulus first
    prediction_error: float  # relative one-step prediction error on the held-out periods
    fit_residual: float  # relative residual of the OKID least squares
    periods: int  # simulated periods spent (baseline + excitation + held-out)
    observer_order: int
    amplitude: float
    measured_names: list[str]
    control_names: list[str]
    n_constraints: int
    u: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))  # (l, m) ΔΘ
    w: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))  # (l, q)
    # where the simulator was left: the last controls, trim errors and outputs, and the
    # estimator's prediction of the next hidden increment s̄ (for the loop that continues)
    controls: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    last_error: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    last_output: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    state_prediction: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    L: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))

    @property
    def markov(self) -> list[np.ndarray]:
        """Markov parameters D, CB, CAB, … of the realization (first 2r + 2)."""
        out, ab = [self.D], self.B
        for _ in range(2 * self.order + 1):
            out.append(self.C @ ab)
            ab = self.A @ ab
        return out

    def to_dict(self) -> dict:
        return jsonable({
            "A": self.A, "B": self.B, "C": self.C, "D": self.D, "order": self.order,
            "singular_values": self.singular_values, "multipliers": self.multipliers,
            "prediction_error": self.prediction_error, "fit_residual": self.fit_residual,
            "periods": self.periods, "observer_order": self.observer_order,
            "amplitude": self.amplitude, "measured_names": self.measured_names,
            "control_names": self.control_names,
        })


def default_observer_order(m: int, q: int) -> int:
    """p = max(2, ⌈6 / q⌉): with q measured quantities, p·q ≥ 6 lets OKID see up to six modes'
    worth of states (and more when the measurements are rich); pass ``observer_order`` for more."""
    return max(2, -(-6 // max(q, 1)))


def required_samples(m: int, q: int, p: int) -> int:
    """The fewest samples OKID's least squares needs: p + m + p(m + q) (one per unknown)."""
    return p + m + p * (m + q)


def okid_era(u, w, observer_order: int, *, order=None, hankel_rows=None, hankel_cols=None,
             floor: float = 1e-10, noise_factor: float = 10.0):
    """OKID + ERA (the Rust core) on ΔΘ rows ``u`` (l × m) and measured-increment rows ``w``
    (l × q): returns (A, B, C, D, singular values, observer Markov parameters, fit residual).

    Without ``order``, the order is the number of Hankel singular values above
    max(floor, noise_factor · ε) · σ_1, ε the relative residual of the OKID least squares."""
    u = np.ascontiguousarray(u, dtype=float)
    w = np.ascontiguousarray(w, dtype=float)
    return _core.okid_era(u, w, int(observer_order), hankel_rows, hankel_cols, order,
                          float(floor), float(noise_factor))


def estimator_gain(A, C):
    """The observer gain L of the current estimator on the realization: eig(A − LCA) from the
    dual Riccati equation with unit weights (:func:`rotortrim.observer_gain`)."""
    return observer_gain(A, C).L


def run_estimator(A, B, C, D, L, u, w, s0=None):
    """The current estimator over the data: s̄_k = A ŝ_{k−1} + B u_{k−1}, ν_k = w_k − C s̄_k −
    D u_k, ŝ_k = s̄_k + L ν_k. Returns the innovations ν (l × q) and the prediction s̄_{l}."""
    r = A.shape[0]
    sbar = np.zeros(r) if s0 is None else np.array(s0, dtype=float)
    nu = np.zeros_like(w)
    for k in range(w.shape[0]):
        nu[k] = w[k] - C @ sbar - D @ u[k]
        shat = sbar + L @ nu[k]
        sbar = A @ shat + B @ u[k]
    return nu, sbar


def _excitation(rng, m: int, periods: int, signal: str) -> np.ndarray:
    if signal == "prbs":
        return np.where(rng.random((periods, m)) < 0.5, -1.0, 1.0)
    if signal == "uniform":
        return rng.uniform(-1.0, 1.0, (periods, m))
    raise InputError(f"signal must be 'prbs' or 'uniform', not {signal!r}")


def _sizes(sim):
    """(m, c, p, c + p) of a simulator; identification needs c + p ≥ 1 measured quantities."""
    m, c, p_out = len(sim.control_names), len(sim.constraint_names), len(sim.output_names)
    if c + p_out == 0:
        raise InputError("identification needs measured quantities: the simulator has no "
                         "constraints and no outputs")
    return m, c, p_out, c + p_out


def identify(sim, x0=None, controls0=None, *, periods: int | None = None,
             amplitude: float = 1e-5, order: int | None = None,
             observer_order: int | None = None, held_out: int = 2, seed: int = 0,
             signal: str = "prbs", floor: float = 1e-10,
             noise_factor: float = 10.0) -> Identification:
    """Identify the once-per-period incremental model of ``sim`` from a bounded excitation.

    Period 0 is flown at ``controls0``; in each of the following periods every control is set
    to ``controls0 ± amplitude`` (``signal="prbs"``: a random sign per control and period from
    ``seed``; ``"uniform"``: uniform in ±amplitude). The increments ΔΘ_k and [Δe_k; Δy_k] of
    all but the last ``held_out`` periods go to OKID + ERA; the held-out periods measure the
    one-step prediction error of the realization's current estimator.

    Parameters
    ----------
    sim : Simulator or Model
        A Model is wrapped by ``Simulator.from_model(sim, outputs=[], x0=x0)``.
    x0 : array, optional
        Initial state, for a Model only.
    controls0 : array (m,), optional
        The controls the excitation is centred on (rad for the blade models; default 0).
    periods : int, optional
        Excitation periods used for identification (after the baseline period, before the
        held-out ones). Default: 1.25 × the least-squares minimum p + m + p(m + q), rounded
        up (an exactly determined fit would take the nonlinearity for dynamics).
    amplitude : float
        Excitation half-amplitude, in the controls' units (default 1e-5 rad): large enough to
        rise far above the simulator's round-off and repeatability (the Hankel singular values
        of the response scale with it), small enough that the response stays linear (the
        nonlinear residual scales with its square). See docs/black_box.md.
    order : int, optional
        The realization's order. Default: the number of Hankel singular values above
        max(``floor``, ``noise_factor`` · ε) · σ_1, where ε is the relative residual of OKID's
        least squares (what no linear model explains: nonlinearity, noise); see
        docs/black_box.md.
    observer_order : int, optional
        OKID's observer order p (default :func:`default_observer_order`).
    held_out : int
        Periods kept out of the fit to measure the prediction error (default 2; 0 skips it).
    seed : int
        Seed of the excitation.

    Returns
    -------
    Identification
    """
    if not isinstance(sim, Simulator) and not hasattr(sim, "advance"):
        sim = Simulator.from_model(sim, outputs=[], x0=x0)
    elif x0 is not None:
        raise InputError("x0 can be given only with a Model; a Simulator starts wherever it is")
    check_simulator(sim)
    m, c, p_out, q = _sizes(sim)
    theta0 = np.zeros(m) if controls0 is None else vector(controls0, m, "controls0")
    amplitude = positive_float(amplitude, "amplitude")
    p = default_observer_order(m, q) if observer_order is None else positive_int(
        observer_order, "observer_order")
    need = required_samples(m, q, p)
    n_fit = -(-5 * need // 4) if periods is None else positive_int(periods, "periods")
    if n_fit < need:
        raise InputError(f"periods = {n_fit} are too few for observer order {p} with {m} controls "
                         f"and {q} measured quantities: at least {need} are needed")
    held_out = positive_int(held_out, "held_out", minimum=0)
    rng = np.random.default_rng(seed)
    signs = _excitation(rng, m, n_fit + held_out, signal)
    targets = np.asarray(sim.targets, dtype=float).reshape(-1)
    thetas = [theta0] + [theta0 + amplitude * s for s in signs]
    E, Y = [], []
    for k, th in enumerate(thetas):
        with noting(f"in period {k} of the identification experiment (controls {th})"):
            g, y = advance(sim, th, k)
        E.append(g - targets)
        Y.append(y)
    th_arr = np.array(thetas)
    meas = np.hstack([np.array(E).reshape(len(thetas), c), np.array(Y).reshape(len(thetas), p_out)])
    u_all = np.diff(th_arr, axis=0)
    w_all = np.diff(meas, axis=0)
    names = list(sim.constraint_names) + [f"Δ{s}" for s in sim.output_names]
    ident = realize(u_all, w_all, n_fit, p, order=order, floor=floor, noise_factor=noise_factor)
    ident.periods = len(thetas)
    ident.amplitude = amplitude
    ident.measured_names = names
    ident.control_names = list(sim.control_names)
    ident.n_constraints = c
    ident.controls = th_arr[-1].copy()
    ident.last_error = meas[-1, :c].copy()
    ident.last_output = meas[-1, c:].copy()
    return ident


def realize(u, w, n_fit: int, p: int, *, order=None, floor: float = 1e-10,
            noise_factor: float = 10.0, s0=None) -> Identification:
    """OKID + ERA on the first ``n_fit`` rows of (u, w); the rest are held out for the
    prediction error. The estimator is then run over all rows (from ``s0``, default 0)."""
    with noting("while identifying the realization (OKID + ERA)"):
        A, B, C, D, sv, _obs, fit = okid_era(u[:n_fit], w[:n_fit], p, order=order, floor=floor,
                                              noise_factor=noise_factor)
    L = estimator_gain(A, C)
    nu, sbar = run_estimator(A, B, C, D, L, u, w, s0)
    held = w[n_fit:]
    if held.shape[0]:
        scale = np.linalg.norm(held)
        pred = float(np.linalg.norm(nu[n_fit:]) / scale) if scale > 0 else 0.0
    else:
        pred = float("nan")
    mult = np.linalg.eigvals(A)
    mult = mult[np.lexsort((-mult.imag, -np.abs(mult)))]
    return Identification(
        A=A, B=B, C=C, D=D, order=A.shape[0], singular_values=np.asarray(sv),
        multipliers=mult, prediction_error=pred, fit_residual=float(fit), periods=0,
        observer_order=p, amplitude=0.0, measured_names=[], control_names=[], n_constraints=0,
        u=u, w=w, state_prediction=sbar, L=L,
    )


def era_markov(markov, alpha: int, beta: int, *, order=None, threshold: float = 1e-10):
    """ERA (the Rust core) on Markov parameters [D, CB, CAB, …] (each q × m): returns
    (A, B, C, D, Hankel singular values)."""
    return _core.era_markov([np.ascontiguousarray(y, dtype=float) for y in markov], int(alpha),
                            int(beta), order, float(threshold))


def identify_pulses(sim, controls0=None, *, amplitude: float = 1e-5, hankel: int = 3,
                    order: int | None = None, threshold: float = 1e-6,
                    baseline: bool = True, last=None, executor=None) -> Identification:
    """Identify from pulse experiments that all start from one saved state (needs ``save`` and
    ``restore``).

    With ``baseline``, one period is first flown at ``controls0`` (its trim errors and outputs
    are the loop's starting measurement); without it, ``last`` must be the measurement [e; y]
    of the period just flown (a loop re-identifying where it is). The state is then saved,
    and from it m + 1 runs of N = 2·``hankel`` + 1 periods each are flown: one with the
    controls held at ``controls0``, one per control with that control held at
    ``controls0 + amplitude``. The difference of each perturbed run from the held one cancels
    the free response (a transient, an unstable mode already growing) to first order, and its
    increments divided by the amplitude are the system Markov parameters Y_0 = D,
    Y_k = C A^{k−1} B directly. ERA (``hankel`` × ``hankel`` blocks)
    realizes them; the order is the number of Hankel singular values above ``threshold`` × σ_1
    unless ``order`` is given. The simulator is restored to the saved state at the end, and the
    hidden increment there is estimated from the held run (w_k = C A^k s_0, least squares).

    Costs (m + 1)(2 hankel + 1) periods, plus the baseline one. ``prediction_error`` is the
    relative residual of that least-squares fit of the held run.

    With ``executor`` (a :class:`concurrent.futures.Executor` or a ``dask.distributed.Client``)
    the m + 1 runs are flown there, each shipped as the simulator pickled at the saved state
    (:func:`rotortrim.experiments.fly_runs`; the simulator must pickle with its state, an
    InputError says so when it does not); the baseline period is flown here.
    """
    check_simulator(sim)
    if not can_save(sim):
        raise InputError("pulse identification needs a simulator with save() and restore(token)")
    m, c, p_out, q = _sizes(sim)
    theta0 = np.zeros(m) if controls0 is None else vector(controls0, m, "controls0")
    amplitude = positive_float(amplitude, "amplitude")
    hankel = positive_int(hankel, "hankel")
    threshold = positive_float(threshold, "threshold")
    check_executor(sim, executor)
    periods = 0
    if baseline:
        last = measure_periods(sim, theta0, 0, 1, "in the baseline period of the pulse "
                                                  "identification")[0]
        periods += 1
    elif last is None:
        raise InputError("identify_pulses without a baseline period needs last=[e; y] of the "
                         "period just flown")
    last = np.asarray(last, dtype=float).reshape(-1)
    token = sim.save()
    N = 2 * hankel + 1
    plan = []
    for j in range(m + 1):
        th = theta0.copy()
        if j:
            th[j - 1] += amplitude
        # in turn, the held run (j = 0) flies on from the save with no restore; on an
        # executor every run is shipped pickled right after a restore
        plan.append(Run(token if j or executor is not None else None, th, 0, N,
                        f"in pulse run {j} of the identification (controls {th})"))
    try:
        runs = fly_runs(sim, plan, executor=executor)
    finally:
        sim.restore(token)
    periods += N * (m + 1)
    held = runs[0]
    markov = []
    for k in range(N):
        Y = np.zeros((q, m))
        for j in range(m):
            diff = runs[j + 1] - held
            Y[:, j] = (diff[k] - (diff[k - 1] if k else 0.0)) / amplitude
        markov.append(Y)
    with noting("while realizing the pulse responses (ERA)"):
        A, B, C, D, sv = era_markov(markov, hankel, hankel, order=order, threshold=threshold)
    # the hidden increment at the saved point, from the held run: w_k = C A^k s_0
    w_held = np.diff(np.vstack([last, held]), axis=0)
    r = A.shape[0]
    Ow = np.vstack([C @ np.linalg.matrix_power(A, k) for k in range(N)])
    ww = w_held.reshape(-1)
    s0, *_ = np.linalg.lstsq(Ow, ww, rcond=None)
    scale = np.linalg.norm(ww)
    pred = float(np.linalg.norm(Ow @ s0 - ww) / scale) if scale > 0 else 0.0
    mult = np.linalg.eigvals(A)
    mult = mult[np.lexsort((-mult.imag, -np.abs(mult)))]
    return Identification(
        A=A, B=B, C=C, D=D, order=r, singular_values=np.asarray(sv), multipliers=mult,
        prediction_error=pred, fit_residual=float("nan"), periods=periods, observer_order=hankel,
        amplitude=amplitude, measured_names=list(sim.constraint_names)
        + [f"Δ{s}" for s in sim.output_names], control_names=list(sim.control_names),
        n_constraints=c, u=np.zeros((0, m)), w=np.zeros((0, q)), controls=theta0.copy(),
        last_error=last[:c].copy(), last_output=last[c:].copy(), state_prediction=s0,
        L=estimator_gain(A, C),
    )


__all__ = [
    "Identification", "identify", "identify_pulses", "realize", "okid_era", "era_markov",
    "estimator_gain", "run_estimator", "default_observer_order", "required_samples",
    "StepResponses", "step_responses",
]
