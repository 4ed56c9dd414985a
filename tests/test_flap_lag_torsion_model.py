"""The `flap-lag-torsion` model: the Rust right-hand side and constraint integrands against the
SymPy derivation (tools/derive_flap_lag_torsion.py) at random states, controls, azimuths and
parameter sets, and the derivation itself against the classic flap equation and the hover
closed forms.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import rotortrim
import sympy as sp

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def derivation():
    path = ROOT / "tools" / "derive_flap_lag_torsion.py"
    spec = importlib.util.spec_from_file_location("derive_flap_lag_torsion", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def lambdified(derivation):
    d = derivation
    args = (d.PSI, *d.STATES, *d.CONTROLS, *d.PARAMS)
    rhs = sp.lambdify(args, d.first_order_rhs(), "math")
    cons = {v: sp.lambdify(args, d.constraint_integrands(v), "math") for v in ("coning", "thrust")}
    return rhs, cons


def random_parameters(rng) -> dict[str, float]:
    """A parameter set inside the physical ranges (lam given or left to momentum theory)."""
    p = {
        "b": rng.uniform(0.0, 0.3),
        "cd_over_a": rng.uniform(0.0, 0.01),
        "dpl": rng.uniform(-0.1, 0.5),
        "P": rng.uniform(1.0, 1.5),
        "gamma": rng.uniform(2.0, 12.0),
        "mu": rng.uniform(0.0, 0.5),
        "omega_zeta": rng.uniform(0.2, 1.5),
        "omega_theta": rng.uniform(5.0, 20.0),
        "J_theta": rng.uniform(0.005, 0.05),
        "CT": rng.uniform(0.001, 0.01),
        "sigma": rng.uniform(0.05, 0.15),
        "alpha_s": rng.uniform(-0.1, 0.1),
    }
    p["J_zeta"] = 1.0 + p["J_theta"] + rng.uniform(-0.02, 0.0)
    if rng.uniform() < 0.5:
        p["lam"] = rng.uniform(-0.02, 0.08)
    return p


def values(model, derivation, psi, x, theta):
    """Arguments of the lambdified functions; the SymPy symbols carry the public names, and the
    model's parameters include the derived lam."""
    pv = model.parameters
    return (psi, *x, *theta, *[pv[s.name] for s in derivation.PARAMS])


CASES = [pytest.param(seed, id=f"seed{seed}") for seed in range(8)]


@pytest.mark.parametrize("seed", CASES)
def test_rhs_matches_sympy(seed, derivation, lambdified):
    rng = np.random.default_rng(seed)
    params = random_parameters(rng) if seed else {}
    m = rotortrim.models.get("flap-lag-torsion", **params)
    rhs, _ = lambdified
    for _ in range(25):
        psi = rng.uniform(-7.0, 14.0)
        x = rng.uniform(-0.3, 0.3, 6) * np.array([1, 1, 1, 1, 1, 3])
        theta = rng.uniform(-0.2, 0.2, 3)
        got = m.rhs(psi, x, theta)
        want = np.array(rhs(*values(m, derivation, psi, x, theta)), dtype=float)
        scale = 1.0 + np.abs(want).max()
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-13 * scale)


@pytest.mark.parametrize("variant", ["coning", "thrust"])
@pytest.mark.parametrize("seed", CASES)
def test_constraint_integrands_match_sympy(variant, seed, derivation, lambdified):
    rng = np.random.default_rng(100 + seed)
    params = random_parameters(rng) if seed else {}
    m = rotortrim.models.get("flap-lag-torsion", constraints=variant, **params)
    _, cons = lambdified
    for _ in range(25):
        psi = rng.uniform(-7.0, 14.0)
        x = rng.uniform(-0.3, 0.3, 6)
        theta = rng.uniform(-0.2, 0.2, 3)
        got = m.constraint_integrands(psi, x, theta)
        want = np.array(cons[variant](*values(m, derivation, psi, x, theta)), dtype=float)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)


def test_metadata_targets_and_derived_parameters():
    m = rotortrim.models.flap_lag_torsion()
    assert m.state_names == ["beta", "beta_dot", "zeta", "zeta_dot", "theta", "theta_dot"]
    assert m.control_names == ["theta0", "theta_s", "theta_c"]
    assert m.constraint_names == ["beta0", "beta1c", "beta1s"]
    assert (m.n_states, m.n_controls, m.n_constraints) == (6, 3, 3)
    assert m.period == pytest.approx(2 * np.pi, rel=1e-15)
    p = m.parameters
    for name, v in {
        "b": 0.10,
        "cd_over_a": 0.0016,
        "a": 2 * np.pi,
        "dpl": 0.10,
        "P": 1.05**2,
        "sigma": 0.1,
        "gamma": 5.0,
        "mu": 0.3,
        "omega_zeta": 0.49,
        "omega_theta": 14.1,
        "CT": 0.003,
        "J_zeta": 1.01,
        "J_theta": 0.01,
        "alpha_s": 0.0,
        "beta1c_target": 0.0,
        "beta1s_target": 0.0,
    }.items():
        assert p[name] == pytest.approx(v, rel=1e-15), name
    lam = p["lam"]
    assert lam == pytest.approx(p["CT"] / (2 * np.hypot(p["mu"], lam)), rel=1e-12)
    beta0 = (5.0 / 1.05**2) * (3 * 0.003 / (4 * 0.1 * 2 * np.pi) + lam / 48)
    assert p["beta0_target"] == pytest.approx(beta0, rel=1e-14)
    np.testing.assert_allclose(m.targets, [beta0, 0.0, 0.0], rtol=1e-14)

    t = rotortrim.models.get("flap-lag-torsion", constraints="thrust", CT=0.005, beta1s_target=0.01)
    assert t.constraint_names == ["CT_over_sigma_a", "beta1c", "beta1s"]
    np.testing.assert_allclose(t.targets, [0.005 / (0.1 * 2 * np.pi), 0.0, 0.01], rtol=1e-14)


def test_invalid_parameters_are_rejected_by_name():
    with pytest.raises(ValueError, match="omega_zeta"):
        rotortrim.models.flap_lag_torsion(omega_zeta=-1.0)
    with pytest.raises(ValueError, match="bogus"):
        rotortrim.models.flap_lag_torsion(bogus=1.0)
    with pytest.raises(ValueError, match="coning, thrust"):
        rotortrim.models.get("flap-lag-torsion", constraints="power")


def test_derivation_flap_limit_is_the_classic_flap_equation(derivation):
    """ζ ≡ 0, θ ≡ θ_b, c_d = 0, b = 0 and a thin-plate blade (J_ζ = 1 + J_θ): the flap equation is
    exactly that of docs/models.md §0 (no term of second order survives without ζ)."""
    d = derivation
    E = d.equations()["E"][0]
    psi = d.PSI
    tb = d.theta0 + d.theta_s * sp.sin(psi) + d.theta_c * sp.cos(psi)
    sub = {
        d.zeta: 0,
        d.zeta_dot: 0,
        d.zeta_ddot: 0,
        d.theta: tb,
        d.theta_dot: sp.diff(tb, psi),
        d.b: 0,
        d.cd_over_a: 0,
        d.J_zeta: 1 + d.J_theta,
    }
    g, mu, lam, P = d.gamma, d.mu, d.lam, d.P
    s = sp.sin(psi)
    classic = (
        d.beta_ddot
        + g / 8 * (1 + sp.Rational(4, 3) * mu * s) * d.beta_dot
        + (P + g / 8 * (sp.Rational(4, 3) * mu * sp.cos(psi) + mu**2 * sp.sin(2 * psi))) * d.beta
        - g
        / 8
        * (
            tb * (1 + sp.Rational(8, 3) * mu * s + 2 * mu**2 * s**2)
            - lam * (sp.Rational(4, 3) + 2 * mu * s)
        )
    )
    assert sp.simplify(sp.expand_trig(sp.expand(E.subs(sub) - classic))) == 0


def test_derivation_hover_linearisation(derivation):
    """About the zero state in hover (μ = λ = 0, Θ = 0) the linear flap and lag equations are
    β'' + (γ/8)β' + (P − 1 + J_ζ − J_θ − γb/6)β = (coupling to θ, θ') and
    J_ζ ζ'' + (2·dpl·ω_ζ + γ c_d/(4a)) ζ' + ω_ζ² ζ = 0 (+ the O(ε²) drag torque)."""
    d = derivation
    E = d.equations()["E"]
    zero = {x: 0 for x in d.STATES + d.CONTROLS + (d.beta_ddot, d.zeta_ddot, d.theta_ddot)}
    hover = {d.mu: 0, d.lam: 0}

    def coeff(e, v):
        return sp.simplify(sp.diff(e, v).subs(hover).subs(zero))

    assert coeff(E[0], d.beta_ddot) == 1
    assert sp.simplify(coeff(E[0], d.beta_dot) - d.gamma / 8) == 0
    assert (
        sp.simplify(coeff(E[0], d.beta) - (d.P - 1 + d.J_zeta - d.J_theta - d.gamma * d.b / 6)) == 0
    )
    assert coeff(E[1], d.zeta_ddot) == d.J_zeta
    assert (
        sp.simplify(
            coeff(E[1], d.zeta_dot) - (2 * d.dpl * d.omega_zeta + d.gamma * d.cd_over_a / 4)
        )
        == 0
    )
    assert sp.simplify(coeff(E[1], d.zeta) - d.omega_zeta**2) == 0
    # the Coriolis coupling of the lag equation: +2(J_ζ − J_θ) β β' (zeta > 0 lags)
    assert (
        sp.simplify(
            sp.diff(E[1], d.beta, d.beta_dot).subs(zero)
            - (2 * (d.J_zeta - d.J_theta) - d.gamma * (d.b - 2 * d.mu * sp.cos(d.PSI)) / 6)
        )
        == 0
    )
    # pitch: J_θ θ'' + (J_θ ω_θ² + J_ζ − 1)θ = −(γb²/8)(θ' + β) in hover
    assert coeff(E[2], d.theta_ddot) == d.J_theta
    assert sp.simplify(coeff(E[2], d.theta) - (d.J_theta * d.omega_theta**2 + d.J_zeta - 1)) == 0
    assert sp.simplify(coeff(E[2], d.theta_dot) - d.gamma * d.b**2 / 8) == 0


def test_script_prints_equations_and_rust(derivation, capsys):
    derivation.main(["--equations", "--rust"])
    out = capsys.readouterr().out
    assert "lag (zeta) equation" in out and "BEGIN GENERATED rhs" in out


def test_generated_rust_is_the_committed_one(derivation):
    """The GENERATED blocks of the Rust model are what the script produces now."""
    rust = (ROOT / "crates/rotor_core/src/models/flap_lag_torsion.rs").read_text()
    for block in derivation.rust_code().split("\n\n"):
        lines = block.split("\n")
        body = [ln.strip() for ln in lines]
        start = rust.index(lines[0])
        end = rust.index(lines[-1], start)
        committed = [ln.strip() for ln in rust[start : end + len(lines[-1])].split("\n")]
        assert committed == body
