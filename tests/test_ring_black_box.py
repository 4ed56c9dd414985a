"""Issue 12, case e at small n: the ring trimmed from its three constraint outputs alone.

The 100,000-state case is a benchmark (``python benches/scaling.py --black-box``); here the same
route at n = 100 is checked against the full-state truth, for the damped ring and for the ring
with one negatively damped oscillator (``unstable``, ``unstable_damping``), and the bench's own
child process is run at a small n.
"""

import json
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
import rotortrim
from rotortrim.blackbox import trim_black_box
from rotortrim.simulator import Simulator

ROOT = Path(__file__).resolve().parents[1]


def _hidden_state_check(m, sim, controls):
    """Trim error and periodicity of one more period from the hidden state the loop left."""
    x1, g = rotortrim.period_map(m, sim.x, controls)
    return float(np.max(np.abs(np.asarray(g) - m.targets))), float(np.max(np.abs(x1 - sim.x)))


def test_small_ring_from_constraint_outputs_agrees_with_the_full_state_trim():
    m = rotortrim.models.get("ring", n=100)
    full = rotortrim.trim(m, tol=1e-9)
    assert full.converged
    sim = Simulator.from_model(m, outputs=[])
    r = rotortrim.trim(sim, tol=1e-9)
    assert r.converged and r.state_names == [] and r.x0.size == 0
    assert np.max(np.abs(r.controls - full.controls)) < 1e-6
    # the hidden state where the loop stopped is on the trimmed orbit
    err, per = _hidden_state_check(m, sim, r.controls)
    assert err < 1e-8 and per < 1e-7
    # every period the simulator ran is accounted for
    assert sim.periods_run == r.periods_identify + r.periods_flown


def test_unstable_ring_is_unstable_and_is_trimmed_from_its_outputs():
    # oscillator 0 (a controlled one) negatively damped; the linear ring (cubic = 0), whose
    # start-up transient from x0 = 0 grows through the experiment without leaving the linear range
    m = rotortrim.models.get("ring", n=100, unstable=0, unstable_damping=-0.1, cubic=0.0)
    full = rotortrim.trim(m, tol=1e-9)
    assert full.converged
    rho = full.floquet.spectral_radius
    assert rho > 1.05  # the trimmed orbit is unstable: the loop must stabilize while it trims
    sim = Simulator.from_model(m, outputs=[])
    r = trim_black_box(sim, tol=1e-9, max_periods=400)
    assert r.converged
    assert np.max(np.abs(r.controls - full.controls)) < 1e-6
    err, per = _hidden_state_check(m, sim, r.controls)
    assert err < 1e-8 and per < 1e-6
    # the identified realization holds the unstable pair, at its Floquet multipliers
    ident = r.identification.multipliers
    floq = full.floquet.multipliers
    unstable = floq[np.abs(floq) > 1]
    assert unstable.size == 2
    for lam in unstable:
        assert np.min(np.abs(ident - lam)) < 1e-3


def test_unstable_oscillator_parameter_is_validated():
    with pytest.raises(rotortrim.RotortrimError, match="unstable"):
        rotortrim.models.get("ring", n=10, unstable=5)
    with pytest.raises(rotortrim.RotortrimError, match="unstable"):
        rotortrim.models.get("ring", n=10, unstable=1.5)
    assert rotortrim.models.get("ring", n=200000).n_states == 200000
    with pytest.raises(rotortrim.RotortrimError, match="'n'"):
        rotortrim.models.get("ring", n=200002)


def test_the_scaling_bench_child_trims_from_outputs_and_checks_the_hidden_state():
    sys.path.insert(0, str(ROOT / "benches"))
    try:
        import scaling
    finally:
        sys.path.pop(0)
    row = scaling.run_black_box(2000, "outputs")
    assert row["converged"] and row["n"] == 2000
    assert row["check_trim_error"] < 1e-5 and row["check_periodicity"] < 1e-5
    assert row["periods_identify"] > 0 and row["periods_flown"] > 0
    # the process holds no n × n matrix: 2000² doubles alone would be 32 MB more than n = 200
    small = scaling.run_black_box(200, "outputs")
    assert row["peak_rss_mb"] < small["peak_rss_mb"] + 16
    json.dumps(row)


def test_black_box_route_builds_no_state_sized_matrix():
    """Nothing on the route from outputs allocates an n × n array on the Python side: the peak
    of Python/NumPy allocations (tracemalloc) while it runs at n = 3000 stays far below the
    72 MB of one such matrix (the Rust core's period map is O(n): the bench's RSS test above)."""
    n = 3000
    m = rotortrim.models.get("ring", n=n)
    sim = Simulator.from_model(m, outputs=[])
    tracemalloc.start()
    r = rotortrim.trim(sim)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert r.converged
    assert peak < 0.1 * n * n * 8  # far below one n × n matrix (72 MB)
