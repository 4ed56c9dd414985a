"""Ground resonance stabilized from pitch and roll (the paper's Figs. 3 and 4) and the Floquet
report of ``rotortrim floquet ground-resonance``.

The checks are on the mathematics of the loop: the spectral radii are those of A − BG and
A − LCA built from the returned matrices, the run ends on a periodic orbit of the nonlinear
one-period map, the moment is a staircase, the free response grows at the rate of the Floquet
multiplier, and the per-revolution multipliers are the N-th powers of the per-passage ones.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import rotortrim
from rotortrim import mbc
from rotortrim.riccati import observer_gain
from rotortrim.stabilize import observer_weights
from scipy.optimize import linear_sum_assignment

#: The reference angle of the ground-resonance defaults (docs/ground_resonance.md §7): the size of
#: the default roll step and the angle reference of its Riccati scaling, rad.
GR_REFERENCE_ANGLE = float(np.radians(1.0))


def run(*args, check=True):
    p = subprocess.run([sys.executable, "-m", "rotortrim.cli", *args], capture_output=True,
                       text=True, timeout=600, env={**os.environ, "MPLBACKEND": "Agg"},
                       check=False)
    if check:
        assert p.returncode == 0, p.stderr
    return p


def set_distance(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    cost = np.abs(a[:, None] - b[None, :])
    i, j = linear_sum_assignment(cost)
    return float(cost[i, j].max())


def rho(M) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(M))))


@pytest.fixture(scope="module")
def controlled():
    return rotortrim.stabilize("ground-resonance", measure=["pitch", "roll"])


@pytest.fixture(scope="module")
def free():
    return rotortrim.stabilize("ground-resonance", control=False)


def test_default_disturbance_and_periods(controlled, free):
    roll = controlled.state_names.index("roll")
    expected = np.zeros(12)
    expected[roll] = np.radians(1.0)
    assert np.array_equal(controlled.x0, expected) and np.array_equal(free.x0, expected)
    assert controlled.periods == 150 and free.periods == 40
    assert controlled.time_unit == "s"
    assert controlled.interval == pytest.approx(2 * np.pi / 27.0)


def test_pitch_and_roll_measured_settles(controlled):
    res = controlled
    n = len(res.state_names)
    C = np.zeros((2, n))
    C[0, res.state_names.index("pitch")] = C[1, res.state_names.index("roll")] = 1.0
    assert res.converged and res.periodicity[-1] < 1e-8
    assert res.spectral_radius_open > 1.0  # the ground-resonance instability, blade 1's damper off
    assert res.spectral_radius_closed == pytest.approx(rho(res.A - res.B @ res.G), rel=1e-9)
    assert res.spectral_radius_observer == pytest.approx(rho(res.A - res.L @ C @ res.A), rel=1e-9)
    assert res.spectral_radius_closed < 0.8 and res.spectral_radius_observer < 0.8
    settle = res.periods_to(1e-8)
    assert settle is not None and settle < 0.7 * res.periods
    # the error then decays at the slower of the controller and the observer
    tail = np.log(res.periodicity[settle - 20 : settle])
    slope = np.polyfit(np.arange(tail.size), tail, 1)[0]
    worst = max(res.spectral_radius_closed, res.spectral_radius_observer)
    assert np.exp(slope) == pytest.approx(worst, abs=0.05)


def test_settles_on_a_periodic_orbit_of_the_nonlinear_map(controlled):
    model = rotortrim.models.ground_resonance()
    x_end = controlled.x[-1]
    u_end = controlled.control_history[-1]
    x_next, _ = rotortrim.period_map(model, x_end, u_end)
    assert np.max(np.abs(x_next - x_end)) < 1e-8
    # the orbit of a constant moment: x = (I − Φ)⁻¹ Γ M, a static roll under the final moment
    A, B = controlled.A, controlled.B
    orbit = np.linalg.solve(np.eye(12) - A, B @ u_end)
    assert np.max(np.abs(orbit - x_end)) < 1e-7


def test_moment_is_a_staircase_changed_once_per_revolution(controlled):
    res = controlled
    tau = res.interval
    hist = res.control_history[:, 0]
    u = res.u[:, 0]
    for k in range(res.periods):
        inside = (res.t > k * tau + 1e-9 * tau) & (res.t < (k + 1) * tau - 1e-9 * tau)
        assert inside.sum() > 100
        assert np.all(u[inside] == hist[k]), f"moment not constant in revolution {k + 1}"
    assert hist[0] == 0.0
    assert np.count_nonzero(np.diff(hist[:20])) == 19  # changed at every revolution early on


def test_no_control_grows_at_the_floquet_rate(free):
    per = free.periodicity
    assert np.all(free.control_history == 0.0)
    assert per[-5:].mean() > 10 * per[:5].mean()
    roll = np.abs(free.state("roll"))
    steps = len(free.t) // free.periods
    assert roll[-steps:].max() > 3 * roll[steps : 5 * steps].max()
    # max|Δx| grows by the unstable multiplier per revolution once the stable modes have died out
    lam = rotortrim.floquet(rotortrim.models.ground_resonance()).spectral_radius
    k = np.arange(20, free.periods)
    slope = np.polyfit(k, np.log(per[20:]), 1)[0]
    assert np.exp(slope) == pytest.approx(lam, abs=0.02)


def test_default_weights_are_the_documented_scaling():
    """The scales the model declares (crates/rotor_core/src/models/ground_resonance.rs)."""
    model = rotortrim.models.ground_resonance()
    sx = model.state_scales
    su = model.control_scales
    p = model.parameters
    assert np.allclose(sx[:6], GR_REFERENCE_ANGLE)
    assert np.allclose(sx[6:], GR_REFERENCE_ANGLE * p["Omega"])
    inertia = (p["m_y"] + p["N"] * p["m_b"]) * p["h"] ** 2
    # M_ref · T = roll inertia · θ_ref Ω
    assert su[0] * 2 * np.pi / p["Omega"] == pytest.approx(inertia * GR_REFERENCE_ANGLE * p["Omega"])
    C = np.zeros((2, 12))
    C[0, 4] = C[1, 5] = 1.0
    Qo, Ro = observer_weights(model, C, None)
    assert np.allclose(Qo, np.diag(sx**2))
    assert np.allclose(Ro, np.diag((0.1 * GR_REFERENCE_ANGLE) ** 2 * np.ones(2)))


def test_other_models_keep_the_unscaled_observer_weights():
    """No declared scales: Q_o = Q = 1 and R_o = 1 (mean of Q on the measured states)."""
    m = rotortrim.models.get("flap", gamma=50.0, mu=1.0)
    res = rotortrim.stabilize(m, x0=[0.05, 0.0], periods=15, measure=["beta"])
    C = np.array([[1.0, 0.0]])
    ref = observer_gain(res.A, C, np.eye(2), np.eye(1))
    assert np.allclose(res.L, ref.L)
    assert res.periods == 15 and res.converged
    stable = rotortrim.models.flap()
    assert rotortrim.stabilize(stable, x0=[0.05, 0.0], control=False).periods == 50
    assert np.array_equal(rotortrim.stabilize(stable, periods=1, control=False).x0, np.zeros(2))


def test_x0_by_name():
    res = rotortrim.stabilize("ground-resonance", x0={"pitch": 0.01}, periods=2, control=False)
    assert res.x0[4] == 0.01 and np.count_nonzero(res.x0) == 1
    with pytest.raises(rotortrim.InputError, match="unknown state 'bogus'"):
        rotortrim.stabilize("ground-resonance", x0={"bogus": 1.0}, periods=1)


def test_cli_stabilize_writes_json_and_png(tmp_path):
    out, png = tmp_path / "gr.json", tmp_path / "gr.png"
    p = run("stabilize", "ground-resonance", "--measure", "pitch,roll", "--json", str(out),
            "--plot", str(png))
    assert "settled to a periodic solution" in p.stdout and "roll = 1 deg" in p.stdout
    assert "A-BG" in p.stdout and "A-LCA" in p.stdout and "to 1e-8" in p.stdout
    d = json.loads(out.read_text())
    assert d["converged"] is True and d["measure"] == "pitch,roll"
    assert len(d["periodicity"]) == d["periods"] == len(d["control_history"])
    assert d["periodicity"][-1] < 1e-8
    assert d["spectral_radius_closed_loop"] < 1 and d["spectral_radius_observer"] < 1
    n = len(d["time"])
    assert len(d["states"]["pitch"]) == len(d["states"]["roll"]) == n
    assert len(d["controls"]["roll_moment"]) == n
    assert d["time_unit"] == "s" and d["periods_to_1e-8"] <= d["periods"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_no_control_grows_and_x0(tmp_path):
    out = tmp_path / "free.json"
    p = run("stabilize", "ground-resonance", "--no-control", "--x0", "roll=2deg", "--json",
            str(out), "--plot", str(tmp_path / "free.png"))
    assert "did not settle" in p.stdout and "grew" in p.stdout
    d = json.loads(out.read_text())
    assert d["x0"][5] == pytest.approx(np.radians(2.0))
    assert d["periodicity"][-1] > 10 * d["periodicity"][0]
    bad = run("stabilize", "ground-resonance", "--x0", "roll", check=False)
    assert bad.returncode == 2 and "name=value" in bad.stderr


def test_cli_floquet_prints_hz_labels_and_the_ambiguity(tmp_path):
    out = tmp_path / "f.json"
    p = run("floquet", "ground-resonance", "--json", str(out))
    assert "Hz" in p.stdout and "1/s" in p.stdout
    assert "whole multiples of Ω = 27 rad/s" in p.stdout
    for label in ("regressing lag", "advancing lag", "body pitch", "body roll"):
        assert label in p.stdout
    assert "UNSTABLE (regressing lag" in p.stdout
    d = json.loads(out.read_text())["ground_resonance"]
    top = d["modes"][0]
    assert top["label"] == "regressing lag" and top["growth"] > 0
    assert d["ambiguity"] == 27.0 and d["ambiguity_hz"] == pytest.approx(27.0 / (2 * np.pi))
    # Re η = ln|Λ|/T and ω ≡ arg(Λ)/T modulo Ω
    T = 2 * np.pi / 27.0
    for md in d["modes"]:
        mu = complex(*md["multiplier"])
        assert md["growth"] == pytest.approx(np.log(abs(mu)) / T, rel=1e-9)
        assert np.exp(1j * md["omega"] * T) == pytest.approx(mu / abs(mu), abs=1e-9)
        assert md["hz"] == pytest.approx(md["omega"] / (2 * np.pi))


def test_cli_floquet_per_passage_multipliers_are_nth_roots(tmp_path):
    rev, pas = tmp_path / "rev.json", tmp_path / "pas.json"
    run("floquet", "ground-resonance", "--set", "inoperative=0", "--json", str(rev))
    p = run("floquet", "ground-resonance", "--set", "inoperative=0", "--samples", "4", "--json",
            str(pas))
    assert "blade passage" in p.stdout and "differential lag" in p.stdout
    mu_rev = np.array([complex(*z) for z in json.loads(rev.read_text())["multipliers"]])
    d = json.loads(pas.read_text())
    mu_pas = np.array([complex(*z) for z in d["multipliers"]])
    assert set_distance(mu_rev, mu_pas**4) < 1e-8
    assert d["interval"] == pytest.approx(2 * np.pi / 27.0 / 4)
    # the physical exponents do not depend on the sampling
    eta_rev = json.loads(rev.read_text())["ground_resonance"]["modes"]
    eta_pas = d["ground_resonance"]["modes"]
    a = np.array([complex(*m["eta"]) for m in eta_rev])
    b = np.array([complex(*m["eta"]) for m in eta_pas])
    assert set_distance(a, b) < 1e-6


def test_floquet_report_matches_the_multiblade_model():
    """All dampers working: the reported exponents are eig A of the Coleman model, with the
    frequency ambiguity resolved, and the labels name each mode."""
    m = rotortrim.models.ground_resonance(inoperative=0)
    fl = rotortrim.floquet(m, samples_per_period=4)
    rep = mbc.floquet_report(fl.multipliers, fl.monodromy, fl.interval, 4, **m.parameters)
    eta = np.array([md["eta"] for md in rep["modes"]])
    lam = mbc.multiblade_model(inoperative=0).eigvals()
    assert set_distance(eta, lam) < 1e-6
    labels = {md["label"] for md in rep["modes"]}
    assert labels == {"regressing lag", "advancing lag", "collective lag", "differential lag",
                      "body pitch", "body roll"}
