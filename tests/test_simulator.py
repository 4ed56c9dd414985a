"""The Simulator interface: its checks, the Model adapter, repeatability through save/restore."""

import numpy as np
import pytest
import rotortrim
from _helpers import assert_same_periods, restored_periods
from rotortrim.errors import DimensionError, InputError, ParameterError, SimulationDiverged
from rotortrim.simulator import ModelSimulator, Simulator, advance, can_save, check_simulator


class Bare:
    """A duck-typed simulator (no base class): a scalar first-order lag, one constraint."""

    period = 1.0
    control_names = ["u"]
    constraint_names = ["g"]
    targets = np.array([0.5])
    output_names = ["s"]

    def __init__(self):
        self.s = 0.0

    def advance(self, controls):
        g = 0.5 * self.s + controls[0]
        self.s = 0.8 * self.s + controls[0]
        return np.array([g]), np.array([self.s])


def test_duck_typed_simulator_passes_the_check():
    sim = Bare()
    assert check_simulator(sim) is sim
    g, y = advance(sim, [1.0])
    assert g.shape == (1,) and y.shape == (1,)
    assert not can_save(sim)


@pytest.mark.parametrize("attr, value, error, words", [
    ("period", -1.0, InputError, "period"),
    ("period", "fast", InputError, "period"),
    ("control_names", [], InputError, "control_names"),
    ("control_names", ["a", "a"], InputError, "repeated"),
    ("constraint_names", "g", InputError, "constraint_names"),
    ("targets", np.array([0.5, 1.0]), DimensionError, "targets"),
    ("targets", np.array([np.nan]), InputError, "targets"),
    ("advance", 3, InputError, "advance"),
])
def test_check_names_what_is_wrong(attr, value, error, words):
    sim = Bare()
    setattr(sim, attr, value)
    with pytest.raises(error, match=words):
        check_simulator(sim)


def test_missing_attribute_and_half_of_save_restore():
    class NoAdvance:
        period, control_names, constraint_names, targets, output_names = 1.0, ["u"], [], [], []

    with pytest.raises(InputError, match="advance"):
        check_simulator(NoAdvance())
    sim = Bare()
    sim.save = lambda: 0
    with pytest.raises(InputError, match="restore"):
        check_simulator(sim)


def test_advance_checks_the_answer():
    sim = Bare()
    sim.advance = lambda c: (np.zeros(2), np.zeros(1))
    with pytest.raises(DimensionError, match="constraint values g"):
        advance(sim, [0.0])
    sim.advance = lambda c: (np.zeros(1), np.zeros(3))
    with pytest.raises(DimensionError, match="outputs y"):
        advance(sim, [0.0])
    sim.advance = lambda c: (np.array([np.inf]), np.zeros(1))
    with pytest.raises(SimulationDiverged):
        advance(sim, [0.0])
    sim.advance = lambda c: None
    with pytest.raises(InputError, match=r"\(g, y\)"):
        advance(sim, [0.0])


def test_base_class_advance_is_abstract():
    with pytest.raises(NotImplementedError):
        Simulator().advance([0.0])


def test_from_model_matches_the_period_map_and_shows_only_named_outputs():
    m = rotortrim.models.flap(lam=0.03, beta0_target=0.05)
    x0 = np.array([0.01, -0.02])
    sim = Simulator.from_model(m, outputs=["beta"], x0=x0)
    assert isinstance(sim, ModelSimulator)
    check_simulator(sim)
    assert sim.output_names == ["beta"] and sim.constraint_names == m.constraint_names
    th = np.array([0.1, 0.01, -0.02])
    g, y = sim.advance(th)
    x1, g1 = rotortrim.period_map(m, x0, th)
    np.testing.assert_array_equal(g, g1)
    np.testing.assert_array_equal(y, x1[[0]])
    assert Simulator.from_model(m, outputs=[]).output_names == []
    with pytest.raises(ParameterError, match="outputs are state names"):
        Simulator.from_model(m, outputs=["nope"])


def test_save_restore_repeats_exactly():
    sim = Simulator.from_model(rotortrim.models.get("flap-lag-torsion"), outputs=["zeta"])
    sim.advance(np.array([0.05, 0.0, 0.0]))
    assert_same_periods(*restored_periods(sim, np.array([0.06, -0.01, 0.01])))


def test_from_fmu_delegates_to_the_fmu_module():
    fmu = pytest.importorskip("rotortrim.fmu", reason="rotortrim.fmu (FMU adapter) not present")
    assert hasattr(fmu, "FMUSimulator")
