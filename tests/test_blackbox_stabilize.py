"""Issue 12: ``rotortrim.stabilize(sim)`` — the paper's stabilization (no constraints held) of a
simulation whose state is hidden, from its outputs alone, checked against the full-state truth
(ground resonance through ``Simulator.from_model``), a linear system in closed form, and the
delayed-inflow blade (an infinite-dimensional state) against its harmonic-balance orbit."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import rotortrim
from _helpers import load_script
from rotortrim.blackbox_stabilize import BlackBoxStabilizeResult, stabilize_black_box
from rotortrim.errors import InputError, SimulationDiverged, StabilizationFailed
from rotortrim.simulator import Simulator

ROOT = Path(__file__).resolve().parents[1]



ex = load_script("delayed_inflow_blade", "examples/05_delayed_inflow_blade.py")
hb = load_script("delayed_blade_harmonic_balance", "tools/delayed_blade_harmonic_balance.py")


class LinearSim(Simulator):
    """x_{k+1} = A x_k + B Θ_k, y_k = C x_{k+1}: a sampled linear system in closed form."""

    period = 1.0
    constraint_names: list[str] = []
    targets = np.zeros(0)

    def __init__(self, A, B, C, x0):
        self.A, self.B, self.C = (np.asarray(v, dtype=float) for v in (A, B, C))
        self.x = np.asarray(x0, dtype=float)
        self.control_names = [f"u{i}" for i in range(self.B.shape[1])]
        self.output_names = [f"y{i}" for i in range(self.C.shape[0])]

    def advance(self, controls):
        self.x = self.A @ self.x + self.B @ controls
        return np.zeros(0), self.C @ self.x

    def save(self):
        return self.x.copy()

    def restore(self, token):
        self.x = token.copy()


def _unstable_linear(x0=(1e-3, 0.0, 0.0, 0.0)):
    # a lightly unstable pair (|λ| = 1.05) and a stable pair, two inputs, two outputs
    rot = lambda r, a: r * np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])  # noqa: E731
    A = np.zeros((4, 4))
    A[:2, :2], A[2:, 2:] = rot(1.05, 0.7), rot(0.6, 2.0)
    A[0, 2] = 0.3
    B = np.array([[1.0, 0.0], [0.0, 0.5], [0.2, 1.0], [0.0, 0.3]])
    C = np.array([[1.0, 0.0, 0.5, 0.0], [0.0, 0.0, 0.0, 1.0]])
    return LinearSim(A, B, C, x0), A


def _gr_sim():
    gr = rotortrim.models.get("ground-resonance")
    return gr, Simulator.from_model(gr, outputs=["pitch", "roll"], x0=gr.default_disturbance)


@pytest.mark.parametrize("identification", ["okid", "pulses"])
def test_linear_system_identified_and_stabilized_in_closed_form(identification):
    sim, A = _unstable_linear()
    res = rotortrim.stabilize(sim, tol=1e-12, black_box={"identification": identification})
    assert isinstance(res, BlackBoxStabilizeResult)
    assert res.converged
    truth = np.linalg.eigvals(A)
    ident = res.identification.multipliers
    # the identified multipliers are those of the system (all four modes are seen and reached)
    assert res.identification.order == 4
    for lam in truth:
        assert np.min(np.abs(ident - lam)) < 1e-7
    assert res.spectral_radius_closed < 1 and res.spectral_radius_observer < 1
    # the hidden state has stopped moving: the loop holds x at a fixed point of the map
    x = sim.x.copy()
    sim.advance(res.controls)
    assert np.max(np.abs(sim.x - x)) < 1e-10


def test_ground_resonance_from_pitch_and_roll_matches_the_full_state_truth():
    gr, sim = _gr_sim()
    J = rotortrim.jacobian(gr, np.zeros(gr.n_states), np.zeros(gr.n_controls))
    phi = rotortrim.monodromy(J, gr.n_states)
    rho = np.max(np.abs(np.linalg.eigvals(phi)))
    assert rho > 1.05  # unstable: without feedback the disturbance grows
    res = rotortrim.stabilize(sim, tol=1e-12)
    assert res.converged and res.periods < 300
    # the unstable multiplier is identified from two angles out of twelve states
    assert abs(np.max(np.abs(res.identification.multipliers)) - rho) < 1e-3
    # the observer order was grown past the default (3 misses the unstable mode)
    assert res.identification.observer_order > 3
    # the hidden state: the full state of the simulation no longer changes over a period
    x_end, _ = rotortrim.period_map(gr, sim.x, res.controls)
    assert np.max(np.abs(x_end - sim.x)) < 1e-9
    assert res.periods_simulated == res.periods_identify + res.periods


def test_ground_resonance_free_response_grows_without_the_loop():
    """The test above is not trivial: the same start, no feedback, grows at ρ per period."""
    gr, sim = _gr_sim()
    ys = [sim.advance(np.zeros(1))[1] for _ in range(120)]
    assert np.max(np.abs(ys[-1])) > 10 * np.max(np.abs(ys[0]))


def test_delayed_inflow_blade_unstable_stabilized_from_beta_alone():
    """k_λ = 0.8: the delayed feedback destabilizes the flap mode; the library sees θ in and
    (the constraint means, β at the period's end) out, never the history buffer."""
    sim = ex.DelayedInflowBlade(0.8, outputs=("beta",))
    res = rotortrim.stabilize(sim, tol=1e-11)
    assert res.converged
    truth = ex.discrete_multipliers(0.8)
    assert abs(truth[0]) > 1.02
    assert np.min(np.abs(res.identification.multipliers - truth[0])) < 1e-6
    # it settled on the periodic orbit of its final controls: the harmonic-balance orbit (another
    # method) gives the same period means and β(0)
    theta = res.controls
    b = hb.periodic_orbit(theta, k_lambda=0.8)
    g, y = sim.advance(theta)
    np.testing.assert_allclose(g, hb.constraint_means(b), atol=1e-8)
    np.testing.assert_allclose(y[0], hb.evaluate(b, 0.0)[0], atol=1e-8)


def test_result_serializes():
    sim, _ = _unstable_linear()
    res = stabilize_black_box(sim, tol=1e-10)
    d = json.loads(res.to_json())
    assert d["converged"] and d["periods"] == res.periods == len(d["periodicity"])
    assert d["identification"]["order"] == res.identification.order
    assert res.periods_to(1e-10) == res.periods


def test_unstabilizable_realization_is_a_riccati_error():
    # the unstable mode is seen by the output but the control cannot reach it
    A = np.diag([1.1, 0.5])
    sim = LinearSim(A, [[0.0], [1.0]], [[1.0, 1.0]], [1e-3, 0.0])
    with pytest.raises(StabilizationFailed, match="grow") as info:
        stabilize_black_box(sim, observer_order=2, max_observer_order=2)
    res = info.value.result
    assert not res.converged and res.reidentifications == 3
    # the measured growth rate is the unreachable mode's multiplier
    assert abs(res.extra["growth_per_period"] - 1.1) < 1e-3


def test_divergence_keeps_the_history():
    sim, _ = _unstable_linear()

    class Blows(LinearSim):
        def advance(self, controls):
            g, y = super().advance(controls)
            self.calls = getattr(self, "calls", 0) + 1
            return g, (y if self.calls < 40 else y * np.nan)

    bad = Blows(sim.A, sim.B, sim.C, sim.x)
    with pytest.raises(SimulationDiverged) as info:
        stabilize_black_box(bad, tol=1e-14)
    assert info.value.result is not None
    assert info.value.result.periods == 40 - 1 - info.value.result.periods_identify


def test_bad_input_is_named():
    sim, _ = _unstable_linear()
    with pytest.raises(InputError, match="measure"):
        rotortrim.stabilize(sim, measure=["y0"])
    with pytest.raises(InputError, match="identification"):
        stabilize_black_box(sim, identification="magic")
    with pytest.raises(InputError, match="output_scale"):
        stabilize_black_box(sim, output_scale=[1.0, -1.0])
    with pytest.raises(InputError, match="black_box"):
        rotortrim.stabilize("ground-resonance", black_box={"identification": "okid"})
    blind = LinearSim(np.eye(1), [[1.0]], np.zeros((0, 1)), [0.0])
    with pytest.raises(InputError, match="no outputs"):
        stabilize_black_box(blind)
    no_save = _unstable_linear()[0]
    no_save.save = None
    no_save.restore = None
    with pytest.raises(InputError):
        stabilize_black_box(no_save, identification="pulses")


def test_the_docs_example_runs():
    """The snippet of docs/black_box.md, "Stabilizing a black box", as a reader would paste it."""
    text = (ROOT / "docs" / "black_box.md").read_text(encoding="utf-8")
    section = text.split("## Stabilizing a black box", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    ns: dict = {}
    exec(compile(code, "docs/black_box.md", "exec"), ns)  # noqa: S102 - the docs example
    res = ns["res"]
    assert res.converged and res.periods_identify + res.periods < 200


@pytest.mark.parametrize("omega", [10.0, 40.0, 50.0])
def test_stable_ground_resonance_points_identified_right(omega):
    """Outside the band the disturbance decays and dominates the record: the held-out prediction
    fails at every observer order, so the order grows until the least stable multiplier stops
    changing (Ω = 50: p = 6 fits to 1e-13 with |Λ| 0.941 against 0.914); the loop closes, and
    tiny realization outputs (Ω = 40) do not break the weights' definiteness."""
    gr = rotortrim.models.get("ground-resonance", Omega=omega)
    sim = Simulator.from_model(gr, outputs=["pitch", "roll"], x0=gr.default_disturbance)
    J = rotortrim.jacobian(gr, np.zeros(gr.n_states), np.zeros(gr.n_controls))
    truth = np.linalg.eigvals(rotortrim.monodromy(J, gr.n_states))
    rho = np.max(np.abs(truth))
    assert rho < 1
    res = rotortrim.stabilize(sim)
    assert res.converged
    lam = res.identification.multipliers
    top = lam[np.argmax(np.abs(lam))]
    assert abs(abs(top) - rho) < 1e-4
    assert np.min(np.abs(truth - top)) < 1e-4
