"""Hammond's ground-resonance model: the Coleman constant-coefficient check, blade-passage
sampling, the right-hand side against the equations of docs/models.md §2, the multiblade
transformation, Deutsch's criterion, mode labels, parameter validation and the instability band.

``rotortrim.mbc`` computes with the core; ``gr_oracle`` (tests/gr_oracle.py) is an independent
NumPy assembly and RK4 of the same equations that the core is compared against.
"""

from __future__ import annotations

import gr_oracle
import numpy as np
import pytest
import rotortrim
import scipy.linalg
from rotortrim import mbc
from scipy.optimize import linear_sum_assignment


def set_distance(a, b) -> float:
    """Largest distance between two multisets of complex numbers under the best pairing."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    cost = np.abs(a[:, None] - b[None, :])
    i, j = linear_sum_assignment(cost)
    return float(cost[i, j].max())


COLEMAN_CASES = [
    {},
    {"Omega": 15.0},
    {"Omega": 40.0},
    {"N": 3},
    {"N": 5, "Omega": 20.0},
    {"N": 6, "k_xi": 2e5, "h": 1.8},
]


@pytest.mark.parametrize("params", COLEMAN_CASES)
def test_floquet_multipliers_equal_the_multiblade_model(params):
    """All dampers working: the monodromy is T(0) e^{A T} T(0)⁻¹ (Coleman), so the multipliers
    are exp(T eig A), collective/differential (and n ≥ 2 cyclic) lag included, and the Floquet
    eigenvectors mapped to MBC coordinates are eigenvectors of e^{A T}."""
    p = {**params, "inoperative": 0}
    res = rotortrim.floquet(rotortrim.models.ground_resonance(**p))
    mm = mbc.multiblade_model(**p)
    period = 2 * np.pi / mm.params["Omega"]
    assert set_distance(res.multipliers, np.exp(period * mm.eigvals())) < 1e-6
    mods = np.abs(res.multipliers)
    assert np.all(np.diff(mods) <= 1e-12), "multipliers sorted by modulus, largest first"

    E = scipy.linalg.expm(mm.A * period)
    Z = mbc.model_to_mbc(res.eigenvectors, 0.0, **p)
    for k in _simple(res.multipliers):
        z, mu = Z[:, k], res.multipliers[k]
        assert np.linalg.norm(E @ z - mu * z) < 1e-6 * np.linalg.norm(z)


def _simple(mu, sep=1e-6):
    """Indices of the multipliers that are not repeated (collective and differential lag share
    theirs)."""
    d = np.abs(np.asarray(mu)[:, None] - np.asarray(mu)[None, :]) + np.eye(len(mu))
    return [k for k in range(len(mu)) if d[k].min() > sep]


def test_floquet_eigenvectors_of_the_repeated_lag_multiplier():
    """faer 0.24's Mat::eigen returns, for a repeated multiplier, a second vector that is not an
    eigenvector; floquet.rs repairs such clusters from the null space of Φ − λI."""
    res = rotortrim.floquet(rotortrim.models.ground_resonance(inoperative=0))
    phi, mu, v = res.monodromy, res.multipliers, res.eigenvectors
    assert len(_simple(mu)) < len(mu)  # the collective/differential double multiplier
    for k in range(len(mu)):
        assert np.linalg.norm(phi @ v[:, k] - mu[k] * v[:, k]) < 1e-8 * np.linalg.norm(v[:, k])


def test_multiblade_model_has_the_isolated_blade_roots_for_reactionless_lag():
    mm = mbc.multiblade_model(N=6, inoperative=0)
    p = mm.params
    k_xi = p["k_xi"] + p["e"] * p["S_b"] * p["Omega"] ** 2
    root = np.roots([p["I_b"], p["c_xi"], k_xi])
    lam = mm.eigvals()
    # collective, differential, and the n = 2 pair are blade-only; collective and differential
    # share the isolated-blade roots
    for r in root:
        assert np.sum(np.abs(lam - r) < 1e-8 * abs(r)) == 2


@pytest.mark.parametrize("N", [3, 4, 5])
def test_revolution_multipliers_are_nth_powers_of_passage_multipliers(N):
    m = rotortrim.models.ground_resonance(N=N, inoperative=0)
    rev = rotortrim.floquet(m)
    passage = rotortrim.floquet(m, samples_per_period=N)
    assert len(passage.multipliers) == 2 * N + 4
    assert set_distance(rev.multipliers, passage.multipliers**N) < 1e-8


@pytest.mark.parametrize(
    "params", [{}, {"Omega": 5.0}, {"Omega": 10.0}, {"N": 3, "Omega": 20.0}, {"N": 7, "h": 0.3}]
)
def test_model_metadata_and_default_steps(params):
    """The NumPy oracle uses the Rust model's step rule (docs/ground_resonance.md)."""
    m = rotortrim.models.ground_resonance(**params)
    p = {**mbc.DEFAULTS, **params}
    assert m.default_steps_per_period == gr_oracle.default_steps_per_period(**params)
    assert mbc.default_steps_per_period(**params) == m.default_steps_per_period
    assert m.default_steps_per_period % (8 * p["N"]) == 0
    assert m.period == pytest.approx(2 * np.pi / p["Omega"])
    assert (m.n_states, m.n_controls, m.n_constraints) == (2 * p["N"] + 4, 1, 0)
    assert m.passages_per_period == 1  # a damper is off by default
    assert rotortrim.models.ground_resonance(**params, inoperative=0).passages_per_period == p["N"]


def test_passage_sampling_needs_every_damper():
    m = rotortrim.models.ground_resonance(inoperative=2)
    with pytest.raises(ValueError, match="samples_per_period"):
        rotortrim.floquet(m, samples_per_period=4)


def test_multipliers_do_not_depend_on_the_hub_height():
    """h only rescales pitch and roll (x = h·pitch, y = −h·roll)."""
    a = rotortrim.floquet(rotortrim.models.ground_resonance(h=1.0)).multipliers
    b = rotortrim.floquet(rotortrim.models.ground_resonance(h=2.5)).multipliers
    assert set_distance(a, b) < 1e-8


def reference_rhs(t, x, moment, p):
    """x' from the force equations of docs/models.md §2 in hub coordinates (x, y), assembled
    independently of the model: unknowns (ξ̈_1..ξ̈_N, ẍ, ÿ), ψ_k = Ωt + 2π(k−1)/N,
    pitch = x/h, roll = −y/h, F_x = 0, F_y = −M/h."""
    n = int(p["N"])
    om, h, sb = p["Omega"], p["h"], p["S_b"]
    xi, pitch, roll = x[:n], x[n], x[n + 1]
    xi_d, pitch_d, roll_d = x[n + 2 : 2 * n + 2], x[2 * n + 2], x[2 * n + 3]
    hx, hy, hx_d, hy_d = h * pitch, -h * roll, h * pitch_d, -h * roll_d
    psi = om * t + 2 * np.pi * np.arange(n) / n
    s, c = np.sin(psi), np.cos(psi)
    cd = np.full(n, p["c_xi"])
    if p["inoperative"]:
        cd[int(p["inoperative"]) - 1] = 0.0
    A = np.zeros((n + 2, n + 2))
    b = np.zeros(n + 2)
    # blade k: I_b ξ̈ + c ξ̇ + (k_ξ + e S_b Ω²) ξ + S_b(−sinψ ẍ + cosψ ÿ) = 0
    A[:n, :n] = p["I_b"] * np.eye(n)
    A[:n, n], A[:n, n + 1] = -sb * s, sb * c
    b[:n] = -cd * xi_d - (p["k_xi"] + p["e"] * sb * om**2) * xi
    # hub x: M_x ẍ + c_x ẋ + k_x x + S_b Σ d²/dt²(−sinψ ξ) = 0
    A[n, :n], A[n, n] = -sb * s, p["m_x"] + n * p["m_b"]
    b[n] = -p["c_x"] * hx_d - p["k_x"] * hx + sb * np.sum(2 * om * c * xi_d - om**2 * s * xi)
    # hub y: M_y ÿ + c_y ẏ + k_y y + S_b Σ d²/dt²(cosψ ξ) = −M/h
    A[n + 1, :n], A[n + 1, n + 1] = sb * c, p["m_y"] + n * p["m_b"]
    b[n + 1] = (
        -p["c_y"] * hy_d
        - p["k_y"] * hy
        - moment / h
        - sb * np.sum(-2 * om * s * xi_d - om**2 * c * xi)
    )
    acc = np.linalg.solve(A, b)
    return np.concatenate([xi_d, [pitch_d, roll_d], acc[:n], [acc[n] / h, -acc[n + 1] / h]])


@pytest.mark.parametrize(
    "params",
    [
        {},
        {"N": 3, "inoperative": 0, "h": 1.7, "k_xi": 3e5},
        {"N": 5, "inoperative": 3, "h": 0.4},
        {"N": 8, "inoperative": 8, "Omega": 35.0},
    ],
)
def test_rhs_matches_independent_assembly(params):
    rng = np.random.default_rng(20260401)
    m = rotortrim.models.get("ground-resonance", **params)
    p = {**mbc.DEFAULTS, **params}
    n = int(p["N"])
    assert m.state_names == (
        [f"xi{k}" for k in range(1, n + 1)]
        + ["pitch", "roll"]
        + [f"xi{k}_dot" for k in range(1, n + 1)]
        + ["pitch_dot", "roll_dot"]
    )
    for _ in range(25):
        t = rng.uniform(-1.0, 3.0)
        x = rng.normal(size=2 * n + 4) * np.r_[np.full(n + 2, 0.1), np.full(n + 2, 3.0)]
        moment = rng.normal() * 1e4
        got = np.asarray(m.rhs(t, x, np.array([moment])))
        want = reference_rhs(t, x, moment, p)
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10 * np.abs(want).max())


@pytest.mark.parametrize(
    "bad, name",
    [
        ({"m_b": -1.0}, "m_b"),
        ({"m_x": -10.0}, "m_x"),
        ({"I_b": -5.0}, "I_b"),
        ({"N": 9}, "N"),
        ({"N": 2.5}, "N"),
        ({"N": 3, "inoperative": 4}, "inoperative"),
        ({"c_xi": -1.0}, "c_xi"),
    ],
)
def test_invalid_parameters_raise_value_errors_naming_them(bad, name):
    with pytest.raises(ValueError, match=name):
        rotortrim.models.ground_resonance(**bad)
    with pytest.raises(ValueError):
        mbc.multiblade_model(**bad)


def test_unknown_parameter_is_rejected():
    with pytest.raises(ValueError, match="c_xi"):  # the message lists the valid names
        rotortrim.models.get("ground-resonance", c_zeta=1.0)


@pytest.mark.parametrize("N", [3, 4, 5, 6])
def test_mbc_transformation_turns_the_rotating_system_constant(N):
    """A_mbc = T⁻¹(A_rot T − Ṫ) and B_mbc = T⁻¹ B_rot at any t (Ṫ by central differences)."""
    p = {"N": N, "inoperative": 0, "Omega": 23.0}
    mm = mbc.multiblade_model(**p)
    d = 1e-6
    for t in (0.0, 0.0137, 0.21):
        T = mbc.state_transformation(t, **p)
        Td = (mbc.state_transformation(t + d, **p) - mbc.state_transformation(t - d, **p)) / (2 * d)
        A, B = mbc.first_order_matrices(t, **p)
        np.testing.assert_allclose(
            np.linalg.solve(T, A @ T - Td), mm.A, atol=1e-6 * np.abs(mm.A).max()
        )
        np.testing.assert_allclose(np.linalg.solve(T, B), mm.B, atol=1e-12 * np.abs(mm.B).max())


def test_mbc_round_trips():
    rng = np.random.default_rng(7)
    for N in (3, 4, 5, 8):
        xi, xi_d = rng.normal(size=N), rng.normal(size=N)
        psi = rng.uniform(0, 2 * np.pi)
        q, q_d = mbc.to_multiblade(xi, psi, xi_d, Omega=27.0)
        back, back_d = mbc.from_multiblade(q, psi, q_d, Omega=27.0)
        np.testing.assert_allclose(back, xi, atol=1e-13)
        np.testing.assert_allclose(back_d, xi_d, atol=1e-13)
        x = rng.normal(size=(2 * N + 4, 3))
        np.testing.assert_allclose(
            mbc.mbc_to_model(mbc.model_to_mbc(x, 0.3, N=N), 0.3, N=N), x, atol=1e-12
        )
    # a pure cyclic cosine: ξ_k = cos ψ_k
    q = mbc.to_multiblade(np.cos(mbc.azimuths(0.05, 4, 27.0)), 27.0 * 0.05)
    np.testing.assert_allclose(q, [0.0, 1.0, 0.0, 0.0], atol=1e-14)


def _largest_growth(**params) -> float:
    return float(np.max(mbc.multiblade_model(**params).eigvals().real))


@pytest.mark.parametrize("direction, extra", [("roll", {}), ("pitch", {"c_y": 20 * 25539.35})])
def test_deutsch_criterion_brackets_the_multiblade_stability_boundary(direction, extra):
    """Half Deutsch's damping: unstable near the coalescence Ω(1 − ν) = ω; twice it: stable."""
    d = mbc.deutsch_criterion(**extra)
    entry = d[direction]
    assert entry["sufficient"] == (entry["actual"] >= entry["required"])
    om_star = entry["omega"] / (1 - d["nu"])
    speeds = np.linspace(0.8 * om_star, 1.2 * om_star, 41)
    low = max(_largest_growth(Omega=o, c_xi=0.5 * entry["required"], **extra) for o in speeds)
    high = max(_largest_growth(Omega=o, c_xi=2.0 * entry["required"], **extra) for o in speeds)
    assert low > 0 > high


def test_deutsch_at_defaults_is_satisfied_and_matches_the_formula():
    d = mbc.deutsch_criterion()
    p = mbc.DEFAULTS
    nu = np.sqrt(p["e"] * p["S_b"] / p["I_b"])
    assert d["nu"] == pytest.approx(nu)
    w2 = p["k_y"] / (p["m_y"] + 4 * p["m_b"])
    assert d["roll"]["required"] == pytest.approx((1 - nu) / nu * p["S_b"] ** 2 * w2 / p["c_y"])
    assert d["roll"]["sufficient"] and d["pitch"]["sufficient"]


def test_mode_labels_of_the_multiblade_model():
    p = {"inoperative": 0}
    mm = mbc.multiblade_model(**p)
    lam, vec = np.linalg.eig(mm.A)
    labels = mbc.label_modes(vec, lam, **p)
    counts = {lab: labels.count(lab) for lab in set(labels)}
    assert counts["regressing lag"] == counts["advancing lag"] == 2
    assert counts["body pitch"] == counts["body roll"] == 2
    om = mm.params["Omega"]
    reg = [abs(z.imag) for z, lab in zip(lam, labels) if lab == "regressing lag"]
    adv = [abs(z.imag) for z, lab in zip(lam, labels) if lab == "advancing lag"]
    assert max(reg) < om < min(adv)
    # the estimate from the vectors alone gives the same labels
    assert mbc.label_modes(vec, **p) == labels


def test_one_inoperative_damper_destabilizes_the_regressing_lag_mode():
    res = rotortrim.floquet(rotortrim.models.ground_resonance())  # inoperative=1, Ω = 27 rad/s
    assert np.abs(res.multipliers[0]) > 1.0
    labels = mbc.label_model_modes(res.eigenvectors, 0.0, multipliers=res.multipliers)
    assert labels[0] == labels[1] == "regressing lag"
    intact = rotortrim.floquet(rotortrim.models.ground_resonance(inoperative=0))
    assert np.abs(intact.multipliers[0]) < 1.0


@pytest.mark.slow
def test_instability_band_from_rust_agrees_with_the_numpy_oracle():
    def rust(**params):
        return rotortrim.floquet(rotortrim.models.ground_resonance(**params)).multipliers

    fast = mbc.instability_band(18.0, 36.0, 10, 1e-4, floquet=rust)
    ref = mbc.instability_band(18.0, 36.0, 10, 1e-4, floquet=gr_oracle.multipliers)
    default = mbc.instability_band(18.0, 36.0, 10, 1e-4)  # the core's monodromy
    assert len(fast["bands"]) == len(ref["bands"]) == len(default["bands"]) == 1
    (a, b), (c, d) = fast["bands"][0], ref["bands"][0]
    assert a < 27.0 < b
    assert abs(a - c) < 2e-4 and abs(b - d) < 2e-4
    (e, f) = default["bands"][0]
    assert abs(a - e) < 2e-4 and abs(b - f) < 2e-4
    # the edges are where the spectral radius crosses 1
    for edge, sign in ((a, -1), (b, 1)):
        assert (
            np.max(np.abs(rust(Omega=edge + sign * 1e-3)))
            < 1.0
            < np.max(np.abs(rust(Omega=edge - sign * 1e-3)))
        )


def test_instability_band_of_a_given_model():
    """``model=`` sets the other parameters: with every damper working the default rotor has
    no band near 27 rad/s, and the scan is the core's spectral radius at each Ω."""
    intact = rotortrim.models.ground_resonance(inoperative=0)
    band = mbc.instability_band(24.0, 30.0, 4, 1e-2, model=intact)
    assert band["bands"] == []
    oms, rho = band["scan"]
    for om, r in zip(oms, rho):
        want = rotortrim.floquet(rotortrim.models.ground_resonance(inoperative=0, Omega=om))
        assert r == pytest.approx(want.spectral_radius, rel=1e-9)
        assert r < 1.0


@pytest.mark.parametrize(
    "params", [{}, {"N": 3, "inoperative": 0, "h": 1.7, "k_xi": 3e5}, {"N": 6, "Omega": 35.0}]
)
def test_core_matrices_equal_the_numpy_oracle(params):
    """A(t), B(t) read from the core's right-hand side are the oracle's M⁻¹K, M⁻¹C, M⁻¹F form."""
    for t in (0.0, 0.0137, 0.21):
        A, B = mbc.first_order_matrices(t, **params)
        A_ref, B_ref = gr_oracle.first_order_matrices(t, **params)
        np.testing.assert_allclose(A, A_ref, rtol=0, atol=1e-12 * np.abs(A_ref).max())
        np.testing.assert_allclose(B, B_ref, rtol=0, atol=1e-12 * np.abs(B_ref).max())


@pytest.mark.parametrize(
    "params, samples", [({}, 1), ({"inoperative": 0}, 4), ({"N": 3, "inoperative": 0}, 3)]
)
def test_core_monodromy_equals_the_numpy_rk4_oracle(params, samples):
    """The same RK4 at the same steps: the core's exact tangent of the period map and the
    oracle's matrix RK4 agree to rounding, per revolution and per blade passage (relabelled)."""
    phi = mbc.monodromy(samples_per_period=samples, **params)
    ref = gr_oracle.monodromy(samples_per_period=samples, **params)
    np.testing.assert_allclose(phi, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    assert mbc.spectral_radius(**params) == pytest.approx(
        mbc.spectral_radius(gr_oracle.multipliers, **params), rel=1e-9)


def test_defaults_are_the_core_model_catalogue():
    """One parameter table: mbc.DEFAULTS are the defaults of the core's catalogue entry, and a
    given model's parameters replace them."""
    name = rotortrim.models.ground_resonance().name
    (info,) = [m for m in rotortrim.models.catalogue() if m.name == name]
    assert mbc.DEFAULTS == {p.name: p.default for p in info.parameters}
    m = rotortrim.models.ground_resonance(N=5, c_xi=3000.0)
    assert mbc.resolve({}, model=m) == {**mbc.DEFAULTS, "N": 5, "c_xi": 3000.0}
    assert mbc.resolve({"Omega": 20.0}, model=m)["Omega"] == 20.0
    A, B = mbc.first_order_matrices(0.1, model=m)
    assert A.shape == (14, 14) and B.shape == (14, 1)
    with pytest.raises(rotortrim.InputError, match="N >= 3"):
        mbc.resolve({"N": 2}, need_mbc=True)
