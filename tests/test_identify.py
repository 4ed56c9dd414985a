"""Identification from outputs (OKID + ERA) and the black-box auto-pilot (issue 12, cases a, b)."""

import numpy as np
import pytest
import rotortrim
from rotortrim.blackbox import trim_black_box
from rotortrim.errors import InputError
from rotortrim.identify import identify, identify_pulses, required_samples, step_responses
from rotortrim.simulator import ModelSimulator, Simulator


class LinearSim(Simulator):
    """An exactly linear sampled system with hidden state and an unknown equilibrium:
    x_{k+1} = Φ x_k + Γ Θ_k + f, g_k = H x_k + K Θ_k + h, y_k = S x_{k+1}."""

    def __init__(self, phi, gam, H, K, S=None, seed=0):
        rng = np.random.default_rng(seed)
        self.phi, self.gam, self.H, self.K = phi, gam, H, K
        n, m = gam.shape
        self.S = np.zeros((0, n)) if S is None else S
        self.f, self.h = rng.normal(size=n), rng.normal(size=H.shape[0])
        self.x = rng.normal(size=n) * 0.1
        self.period = 1.0
        self.control_names = [f"u{i}" for i in range(m)]
        self.constraint_names = [f"g{i}" for i in range(H.shape[0])]
        self.output_names = [f"y{i}" for i in range(self.S.shape[0])]
        self.targets = rng.normal(size=H.shape[0])

    def advance(self, controls):
        g = self.H @ self.x + self.K @ controls + self.h
        self.x = self.phi @ self.x + self.gam @ controls + self.f
        return g, self.S @ self.x

    def save(self):
        return self.x.copy()

    def restore(self, token):
        self.x = token.copy()

    def clone(self):
        other = object.__new__(type(self))
        other.__dict__.update(self.__dict__)
        other.x = self.x.copy()
        return other

    def trim_solution(self):
        """Θ with a fixed point x* = Φx* + ΓΘ + f and H x* + KΘ + h = d (c = m)."""
        n, m = self.gam.shape
        M = np.block([[self.phi - np.eye(n), self.gam], [self.H, self.K]])
        v = np.linalg.solve(M, np.concatenate([-self.f, self.targets - self.h]))
        return v[n:]


def random_system(multipliers, m, c, p=0, seed=1):
    rng = np.random.default_rng(seed)
    blocks = []
    for z in multipliers:
        if abs(z.imag) > 0:
            blocks.append(np.array([[z.real, z.imag], [-z.imag, z.real]]))
        else:
            blocks.append(np.array([[z.real]]))
    n = sum(b.shape[0] for b in blocks)
    D = np.zeros((n, n))
    i = 0
    for b in blocks:
        D[i:i + b.shape[0], i:i + b.shape[0]] = b
        i += b.shape[0]
    T = rng.normal(size=(n, n)) + 2 * np.eye(n)
    phi = T @ D @ np.linalg.inv(T)
    S = rng.normal(size=(p, n)) if p else None
    return LinearSim(phi, rng.normal(size=(n, m)), rng.normal(size=(c, n)),
                     rng.normal(size=(c, m)), S, seed=seed)


def pair(z):
    return [z] if z.imag == 0 else [z, np.conj(z)]


@pytest.mark.parametrize("multipliers", [
    [0.6 + 0.5j, -0.3 + 0j, 0.2 + 0.1j],  # stable
    [-0.34 + 0.98j, 0.5 + 0j, 1.08 + 0j],  # unstable: a pair at |Λ| = 1.04 and a real 1.08
])
def test_identify_linear_system_exactly(multipliers):
    sim = random_system(multipliers, m=2, c=2, p=1)
    ident = identify(sim, amplitude=0.1, observer_order=4, seed=3)
    truth = np.concatenate([pair(z) for z in multipliers])
    assert ident.order == truth.size
    for z in truth:
        assert np.min(np.abs(ident.multipliers - z)) < 1e-8
    # Markov parameters of the increments: D = [K; S Γ], C A^{k-1} B = [H; S Φ] Φ^{k-1} Γ
    Cz = np.vstack([sim.H, sim.S @ sim.phi])
    Dz = np.vstack([sim.K, sim.S @ sim.gam])
    np.testing.assert_allclose(ident.D, Dz, atol=1e-9)
    mk = ident.markov
    for k in range(1, 8):
        true = Cz @ np.linalg.matrix_power(sim.phi, k - 1) @ sim.gam
        np.testing.assert_allclose(mk[k], true, atol=1e-8 * max(1, np.abs(true).max()))
    assert ident.prediction_error < 1e-8
    assert ident.periods == 1 + -(-5 * required_samples(2, 3, 4) // 4) + 2


def test_black_box_trims_an_unstable_linear_system_from_outputs():
    sim = random_system([-0.34 + 0.98j, 0.5 + 0j, 1.08 + 0j], m=2, c=2, seed=4)
    res = trim_black_box(sim, amplitude=0.01, observer_order=4, tol=1e-10, max_periods=600)
    assert res.converged
    np.testing.assert_allclose(res.controls, sim.trim_solution(), atol=1e-9)
    # the hidden state is periodic too
    x = sim.x.copy()
    sim.advance(res.controls)
    assert np.max(np.abs(sim.x - x)) < 1e-8
    assert res.periods_identify > 0 and res.periods_flown == res.iterations


@pytest.mark.parametrize("source", ["experiment", "loop"])
def test_reidentification_when_the_prediction_error_grows(source):
    sim = random_system([0.6 + 0.3j, -0.4 + 0j], m=2, c=2, seed=5)
    gam0, K0 = sim.gam.copy(), sim.K.copy()
    calls = {"n": 0}
    advance0 = sim.advance

    def drifting(controls):
        calls["n"] += 1
        if calls["n"] == 40:  # the plant changes under the loop: the control effect drops
            sim.gam, sim.K = 0.3 * gam0, 0.3 * K0
        return advance0(controls)

    sim.advance = drifting
    res = trim_black_box(sim, amplitude=0.01, observer_order=3, tol=1e-10, max_periods=400,
                         reidentify_from=source, reidentify_threshold=0.2)
    assert calls["n"] > 40  # the change happened while flying
    assert res.reidentifications >= 1
    assert res.converged
    np.testing.assert_allclose(res.controls, sim.trim_solution(), atol=1e-8)


def test_pulse_identification_exact_on_an_unstable_linear_system():
    """Pulses from one saved state: the free response (here growing, |Λ| = 1.08) cancels in
    the differences, and the Markov parameters come out exactly."""
    sim = random_system([-0.34 + 0.98j, 0.5 + 0j, 1.08 + 0j], m=2, c=2, p=1, seed=6)
    sim.x = sim.x * 100  # a large transient under way
    ident = identify_pulses(sim, amplitude=0.1, hankel=4, threshold=1e-10)
    truth = np.concatenate([pair(z) for z in [-0.34 + 0.98j, 0.5 + 0j, 1.08 + 0j]])
    assert ident.order == truth.size
    for z in truth:
        assert np.min(np.abs(ident.multipliers - z)) < 1e-8
    Cz = np.vstack([sim.H, sim.S @ sim.phi])
    for k in range(1, 10):
        true = Cz @ np.linalg.matrix_power(sim.phi, k - 1) @ sim.gam
        np.testing.assert_allclose(ident.markov[k], true, atol=1e-8 * max(1, np.abs(true).max()))
    assert ident.periods == 1 + 3 * 9
    # the simulator is back at the saved state, and the estimated hidden increment predicts the
    # next measured increment with the controls held
    before = np.concatenate([ident.last_error, ident.last_output])
    g, y = sim.advance(ident.controls)
    w = np.concatenate([g - sim.targets, y]) - before
    np.testing.assert_allclose(w, ident.C @ ident.state_prediction, rtol=1e-8)


def test_identify_errors_name_the_problem():
    sim = random_system([0.5 + 0j], m=1, c=1)
    with pytest.raises(InputError, match="too few"):
        identify(sim, periods=3, observer_order=2)
    with pytest.raises(InputError, match="x0"):
        identify(sim, x0=[0.0])
    with pytest.raises(InputError, match="amplitude"):
        identify(sim, amplitude=-1.0)
    sim.constraint_names, sim.targets, sim.H, sim.K = [], np.zeros(0), np.zeros((0, 1)), np.zeros(
        (0, 1))
    with pytest.raises(InputError, match="measured quantities"):
        identify(sim)
    with pytest.raises(InputError, match="reidentify_from"):
        trim_black_box(random_system([0.5 + 0j], m=1, c=1), reidentify_from="nowhere")
    with pytest.raises(InputError, match="method"):
        trim_black_box(random_system([0.5 + 0j], m=1, c=1), method="guess")
    nosave = random_system([0.5 + 0j], m=1, c=1)
    nosave.save = nosave.restore = None
    with pytest.raises(InputError, match="save"):
        identify_pulses(nosave)


# --- case a: flap-lag-torsion case 1 through Simulator.from_model(m, outputs=[]) --------------

@pytest.fixture(scope="module")
def case1():
    m = rotortrim.models.get("flap-lag-torsion")
    full = rotortrim.trim(m, tol=1e-8, max_periods=200)
    return m, full


def test_case_a_black_box_trim_matches_full_state(case1):
    m, full = case1
    sim = Simulator.from_model(m, outputs=[])
    res = trim_black_box(sim, tol=1e-8, max_periods=200)
    assert res.converged and full.converged
    assert np.max(np.abs(res.controls - full.controls)) < 1e-6
    # the identification replaces the full-state Jacobian: 2(n + m) periods by central
    # differences; the target is fewer periods in total
    n, mm = m.n_states, m.n_controls
    total_full = full.iterations + 2 * (n + mm)
    assert res.periods_identify + res.periods_flown < total_full
    # the trim errors the loop measured are the simulator's: one more period at the final
    # controls from where the simulation is gives the same small error
    g, _ = sim.advance(res.controls)
    assert np.max(np.abs(g - m.targets)) < 1e-7


def test_case_a_multipliers_match_floquet_of_the_trimmed_orbit(case1):
    m, full = case1
    sim = Simulator.from_model(m, outputs=[], x0=full.x0)
    ident = identify(sim, controls0=full.controls, amplitude=1e-7, observer_order=2)
    truth = full.floquet.multipliers
    assert ident.order >= 2
    for z in ident.multipliers:
        assert np.min(np.abs(truth - z)) < 1e-3, (z, truth)
    assert ident.prediction_error < 1e-3


# --- case b: the unstable rotor (case 3) from the trim errors alone ---------------------------

def test_case_b_unstable_rotor_local_trim_from_trim_errors():
    """Case 3 (lag multipliers |Λ| = 1.0375) from the trim errors alone, *locally*: started on
    the trimmed orbit with every control 1e-3 rad off. From Θ = 0 the black-box loop does not
    converge (docs/black_box.md, "Limits": measured there)."""
    m = rotortrim.models.get("flap-lag-torsion", omega_zeta=0.70, mu=0.4, dpl=-0.01)
    newton = rotortrim.trim(m, method="newton", tol=1e-11)
    assert newton.floquet.spectral_radius > 1.03  # the orbit is unstable
    sim = Simulator.from_model(m, outputs=[], x0=newton.x0)
    res = trim_black_box(sim, controls0=newton.controls + 1e-3, amplitude=1e-6, observer_order=3,
                         tol=1e-7, max_periods=400, reidentify=False)
    assert res.converged
    assert np.max(np.abs(res.controls - newton.controls)) < 1e-6
    # the identification saw the unstable lag pair
    lag = newton.floquet.multipliers[0]
    assert np.min(np.abs(res.identification.multipliers - lag)) < 1e-2


def test_case_b_unstable_rotor_from_its_theta0_orbit_by_pulses():
    """Case 3 from the trim errors alone, started on the (unstable, |Λ| = 1.038) periodic orbit
    at Θ = 0, with pulse identification from saved states and re-identification when the loop
    stalls. (From x0 = 0 it still diverges: docs/black_box.md.)"""
    m = rotortrim.models.get("flap-lag-torsion", omega_zeta=0.70, mu=0.4, dpl=-0.01)
    newton = rotortrim.trim(m, method="newton", tol=1e-11)
    x0 = rotortrim.periodic_orbit(m, np.zeros(3))
    assert rotortrim.floquet(m, controls=np.zeros(3), x0=x0).spectral_radius > 1.03
    sim = Simulator.from_model(m, outputs=[], x0=x0)
    res = trim_black_box(sim, method="pulses", amplitude=1e-6, observer_order=3, tol=1e-7,
                         max_periods=800)
    assert res.converged
    assert np.max(np.abs(res.controls - newton.controls)) < 1e-6
    assert res.reidentifications >= 1


def test_scheduled_pulse_reidentification_on_a_linear_system():
    sim = random_system([0.6 + 0.3j, -0.4 + 0j], m=2, c=2, seed=7)
    res = trim_black_box(sim, method="pulses", amplitude=0.01, observer_order=3, tol=1e-10,
                         max_periods=300, reidentify_every=3)
    assert res.converged and res.reidentifications >= 1
    np.testing.assert_allclose(res.controls, sim.trim_solution(), atol=1e-8)
    # every re-identification costs (m + 1)(2·3 + 1) periods from a saved state
    assert res.periods_identify == 1 + 21 * (1 + res.reidentifications)


# --- case b from a cold start: receding horizon on measured step responses -------------------

@pytest.mark.parametrize("workers", [1, 2])
def test_step_responses_exact_on_an_unstable_linear_system(workers):
    """The measured free response and step responses equal the closed forms of the linear
    system (e_k = H x_k + K Θ + h), the simulator is back where it was, and threads on clones
    give the same numbers as the sequential runs."""
    sim = random_system([-0.34 + 0.98j, 1.08 + 0j, 0.5 + 0j], m=2, c=2, p=1, seed=8)
    sim.x = sim.x * 50
    x_start = sim.x.copy()
    theta = np.array([0.3, -0.2])
    N, M = 6, 3
    resp = step_responses(sim, theta, horizon=N, moves=M, amplitude=0.1, workers=workers)
    np.testing.assert_array_equal(sim.x, x_start)
    assert resp.periods == N + 2 * (N + N - 1 + N - 2)
    x = x_start.copy()
    for k in range(N):
        g = sim.H @ x + sim.K @ theta + sim.h
        x = sim.phi @ x + sim.gam @ theta + sim.f
        np.testing.assert_allclose(resp.free[k], np.concatenate([g - sim.targets, sim.S @ x]),
                                   rtol=1e-10, atol=1e-10)
    for j in range(M):
        for k in range(N):
            if k < j:
                assert not resp.steps[j, k].any()
                continue
            # a step at period j: x_i moves by sum_{l<i-j} phi^l gam for i > j
            dx = sum((np.linalg.matrix_power(sim.phi, ell) @ sim.gam for ell in range(k - j)),
                     np.zeros_like(sim.gam))
            de = sim.H @ dx + sim.K
            dy = sim.S @ (sim.phi @ dx + sim.gam)
            np.testing.assert_allclose(resp.steps[j, k], np.vstack([de, dy]), rtol=1e-7,
                                       atol=1e-7)


def test_model_simulator_clone_is_independent():
    m = rotortrim.models.get("flap-lag-torsion")
    sim = ModelSimulator(m, outputs=["beta"], x0=np.full(m.n_states, 1e-3))
    token = sim.save()
    twin = sim.clone()
    g1, y1 = twin.advance(np.full(3, 0.01))
    np.testing.assert_array_equal(sim.x, np.full(m.n_states, 1e-3))  # the original did not move
    g0, y0 = sim.advance(np.full(3, 0.01))
    np.testing.assert_array_equal(g0, g1)
    np.testing.assert_array_equal(y0, y1)
    twin.restore(token)  # tokens are portable between a simulator and its clones
    np.testing.assert_array_equal(twin.x, np.full(m.n_states, 1e-3))


def test_predictive_trim_of_an_unstable_linear_system():
    sim = random_system([-0.34 + 0.98j, 1.08 + 0j, 0.5 + 0j], m=2, c=2, seed=9)
    # three unstable directions and c = 2 trim errors: the plan needs M·m ≥ 3 + 2 moves
    res = trim_black_box(sim, method="predictive", amplitude=0.01, tol=1e-10, max_step=None,
                         moves=4, max_periods=200)
    assert res.converged
    np.testing.assert_allclose(res.controls, sim.trim_solution(), atol=1e-8)
    x = sim.x.copy()
    sim.advance(res.controls)
    assert np.max(np.abs(sim.x - x)) < 1e-8  # the hidden state is on the (unstable) fixed point
    per = 30 + 2 * (30 + 29 + 28 + 27)
    assert res.periods_identify == (res.periods_flown + 1) * per


def test_predictive_needs_save_restore():
    nosave = random_system([0.5 + 0j], m=1, c=1)
    nosave.save = nosave.restore = None
    with pytest.raises(InputError, match="save"):
        trim_black_box(nosave, method="predictive")
    with pytest.raises(InputError, match="moves"):
        step_responses(random_system([0.5 + 0j], m=1, c=1), [0.0], horizon=2, moves=3)


def test_case_b_unstable_rotor_from_zero_by_receding_horizon():
    """Case 3 (the lag pair at |Λ| = 1.038 on the trimmed orbit) from Θ = 0, x0 = 0, from the
    trim errors alone: ``method="predictive"`` measures the free and step responses along the
    actual (growing, changing) transient from a saved state every period and flies the first
    move of a plan weighted by the prescribed rate."""
    m = rotortrim.models.flap_lag_torsion(omega_zeta=0.7, mu=0.4, dpl=-0.01)
    newton = rotortrim.trim(m, method="newton", tol=1e-10)
    assert newton.floquet.spectral_radius > 1.03  # the orbit is unstable
    sim = Simulator.from_model(m, outputs=[])
    res = trim_black_box(sim, method="predictive", tol=1e-6, max_periods=100)
    assert res.converged
    assert np.max(np.abs(res.controls - newton.controls)) < 1e-6
    # the hidden state is on the unstable trimmed orbit (the full-state truth)
    assert np.max(np.abs(sim.x - newton.x0)) < 1e-4
    # the trim errors the loop reports are the simulator's: one more period from where it is
    g, _ = sim.advance(res.controls)
    assert np.max(np.abs(g - m.targets)) < 1e-6
    assert res.periods_identify == (res.periods_flown + 1) * (30 + 3 * (30 + 29))


def test_case_b_default_route_trims_the_unstable_rotor_from_a_cold_start():
    """Case 3 from Θ = 0, x0 = 0, the trim errors alone, default options: the OKID/ERA loop
    diverges (the start-up transient grows through its experiment), the simulator is restored to
    the saved start and the predictive route trims it; the failed attempt's periods are counted."""
    m = rotortrim.models.get("flap-lag-torsion", omega_zeta=0.70, mu=0.4, dpl=-0.01)
    newton = rotortrim.trim(m, method="newton", tol=1e-11)
    sim = Simulator.from_model(m, outputs=[])
    res = rotortrim.trim(sim)
    assert res.converged
    assert np.max(np.abs(res.controls - newton.controls)) < 1e-6
    first = res.extra["first_route"]
    assert res.extra["route"] == "okid, then predictive" and first["periods"] > 0
    assert "diverged" in first["failed"] or "not converged" in first["failed"]
    # every period the simulator ran is accounted for (a period that diverged counts as spent;
    # the adapter counts only the periods it completed)
    diverged = "diverged" in first["failed"]
    assert sim.periods_run + diverged == res.periods_identify + res.periods_flown
