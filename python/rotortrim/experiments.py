"""Experiments from saved states: runs of a simulator that each start from a state it saved.

The identification experiments that need ``save``/``restore`` (:func:`step_responses`, the
pulses of :func:`rotortrim.identify.identify_pulses`) are sets of independent *runs*: restore a
saved state, hold some controls for some periods, measure [e_k; y_k] (e = g − d) each period.
:func:`fly_runs` flies such a set in one of three ways:

* in turn, on the simulator itself (the default);
* in ``workers`` threads, each run on a ``clone()`` made at its saved state (in-process
  simulators: the built-in models release the GIL while they integrate);
* on an ``executor`` — a :class:`concurrent.futures.Executor` (e.g. a ``ProcessPoolExecutor``)
  or a ``dask.distributed.Client``, anything whose ``submit(fn, *args)`` returns a future with
  ``result()`` — each run shipped as the bytes of ``pickle.dumps(sim)`` taken right after
  ``sim.restore(token)`` (or right after the ``save()`` itself, :func:`step_responses`), i.e.
  the simulator with that saved state inside (an
  :class:`rotortrim.fmu.FMUSimulator` pickles as its settings and its serialized FMU state, a
  :class:`rotortrim.simulator.ModelSimulator` as its model and state). The worker
  (:func:`fly_pickled`) unpickles, flies the run, closes its copy and returns the measurements.

The measurements are the same whichever way (a period is a function of the state and the
controls): bit for bit for a ModelSimulator, to the round-off of the simulator's own state
serialization otherwise. See docs/black_box.md, "Experiments on an executor".
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass

import numpy as np

from ._validate import positive_float, positive_int, vector
from .errors import InputError, noting
from .simulator import advance, can_clone, can_save, check_simulator


@dataclass
class Run:
    """One run of an experiment: from ``token`` (a ``save()`` token; None: from wherever the
    simulator is, in the sequential and thread paths), ``periods`` periods numbered from
    ``first`` with ``controls`` held; ``note`` names it in an error's notes."""

    token: object
    controls: np.ndarray
    first: int
    periods: int
    note: str


def measure_periods(sim, controls, first: int, periods: int, note: str) -> np.ndarray:
    """Fly ``periods`` periods of ``sim`` with ``controls`` held; return their measurements
    [g_k − d; y_k] (periods × (c + p)), in the simulator's units."""
    targets = np.asarray(sim.targets, dtype=float).reshape(-1)
    q = len(sim.constraint_names) + len(sim.output_names)
    out = np.zeros((periods, q))
    with noting(note):
        for k in range(first, first + periods):
            g, y = advance(sim, controls, k)
            out[k - first] = np.concatenate([np.asarray(g, dtype=float) - targets, y])
    return out


def _close(sim) -> None:
    if callable(getattr(sim, "close", None)):
        sim.close()


def fly_pickled(blob: bytes, controls, first: int, periods: int, note: str) -> np.ndarray:
    """The executor's worker: unpickle the simulator ``blob`` (pickled at a saved state), fly
    the run (:func:`measure_periods`), close the copy; return the measurements."""
    sim = pickle.loads(blob)
    try:
        return measure_periods(sim, np.asarray(controls, dtype=float), first, periods, note)
    finally:
        _close(sim)


def check_executor(sim, executor, workers: int = 1) -> None:
    """Check that the runs of ``sim`` can go to ``executor`` (None: nothing to check).

    Raises
    ------
    InputError
        ``executor`` has no ``submit``; ``workers`` > 1 with it; ``sim`` has no
        ``save``/``restore``; or ``sim`` does not pickle (the message names its type and the
        remedies).
    """
    if executor is None:
        return
    if not callable(getattr(executor, "submit", None)):
        raise InputError(f"executor must offer submit(fn, *args) returning a future with result() "
                         f"(a concurrent.futures.Executor or a dask.distributed.Client); found "
                         f"{type(executor).__name__}")
    if workers > 1:
        raise InputError(f"give workers = {workers} (threads on clones) or an executor, not both")
    if not can_save(sim):
        raise InputError("experiments on an executor need a simulator with save() and "
                         "restore(token): each run is shipped at a restored state")
    try:
        pickle.dumps(sim)
    except Exception as exc:  # any failure means the runs cannot be shipped
        raise InputError(
            f"{type(sim).__name__} cannot be pickled ({type(exc).__name__}: {exc}), so its runs "
            "cannot be shipped to an executor: make it picklable with its state (a __reduce__ or "
            "__getstate__, as FMUSimulator does with a serialized FMU state), or run the "
            "experiments in threads on clone()s (workers=) or in turn (executor=None)") from exc


def fly_runs(sim, runs: list[Run], *, workers: int = 1, executor=None) -> list[np.ndarray]:
    """Fly ``runs`` (each from its saved state) and return their measurements, in order.

    In turn on ``sim`` by default; in ``workers`` threads on clones when ``workers`` > 1 and
    ``sim`` has ``clone()``; on ``executor`` (see the module) when given. ``sim`` is left at
    the state of the last run restored (the caller restores the state it wants)."""
    if executor is not None:
        return _on_executor(sim, runs, executor)
    if workers > 1 and can_clone(sim):
        from concurrent.futures import ThreadPoolExecutor

        clones = []
        try:
            with ThreadPoolExecutor(max_workers=workers) as pool:
                futures = []
                for r in runs:
                    if r.token is not None:
                        sim.restore(r.token)
                    clones.append(sim.clone())
                    futures.append(pool.submit(measure_periods, clones[-1], r.controls, r.first,
                                               r.periods, r.note))
                return [f.result() for f in futures]
        finally:
            for s in clones:
                _close(s)
    out = []
    for r in runs:
        if r.token is not None:
            sim.restore(r.token)
        out.append(measure_periods(sim, r.controls, r.first, r.periods, r.note))
    return out


def _on_executor(sim, runs: list[Run], executor) -> list[np.ndarray]:
    futures: list = []
    try:
        submit_runs(sim, runs, executor, futures)
        return collect_runs(futures, executor)
    except BaseException:
        _cancel(futures)
        raise


def submit_runs(sim, runs: list[Run], executor, futures: list) -> None:
    """Ship ``runs`` to ``executor`` (:func:`fly_pickled`), appending their futures to
    ``futures``; a run whose token is None leaves from the simulator's current state.

    The bytes are taken here, at submit time, right after the restore: an executor that
    pickles its arguments later (a ProcessPoolExecutor's feeder thread) would see the simulator
    in whatever state the next restore left it. Runs from one token share the bytes."""
    blobs: dict[int, bytes] = {}
    for r in runs:
        key = id(r.token)
        if key not in blobs:
            if r.token is not None:
                sim.restore(r.token)
            blobs[key] = pickle.dumps(sim)
        futures.append(executor.submit(fly_pickled, blobs[key], np.array(r.controls, dtype=float),
                                       r.first, r.periods, r.note))


def collect_runs(futures: list, executor) -> list[np.ndarray]:
    """The measurements of the runs behind ``futures``, in order (a worker's error raised here,
    noted with the executor's type)."""
    out = []
    for f in futures:
        with noting(f"(the run was flown on {type(executor).__name__})"):
            out.append(np.asarray(f.result(), dtype=float))
    return out


def _cancel(futures: list) -> None:
    for f in futures:
        f.cancel()


@dataclass
class StepResponses:
    """What :func:`step_responses` measured from one saved state.

    ``free[k]`` (N × q) is the measurement [e_k; y_k] of period k with the controls held at
    ``controls`` (e = g − d, y the outputs at the period's end), k = 0 … N − 1 from the saved
    point; ``steps[j, k]`` (M × N × q × m) is ∂[e_k; y_k]/∂Θ for the controls stepped at
    period j and held there (zero for k < j), by one-sided differences of ``amplitude``.
    ``periods`` periods were simulated (N + m Σ_j (N − j)).
    """

    controls: np.ndarray
    free: np.ndarray
    steps: np.ndarray
    amplitude: float
    periods: int


def step_responses(sim, controls, *, horizon: int = 30, moves: int = 2,
                   amplitude: float = 1e-6, workers: int = 1, executor=None) -> StepResponses:
    """Measure the free response and the control step responses of ``sim`` from where it is,
    over ``horizon`` periods, with save/restore; the simulator is restored afterwards.

    The held run (controls at ``controls``) is flown first, saving the state before each of
    its periods; then, for each move time j < ``moves`` and each control i, a run restored to
    the state saved before period j flies the rest of the horizon with control i held
    ``amplitude`` higher. Its difference from the held run, divided by the amplitude, is the
    response to a control step at period j *along the actual trajectory*: exact to first order
    in the amplitude even when the trajectory is a growing transient whose linearization
    changes from period to period (no time-invariant model is assumed, so none can be wrong).

    Parameters
    ----------
    sim : Simulator
        With ``save``/``restore``; with ``clone()`` too when ``workers`` > 1; picklable (with
        its state) when ``executor`` is given.
    controls : array (m,)
        The controls held (the simulator's units, rad for the blade models).
    horizon : int
        N, periods per run (default 30).
    moves : int
        M ≤ N, the move times j = 0 … M − 1 (default 2).
    amplitude : float
        The step, in the controls' units (default 1e-6 rad).
    workers : int
        With ``workers`` > 1 and a ``clone()`` method, the m·M stepped runs run in that many
        threads, each on its own clone (the built-in models release the GIL while they
        integrate); default 1 (sequential, on ``sim`` itself).
    executor : concurrent.futures.Executor or dask.distributed.Client, optional
        Run the m·M stepped runs there instead, each shipped as the simulator pickled at the
        state saved before its move time j (:func:`submit_runs`), as soon as the held run,
        flown here, has saved it: the stepped runs fly while the held run goes on.

    Returns
    -------
    StepResponses

    Raises
    ------
    InputError
        No ``save``/``restore``; ``moves`` > ``horizon``; an executor with ``workers`` > 1, or
        a simulator that does not pickle (see :func:`check_executor`).
    """
    check_simulator(sim)
    if not can_save(sim):
        raise InputError("step responses need a simulator with save() and restore(token)")
    m, c, p_out = len(sim.control_names), len(sim.constraint_names), len(sim.output_names)
    q = c + p_out
    theta = vector(controls, m, "controls")
    N = positive_int(horizon, "horizon")
    M = positive_int(moves, "moves")
    if M > N:
        raise InputError(f"moves = {M} must not exceed horizon = {N}")
    amplitude = positive_float(amplitude, "amplitude")
    workers = positive_int(workers, "workers")
    check_executor(sim, executor, workers)

    jobs = [(j, i) for j in range(M) for i in range(m)]

    def stepped(j, i, token):
        th = theta.copy()
        th[i] += amplitude
        return Run(token, th, j, N - j,
                   f"in the run with control {i} stepped at period {j} (controls {th})")

    tokens, free, futures = [], np.zeros((N, q)), []
    try:
        for k in range(N):
            tokens.append(sim.save())
            if executor is not None and k < M:
                # the runs stepped at period k leave from this state: ship them now (pickled
                # as the simulator is, at the state just saved) while the held run flies on
                submit_runs(sim, [stepped(k, i, None) for i in range(m)], executor, futures)
            free[k] = measure_periods(sim, theta, k, 1, f"in period {k} of the held run of the "
                                                        f"step responses (controls {theta})")[0]
        if executor is not None:
            out = collect_runs(futures, executor)
        else:
            out = fly_runs(sim, [stepped(j, i, tokens[j]) for j, i in jobs], workers=workers)
    except BaseException:
        _cancel(futures)
        raise
    finally:
        if tokens:
            sim.restore(tokens[0])
    steps = np.zeros((M, N, q, m))
    for (j, i), r in zip(jobs, out):
        steps[j, j:, :, i] = (r - free[j:]) / amplitude
    return StepResponses(controls=theta.copy(), free=free, steps=steps, amplitude=amplitude,
                         periods=N + m * sum(N - j for j in range(M)))
