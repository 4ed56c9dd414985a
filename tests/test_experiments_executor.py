"""Issue 12: the identification experiments from one saved state on an executor — a process
pool, a Dask cluster — each run shipped as the simulator pickled at its saved state
(rotortrim.experiments). The numbers are those of the sequential runs: bit for bit for the
built-in model and for the test FMU (its serialized state is its memory, copied), and a whole
predictive black-box trim of the FMU on a Dask cluster lands on the sequential trim's controls."""

from __future__ import annotations

import logging
import math
import multiprocessing
import re
import threading
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import rotortrim
from rotortrim import experiments
from rotortrim.blackbox import trim_black_box
from rotortrim.errors import InputError, SimulationDiverged
from rotortrim.identify import StepResponses, identify_pulses, step_responses
from rotortrim.simulator import ModelSimulator

ROOT = Path(__file__).resolve().parents[1]
THETA = np.array([0.1, 0.01, -0.01])


def _sim():
    """Flap-lag-torsion case 1 from the trim errors alone, on a transient (x0 ≠ 0)."""
    m = rotortrim.models.get("flap-lag-torsion")
    return rotortrim.Simulator.from_model(m, outputs=[], x0=np.full(m.n_states, 1e-3))


def _assert_same(a, b):
    np.testing.assert_array_equal(a.free, b.free)
    np.testing.assert_array_equal(a.steps, b.steps)
    assert a.periods == b.periods


class Diverging(ModelSimulator):
    """The model, except that a first control above 0.5 rad makes g non-finite (picklable:
    a module-level class, so a spawned worker can import it)."""

    def advance(self, controls):
        g, y = super().advance(controls)
        return (g * np.nan if controls[0] > 0.5 else g), y


class Unpicklable(ModelSimulator):
    """The model with a lock inside: it does not pickle."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.lock = threading.Lock()


@pytest.fixture(scope="module")
def pool():
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as ex:
        yield ex


def _local_cluster(processes: bool):
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=processes,
                                       dashboard_address=":0", silence_logs=logging.ERROR)
    return cluster, distributed.Client(cluster)


@pytest.fixture(scope="module")
def threads_cluster():
    cluster, client = _local_cluster(processes=False)
    with cluster, client:
        yield client


def test_the_experiments_are_the_same_functions_under_identify():
    assert step_responses is experiments.step_responses
    assert StepResponses is experiments.StepResponses


def test_step_responses_on_a_process_pool_equal_the_sequential_ones(pool):
    sim = _sim()
    start = sim.x.copy()
    seq = step_responses(sim, THETA, horizon=8, moves=2)
    np.testing.assert_array_equal(sim.x, start)
    par = step_responses(sim, THETA, horizon=8, moves=2, executor=pool)
    np.testing.assert_array_equal(sim.x, start)  # restored where it was
    _assert_same(par, seq)
    assert np.abs(seq.steps[1, 7]).max() > 1e-3  # the controls move the errors: not 0 = 0
    _assert_same(step_responses(sim, THETA, horizon=8, moves=2, workers=2), seq)  # threads


def test_a_run_that_diverges_on_the_pool_says_which(pool):
    """The typed error comes back from the worker process with the run it happened in."""
    m = rotortrim.models.get("flap-lag-torsion")
    sim = Diverging(m, outputs=[])
    theta = np.array([0.5 - 1e-3, 0.0, 0.0])
    with pytest.raises(SimulationDiverged) as info:
        step_responses(sim, theta, horizon=3, moves=1, amplitude=1e-2, executor=pool)
    notes = " ".join(getattr(info.value, "__notes__", []))
    assert "control 0 stepped at period 0" in notes and "ProcessPoolExecutor" in notes
    np.testing.assert_array_equal(sim.x, np.zeros(m.n_states))  # restored all the same


def test_step_responses_and_pulses_on_a_dask_cluster_equal_the_sequential_ones(threads_cluster):
    sim = _sim()
    _assert_same(step_responses(sim, THETA, horizon=6, moves=3, executor=threads_cluster),
                 step_responses(sim, THETA, horizon=6, moves=3))
    start = sim.x.copy()
    seq = identify_pulses(sim, THETA, amplitude=1e-6, hankel=3)
    after = sim.x.copy()
    sim.x = start.copy()
    par = identify_pulses(sim, THETA, amplitude=1e-6, hankel=3, executor=threads_cluster)
    np.testing.assert_array_equal(sim.x, after)  # back at the saved state, as in turn
    assert par.order == seq.order >= 2 and par.periods == seq.periods == 1 + 4 * 7
    for name in ("A", "B", "C", "D", "state_prediction", "last_error", "singular_values"):
        np.testing.assert_array_equal(getattr(par, name), getattr(seq, name), err_msg=name)


def test_pulse_trim_with_reidentification_on_a_dask_cluster_flies_the_same(threads_cluster):
    """trim_black_box(method="pulses") hands the executor to its first identification and to
    the re-identification (every 20 flown periods here): the same flight, period for period."""
    seq = trim_black_box(_sim(), method="pulses", tol=1e-8, reidentify_every=20)
    par = trim_black_box(_sim(), method="pulses", tol=1e-8, reidentify_every=20,
                         executor=threads_cluster)
    assert seq.converged and seq.reidentifications >= 1
    assert par.reidentifications == seq.reidentifications
    np.testing.assert_array_equal(par.control_history, seq.control_history)
    np.testing.assert_array_equal(par.trim_errors, seq.trim_errors)


def test_bad_executor_use_is_named():
    sim = _sim()
    with ThreadPoolExecutor(1) as ex:
        with pytest.raises(InputError, match="workers = 2 .* not both"):
            step_responses(sim, THETA, horizon=2, moves=1, workers=2, executor=ex)
        with pytest.raises(InputError, match=r"Unpicklable cannot be pickled .*executor"
                                             r".*__reduce__"):
            step_responses(Unpicklable(sim.model, outputs=[]), THETA, horizon=2, moves=1,
                           executor=ex)
        with pytest.raises(InputError, match="Unpicklable cannot be pickled"):
            identify_pulses(Unpicklable(sim.model, outputs=[]), THETA, executor=ex)
        nosave = _sim()
        nosave.save = nosave.restore = None
        with pytest.raises(InputError, match="save"):
            step_responses(nosave, THETA, horizon=2, moves=1, executor=ex)
        with pytest.raises(InputError, match="save"):
            identify_pulses(nosave, THETA, executor=ex)
        with pytest.raises(InputError, match="save"):
            experiments.check_executor(nosave, ex)
        with pytest.raises(InputError, match="workers"):
            trim_black_box(sim, method="predictive", workers=2, executor=ex, max_periods=1)
    with pytest.raises(InputError, match="submit"):
        step_responses(sim, THETA, horizon=2, moves=1, executor=object())
    np.testing.assert_array_equal(sim.x, np.full(sim.model.n_states, 1e-3))  # nothing flown


def test_the_docs_example_runs():
    """The snippet of docs/black_box.md, "Experiments on an executor", as a script."""
    text = (ROOT / "docs" / "black_box.md").read_text()
    section = text.split("## Experiments on an executor", 1)[1].split("\n## ", 1)[0]
    code, = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    ns: dict = {"__name__": "__main__"}
    exec(compile(code, "docs/black_box.md", "exec"), ns)  # noqa: S102 - the docs example
    _assert_same(ns["resp"], step_responses(ns["sim"], ns["theta"], horizon=10))


# --- the FMI 2.0 and 3.0 FMUs on a Dask cluster of two worker processes ----------------------

try:
    import fmpy  # noqa: F401
except ImportError:
    fmpy = None
else:  # the FMU fixture of test_fmu.py (compiled here from tests/fmu/), and its helpers
    from test_fmu import _fmu, fmu_path, hb  # noqa: F401

needs_fmpy = pytest.mark.skipif(fmpy is None, reason="fmpy is not installed "
                                                     "(pip install 'rotortrim[fmu]')")


@pytest.fixture(scope="module")
def process_cluster():
    cluster, client = _local_cluster(processes=True)
    with cluster, client:
        yield client


@needs_fmpy
@pytest.mark.parametrize("fmu_path", ["2.0", "3.0"], indirect=True)
def test_fmu_step_responses_on_dask_processes_equal_the_sequential_ones(fmu_path,
                                                                          process_cluster):
    theta = hb.trim(k_lambda=0.8) + 0.01
    with _fmu(fmu_path, 0.8) as fm:
        fm.advance(theta)  # the history buffer filled: a state worth shipping
        t0 = fm.time
        seq = step_responses(fm, theta, horizon=6, moves=2)
        par = step_responses(fm, theta, horizon=6, moves=2, executor=process_cluster)
        assert fm.time == t0 == 2 * math.pi
    _assert_same(par, seq)
    assert np.abs(seq.steps[0, 5]).max() > 1e-3


@needs_fmpy
@pytest.mark.parametrize("fmu_path", ["2.0", "3.0"], indirect=True)
def test_fmu_predictive_trim_on_dask_processes_equals_the_sequential_one(fmu_path,
                                                                          process_cluster):
    with _fmu(fmu_path, 0.5) as fm:
        seq = trim_black_box(fm, method="predictive", tol=1e-8)
    with _fmu(fmu_path, 0.5) as fm:
        par = trim_black_box(fm, method="predictive", tol=1e-8, executor=process_cluster)
    assert seq.converged and par.converged
    assert par.periods_flown == seq.periods_flown and par.periods_identify == seq.periods_identify
    np.testing.assert_allclose(par.controls, seq.controls, rtol=0, atol=1e-9)
    np.testing.assert_allclose(par.controls, hb.trim(k_lambda=0.5), atol=1e-6)
