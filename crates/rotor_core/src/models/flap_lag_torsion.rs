//! `flap-lag-torsion`: rigid, centrally hinged blade with flap β, lag ζ and elastic pitch θ in
//! forward flight (nonlinear, 6 states, 3 trim controls); the paper's first model.
//!
//! Hinge sequence lag → flap → feathering; flap and lag springs at the hinge; the pitch degree of
//! freedom is the deflection of the control system, a spring K_θ between θ and the pilot's input
//! θ_b = θ0 + θs sinψ + θc cosψ; centre of mass and aerodynamic centre on the feathering axis;
//! quasi-steady strip theory (lift slope a, profile drag c_d, the thin-airfoil 3/4-chord pitch-rate
//! term), uniform inflow λ, no stall, no reversed flow. Nondimensional by J_β Ω², time ψ = Ωt.
//! Ordering: β, ζ, θ, λ, θ_b = O(ε), c_d/a = O(ε²); the flap and pitch equations are kept to
//! O(ε²), the lag equation to O(ε³) (its aerodynamic loads are one order below the lift).
//!
//! States x = (β, β', ζ, ζ', θ, θ') with ()' = d/dψ (ζ > 0 lags, against the rotation; θ is the
//! blade pitch, nose up). Controls Θ = (θ0, θs, θc), rad. Constraint sets (`constraints`):
//! `coning` (default), integrands (β, 2β cosψ, 2β sinψ), names (`beta0`, `beta1c`, `beta1s`);
//! `thrust`, integrands (blade-element C_T/(σa), 2β cosψ, 2β sinψ), names (`CT_over_sigma_a`,
//! `beta1c`, `beta1s`), target C_T/(σa) from the parameter `CT`.
//!
//! The accelerations and the thrust integrand are generated from the SymPy derivation
//! `tools/derive_flap_lag_torsion.py` (blocks marked GENERATED; refresh them with
//! `python tools/derive_flap_lag_torsion.py --write-rust crates/rotor_core/src/models/flap_lag_torsion.rs`);
//! the equations line by line, the assumptions and the checks are in `docs/flap_lag_torsion.md`.

use super::inflow::momentum_inflow;
use super::ModelInfo;
use crate::error::{Error, ModelError, Result};
use crate::dual::{Dual, Scalar};
use crate::model::{Tangent, strings, Model, ModelSpec, ParamSpec, Params};
use std::f64::consts::PI;

/// Dual numbers along the 9 inputs (6 states, 3 controls).
type D9 = Dual<9>;

/// x and Θ as dual numbers seeded with the identity: direction i is x_i, direction 6 + j is Θ_j.
#[inline(always)]
fn seeds(x: &[f64], th: &[f64]) -> ([D9; 6], [D9; 3]) {
    (std::array::from_fn(|i| D9::variable(x[i], i)), std::array::from_fn(|j| D9::variable(th[j], 6 + j)))
}

const SPECS: &[ParamSpec] = &[
    ParamSpec::new("b", 0.10, 0.0, 0.5, "blade semi-chord b/R"),
    ParamSpec::new("cd_over_a", 0.0016, 0.0, 0.05, "profile drag coefficient over lift slope c_d/a"),
    ParamSpec::new("a", 2.0 * PI, 0.1, 10.0, "lift-curve slope, 1/rad (enters the targets only)"),
    ParamSpec::new("dpl", 0.10, -0.5, 2.0, "lag damper, fraction of critical (0.10 = 10 %; negative: negative damping)"),
    ParamSpec::new("P", 1.1025, 1.0, 100.0, "flap frequency squared, per rev² (1 + K_β/(Ω²J_β); 1.05²)"),
    ParamSpec::new("sigma", 0.1, 1e-3, 1.0, "solidity Qc/πR (enters the targets only)"),
    ParamSpec::new("gamma", 5.0, 0.0, 50.0, "Lock number ρacR⁴/J_β"),
    ParamSpec::new("mu", 0.3, 0.0, 1.0, "advance ratio V cosα_s/ΩR (no reversed flow: small-μ model)"),
    ParamSpec::new("omega_zeta", 0.49, 0.0, 10.0, "nonrotating lag frequency √(K_ζ/(Ω²J_β)), per rev"),
    ParamSpec::new("omega_theta", 14.1, 0.5, 100.0, "nonrotating pitch frequency √(K_θ/(Ω²J_θ)), per rev"),
    ParamSpec::new("CT", 0.003, 1e-6, 0.1, "thrust coefficient T/(ρπR²(ΩR)²) (sets the inflow and the targets)"),
    ParamSpec::new("J_zeta", 1.01, 0.5, 2.0, "lag inertia J_ζ/J_β (thin plate: 1 + J_θ/J_β)"),
    ParamSpec::new("J_theta", 0.01, 1e-4, 0.5, "pitch inertia J_θ/J_β"),
    ParamSpec::new("alpha_s", 0.0, -0.5, 0.5, "shaft angle, rad (positive: free stream up through the disk)"),
    ParamSpec::derived("lam", -1.0, 1.0, "inflow ratio (down through the disk); default momentum theory λ_i + μ tanα_s"),
    ParamSpec::derived("beta0_target", -1.0, 1.0, "desired mean coning, rad; default (γ/P)(3CT/(4σa) + λ/48)"),
    ParamSpec::new("beta1c_target", 0.0, -1.0, 1.0, "desired mean 2β cosψ (longitudinal tip-path tilt), rad"),
    ParamSpec::new("beta1s_target", 0.0, -1.0, 1.0, "desired mean 2β sinψ (lateral tip-path tilt), rad"),
];

/// The registry entry.
pub static INFO: ModelInfo = ModelInfo {
    name: "flap-lag-torsion",
    doc: "rigid blade with flap, lag and control-system pitch in forward flight (nonlinear, 6 states, 3 trim controls)",
    params: SPECS,
    constraint_sets: &["coning", "thrust"],
    build: |given, constraints| Ok(Box::new(FlapLagTorsion::new(given, constraints)?)),
};

/// Which trim constraints the model offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstraintSet {
    /// Mean coning and the two tip-path-plane tilts (the paper's).
    Coning,
    /// Mean blade-element C_T/(σa) and the two tilts.
    Thrust,
}

/// The parameters that enter the right-hand side (names as in the SymPy script; `p` is P).
#[derive(Debug, Clone, Copy)]
struct Coeffs {
    b: f64,
    cd_over_a: f64,
    dpl: f64,
    p: f64,
    gamma: f64,
    mu: f64,
    omega_zeta: f64,
    omega_theta: f64,
    j_zeta: f64,
    j_theta: f64,
    lam: f64,
}

// The generated expressions are written once and instantiated for f64 (the map) and for dual
// numbers (its exact Jacobian) by these macros: a generic function would need the bound
// `f64: Mul<T>`, which hides f64's own `f64 * f64` from type inference.

/// `fn $name(&self, s, c, x, th, dx)`: the accelerations β'', ζ'', θ'' into `dx[1]`, `dx[3]`,
/// `dx[5]` over the scalar `$t`, with (s, c) = (sin ψ, cos ψ).
macro_rules! accelerations {
    ($name:ident, $t:ty) => {
        #[inline(always)]
        #[allow(clippy::too_many_lines)]
        fn $name(&self, s: f64, c: f64, x: &[$t], th: &[$t], dx: &mut [$t]) {
                let (beta, beta_dot, zeta, zeta_dot, theta, theta_dot) = (x[0], x[1], x[2], x[3], x[4], x[5]);
                let (theta0, theta_s, theta_c) = (th[0], th[1], th[2]);
                // ---- BEGIN GENERATED rhs: tools/derive_flap_lag_torsion.py --write-rust; do not edit ----
                let Coeffs { b, cd_over_a, dpl, p, gamma, mu, omega_zeta, omega_theta, j_zeta, j_theta, lam, .. } = self.k;
                let t0 = j_zeta * beta;
                let t1 = j_zeta * theta_dot;
                let t2 = p * beta;
                let t3 = theta_dot * zeta_dot;
                let t4 = (1.0 / 8.0) * gamma;
                let t5 = t4 * beta_dot;
                let t6 = (1.0 / 6.0) * gamma;
                let t7 = t6 * lam;
                let t8 = j_theta * theta_dot;
                let t9 = t8 * zeta_dot;
                let t10 = j_theta * beta;
                let t11 = 2.0 * zeta_dot;
                let t12 = (1.0 / 4.0) * gamma;
                let t13 = theta * zeta_dot;
                let t14 = omega_zeta.powi(2);
                let t15 = t14 * zeta;
                let t16 = b * beta;
                let t17 = (1.0 / 3.0) * gamma;
                let t18 = t17 * zeta_dot;
                let t19 = t6 * b;
                let t20 = t19 * t3;
                let t21 = c * mu;
                let t22 = t6 * beta;
                let t23 = s * mu;
                let t24 = t23 * t6 * beta_dot;
                let t25 = t11 * dpl * omega_zeta;
                let t26 = t12 * t23 * lam;
                let t27 = t23 * zeta;
                let t28 = t21 * zeta;
                let t29 = t17 * t28;
                let t30 = t17 * t23;
                let t31 = t12 * t28;
                let t32 = t12 * zeta_dot;
                let t33 = t16 * t32;
                let t34 = t31 * b * theta_dot;
                let t35 = j_zeta.powi(-1);
                let t36 = mu.powi(2);
                let t37 = t12 * t36;
                let t38 = c * s;
                let t39 = s.powi(2);
                let t40 = (1.0 / 2.0) * gamma;
                let t41 = t36 * t40;
                let t42 = t38 * t41 * zeta;
                let t43 = c.powi(2);
                let t44 = t37 * t39 * zeta;
                let t45 = beta * beta_dot;
                let t46 = theta.powi(2);
                let t47 = t35 * t45;
                let t48 = t10 * theta;
                let t49 = t35 * theta;
                let t50 = beta * theta;
                let t51 = t50 * t6;
                let t52 = t15 * t35;
                let t53 = t35 * t50;
                let t54 = t35 * cd_over_a;
                let t55 = t25 * t35;
                let t56 = beta_dot * zeta_dot;
                let t57 = t10 * t35;
                let t58 = t12 * t35;
                let t59 = t49 * theta_dot;
                let t60 = t49 * lam;
                let t61 = t18 * t23;
                let t62 = t50 * b;
                let t63 = omega_theta.powi(2);
                let t64 = t63 * theta;
                let t65 = t35 * lam;
                let t66 = t40 * t65 * beta;
                let t67 = beta.powi(2);
                let t68 = t12 * t23;
                let t69 = t36 * t58;
                let t70 = j_theta.powi(-1);
                let t71 = t70 * theta;
                let t72 = t70 * beta_dot;
                let t73 = t56 * t70;
                let t74 = t71 * j_zeta;
                let t75 = t70 * b.powi(2);
                let t76 = t4 * t75;
                let t77 = t75 * beta;
                let t78 = t32 * t77;
                let t79 = t75 * theta_dot;
                dx[1] = j_theta * beta + j_theta * theta_dot + 2.0 * j_zeta * beta * zeta_dot + j_zeta * theta_dot * zeta_dot
                    + (1.0 / 4.0) * s * b * beta * gamma * mu + (1.0 / 6.0) * b * beta * gamma
                    + (1.0 / 4.0) * s * b * gamma * mu * theta_dot + (1.0 / 6.0) * b * gamma * theta_dot
                    + (1.0 / 6.0) * c * beta * gamma * mu * zeta_dot + (1.0 / 4.0) * t36 * t43 * beta * gamma * zeta
                    - t37 * t38 * beta - t44 * beta + beta + (1.0 / 6.0) * c * beta_dot * gamma * mu * zeta
                    + (1.0 / 8.0) * beta_dot * gamma * zeta_dot + (1.0 / 4.0) * c * gamma * lam * mu * zeta
                    + 2.0 * t35 * dpl * omega_zeta * theta * zeta_dot + (1.0 / 6.0) * gamma * lam * zeta_dot
                    + (1.0 / 3.0) * s * gamma * mu * theta + (1.0 / 4.0) * t36 * t39 * gamma * theta
                    + (1.0 / 8.0) * gamma * theta - t0 - t1 - t10 * t11 - t12 * t13 - t13 * t30 + t14 * t35 * theta * zeta
                    - t15 * theta - t16 * t18 - t16 * t31 - t2 - t20 - t21 * t22 - t22 * t27 - t23 * t33 - t24 - t25 * theta
                    - t26 - t29 * theta - t3 - t34 - t42 * theta - t5 - t7 - t9 + theta_dot;
                dx[3] = t35 * j_theta * beta * beta_dot + c * t35 * t63 * j_theta * beta * theta_c
                    + s * t35 * t63 * j_theta * beta * theta_s + t35 * t63 * j_theta * beta * theta0
                    + 2.0 * t35 * j_theta * beta * theta * zeta_dot + j_theta * beta * theta
                    + t35 * j_theta * beta_dot * theta_dot + t35 * j_theta * theta * theta_dot * zeta_dot
                    + j_theta * theta * theta_dot + 2.0 * j_zeta * beta * theta * zeta_dot
                    + j_zeta * theta * theta_dot * zeta_dot + t35 * p * beta * theta
                    + (1.0 / 6.0) * t35 * b * beta * beta_dot * gamma
                    + (1.0 / 4.0) * c * t35 * b * beta * gamma * mu * theta * zeta
                    + (1.0 / 4.0) * c * t35 * b * beta * gamma * mu * theta_dot + (1.0 / 4.0) * t35 * b * beta * gamma * lam
                    + (1.0 / 4.0) * s * t35 * b * beta * gamma * mu * theta * zeta_dot
                    + (1.0 / 4.0) * s * t35 * b * beta * gamma * mu * theta_dot * zeta
                    + (1.0 / 4.0) * s * b * beta * gamma * mu * theta
                    + (1.0 / 3.0) * t35 * b * beta * gamma * theta * zeta_dot + (1.0 / 6.0) * b * beta * gamma * theta
                    + (1.0 / 6.0) * t35 * b * beta_dot * gamma * theta_dot + (1.0 / 4.0) * c * t35 * t67 * b * gamma * mu
                    + (1.0 / 4.0) * c * t35 * b * gamma * mu * theta * theta_dot * zeta
                    + (1.0 / 4.0) * t35 * b * gamma * lam * theta_dot + (1.0 / 4.0) * s * t35 * t67 * b * gamma * mu * zeta
                    + (1.0 / 4.0) * s * b * gamma * mu * theta * theta_dot
                    + (1.0 / 6.0) * t35 * b * gamma * theta * theta_dot * zeta_dot
                    + (1.0 / 6.0) * b * gamma * theta * theta_dot - t18 * t50 * b - t21 * t32 * t35 * t67 * b
                    - t23 * t50 * t58 * b - t59 * t68 * b + t35 * beta * beta_dot * zeta_dot + beta * beta_dot * zeta_dot
                    + (1.0 / 3.0) * c * t35 * beta * gamma * mu * theta
                    + (1.0 / 6.0) * c * beta * gamma * mu * theta * zeta_dot
                    + (1.0 / 2.0) * c * s * t35 * t36 * beta * gamma * theta
                    + (1.0 / 3.0) * s * t35 * beta * gamma * mu * theta * zeta
                    + (1.0 / 2.0) * t35 * t36 * t39 * beta * gamma * theta * zeta
                    + (1.0 / 4.0) * t36 * t43 * beta * gamma * theta * zeta + beta * theta - t35 * t4 * beta_dot.powi(2)
                    + (1.0 / 6.0) * c * beta_dot * gamma * mu * theta * zeta
                    + (1.0 / 3.0) * s * t35 * beta_dot * gamma * mu * theta + (1.0 / 4.0) * t35 * beta_dot * gamma * theta
                    + (1.0 / 8.0) * beta_dot * gamma * theta * zeta_dot - t17 * t35 * beta_dot * lam - t29 * t49 * beta_dot
                    - t35 * beta_dot * theta_dot + beta_dot * theta_dot + (1.0 / 4.0) * c * gamma * lam * mu * theta * zeta
                    + (1.0 / 3.0) * c * t35 * t46 * gamma * mu * zeta + (1.0 / 2.0) * c * s * t35 * t36 * t46 * gamma * zeta
                    + (1.0 / 3.0) * s * t35 * cd_over_a * gamma * mu + (1.0 / 4.0) * t35 * t36 * t39 * cd_over_a * gamma
                    + (1.0 / 8.0) * t35 * cd_over_a * gamma + 2.0 * t35 * t46 * dpl * omega_zeta * zeta_dot
                    + (1.0 / 2.0) * s * t35 * gamma * lam * mu * theta + (1.0 / 3.0) * t35 * gamma * lam * theta
                    + (1.0 / 6.0) * gamma * lam * theta * zeta_dot + (1.0 / 3.0) * s * t35 * t46 * gamma * mu * zeta_dot
                    + (1.0 / 3.0) * s * t46 * gamma * mu + (1.0 / 4.0) * t35 * t46 * gamma * zeta_dot
                    + (1.0 / 4.0) * t36 * t39 * t46 * gamma + (1.0 / 8.0) * t46 * gamma - t58 * lam.powi(2) - t0 * theta
                    - t1 * theta - t11 * t48 - t11 * t53 - t12 * t49 * t56 + t14 * t35 * t46 * zeta - t15 * t46
                    - t17 * t21 * t47 - t18 * t21 * t53 - t18 * t60 - t19 * t35 * t45 * zeta_dot - t19 * t53 - t19 * t59
                    - t2 * theta - t20 * theta - t21 * t51 - t21 * t66 - t23 * t32 * t62 - t24 * theta - t25 * t46
                    - t26 * theta - t27 * t51 - t27 * t66 - t28 * t40 * t60 - t29 * t46 - t29 * t54 - t3 * t49
                    - t30 * t35 * t46 - t30 * t47 * zeta - t31 * t62 - t32 * t46 - t32 * t54 - t33 * t65 - t34 * theta
                    - t35 * t4 * t46 - t35 * t42 * t67 - t35 * t48 - t35 * t8 * theta + t35 * theta * theta_dot
                    - t37 * t38 * t50 - t39 * t46 * t69 - t41 * t43 * t53 * zeta - t42 * t46 - t42 * t54 - t43 * t67 * t69
                    - t44 * t50 - t45 - t46 * t61 - t47 - t5 * theta - t52 * t67 - t52 - t54 * t61 - t55 * t67 - t55
                    - t56 * t57 - t57 * t64 - t7 * theta - t9 * theta;
                dx[5] = t72 * j_zeta - t73 * j_zeta - t52 * beta - t55 * beta - t76 * beta - beta_dot + c * t63 * theta_c
                    + s * t63 * theta_s - t11 * t71 + t11 * t74 + t23 * t78 + t3 * t76 + t31 * t77 + t31 * t79 + t56
                    + t63 * theta0 - t64 - t68 * t77 - t68 * t79 + t71 - t72 + t73 - t74 - t76 * theta_dot + t78;
                // ---- END GENERATED rhs ----
        }
    };
}

/// `fn $name(&self, s, c, x) -> $t`: the blade-element C_T/(σa) integrand over the scalar `$t`.
macro_rules! thrust {
    ($name:ident, $t:ty) => {
        #[inline(always)]
        #[allow(clippy::too_many_lines)]
        fn $name(&self, s: f64, c: f64, x: &[$t]) -> $t {
                let (beta, beta_dot, zeta, zeta_dot, theta, theta_dot) = (x[0], x[1], x[2], x[3], x[4], x[5]);
                // ---- BEGIN GENERATED thrust: tools/derive_flap_lag_torsion.py --write-rust; do not edit ----
                let Coeffs { b, mu, lam, .. } = self.k;
                let u0 = theta * zeta_dot;
                let u1 = (1.0 / 2.0) * b;
                let u2 = u1 * beta * zeta_dot;
                let u3 = c * mu;
                let u4 = (1.0 / 4.0) * beta;
                let u5 = s * mu;
                let u6 = u3 * zeta;
                let u7 = u1 * u6;
                let u8 = mu.powi(2);
                let u9 = (1.0 / 2.0) * beta;
                let u10 = c * s;
                let u11 = s.powi(2);
                let ct_over_sigma_a = (1.0 / 2.0) * s * b * beta * mu + (1.0 / 4.0) * b * beta
                    + (1.0 / 2.0) * s * b * mu * theta_dot - (1.0 / 4.0) * b * theta_dot * zeta_dot
                    + (1.0 / 4.0) * b * theta_dot + (1.0 / 2.0) * u8 * beta * zeta * c.powi(2)
                    + (1.0 / 4.0) * c * beta * mu * zeta_dot - u7 * beta + (1.0 / 4.0) * c * beta_dot * mu * zeta
                    - (1.0 / 4.0) * u5 * beta_dot + (1.0 / 6.0) * beta_dot * zeta_dot - (1.0 / 6.0) * beta_dot
                    + (1.0 / 2.0) * c * lam * mu * zeta - (1.0 / 2.0) * u5 * lam + (1.0 / 4.0) * lam * zeta_dot
                    - (1.0 / 4.0) * lam + (1.0 / 2.0) * s * mu * theta - u10 * u8 * theta * zeta
                    + (1.0 / 2.0) * u11 * u8 * theta - (1.0 / 2.0) * u6 * theta + (1.0 / 6.0) * theta - u7 * theta_dot
                    - (1.0 / 2.0) * u0 * u5 - (1.0 / 3.0) * u0 - u10 * u8 * u9 - u11 * u8 * u9 * zeta - u2 * u5 - u2 - u3 * u4
                    - u4 * u5 * zeta;
                // ---- END GENERATED thrust ----
                ct_over_sigma_a
        }
    };
}

/// The flap-lag-torsion model; see the module documentation.
#[derive(Debug, Clone)]
pub struct FlapLagTorsion {
    k: Coeffs,
    set: ConstraintSet,
    spec: ModelSpec,
}

impl FlapLagTorsion {
    /// Build from (name, value) pairs and a constraint set (`"coning"`, `"thrust"`, or `""` for
    /// the default, coning); unknown names, values out of range and unknown sets are errors.
    pub fn new(given: &[(String, f64)], constraints: &str) -> Result<Self> {
        let set = match constraints {
            "" | "coning" => ConstraintSet::Coning,
            "thrust" => ConstraintSet::Thrust,
            other => {
                return Err(Error::invalid(
                    "constraints of model 'flap-lag-torsion'",
                    format!("'{other}' is not one of: coning, thrust"),
                ))
            }
        };
        let p = Params::new("flap-lag-torsion", SPECS, given)?;
        let (gamma, pp, mu, ct) = (p.value("gamma"), p.value("P"), p.value("mu"), p.value("CT"));
        let (sigma, a) = (p.value("sigma"), p.value("a"));
        let lam = match p.get("lam") {
            Some(l) => l,
            None => momentum_inflow(ct, mu, p.value("alpha_s"))?,
        };
        let beta0 = p.get("beta0_target").unwrap_or((gamma / pp) * (3.0 * ct / (4.0 * sigma * a) + lam / 48.0));
        let first = match set {
            ConstraintSet::Coning => beta0,
            ConstraintSet::Thrust => ct / (sigma * a),
        };
        let targets = [first, p.value("beta1c_target"), p.value("beta1s_target")];
        let mut params: Vec<(String, f64)> = SPECS.iter().map(|s| (s.name.to_string(), p.get(s.name).unwrap_or(f64::NAN))).collect();
        for (name, v) in params.iter_mut() {
            if name == "lam" {
                *v = lam;
            } else if name == "beta0_target" {
                *v = beta0;
            }
        }
        let k = Coeffs {
            b: p.value("b"),
            cd_over_a: p.value("cd_over_a"),
            dpl: p.value("dpl"),
            p: pp,
            gamma,
            mu,
            omega_zeta: p.value("omega_zeta"),
            omega_theta: p.value("omega_theta"),
            j_zeta: p.value("J_zeta"),
            j_theta: p.value("J_theta"),
            lam,
        };
        let (set_name, first, first_unit, first_angle) = match set {
            ConstraintSet::Coning => ("coning", "beta0", "rad", true),
            ConstraintSet::Thrust => ("thrust", "CT_over_sigma_a", "", false),
        };
        let spec = ModelSpec {
            // 512 RK4 steps per revolution (h = 0.0123): the 14/rev pitch mode is the stiff one
            // (h·|λ| = 0.17); see the convergence study in `docs/flap_lag_torsion.md`.
            steps_per_period: 512,
            targets: targets.to_vec(),
            state_names: strings(&["beta", "beta_dot", "zeta", "zeta_dot", "theta", "theta_dot"]),
            control_names: strings(&["theta0", "theta_s", "theta_c"]),
            constraint_names: strings(&[first, "beta1c", "beta1s"]),
            // Small-angle model: a state beyond 100 (rad, rad per radian of azimuth) has left it.
            state_bound: 100.0,
            constraints: set_name.into(),
            time_unit: "rad".into(),
            rate_unit: "per rev".into(),
            state_units: strings(&["rad", "rad/rad", "rad", "rad/rad", "rad", "rad/rad"]),
            control_units: strings(&["rad"; 3]),
            constraint_units: strings(&[first_unit, "rad", "rad"]),
            control_angles: vec![true; 3],
            constraint_angles: vec![first_angle, true, true],
            state_groups: strings(&["flap", "flap", "lag", "lag", "pitch", "pitch"]),
            parameters: params,
            ..ModelSpec::new("flap-lag-torsion", 6, 3, 3, 2.0 * PI)
        }
        .validated()?;
        Ok(FlapLagTorsion { k, set, spec })
    }

    /// The constraint set in use.
    pub fn constraint_set(&self) -> ConstraintSet {
        self.set
    }

    accelerations!(accelerations, f64);
    accelerations!(accelerations_dual, D9);

    /// Blade-element C_T/(σa) of one blade at (ψ, x, Θ): (1/2)∫₀¹ f_z cosβ dr to O(ε²).
    pub fn ct_over_sigma_a(&self, psi: f64, x: &[f64], _th: &[f64]) -> f64 {
        let (s, c) = psi.sin_cos();
        self.thrust(s, c, x)
    }

    thrust!(thrust, f64);
    thrust!(thrust_dual, D9);
}

impl Model for FlapLagTorsion {
    fn spec(&self) -> &ModelSpec {
        &self.spec
    }
    #[inline]
    fn rhs(&self, psi: f64, x: &[f64], th: &[f64], dx: &mut [f64]) -> std::result::Result<(), ModelError> {
        let (s, c) = psi.sin_cos();
        dx[0] = x[1];
        dx[2] = x[3];
        dx[4] = x[5];
        self.accelerations(s, c, x, th, dx);
        Ok(())
    }
    /// One sin/cos for both.
    #[inline]
    fn rhs_and_constraints(&self, psi: f64, x: &[f64], th: &[f64], dx: &mut [f64], g: &mut [f64]) -> std::result::Result<(), ModelError> {
        let (s, c) = psi.sin_cos();
        dx[0] = x[1];
        dx[2] = x[3];
        dx[4] = x[5];
        self.accelerations(s, c, x, th, dx);
        if g.len() == 3 {
            g[0] = match self.set {
                ConstraintSet::Coning => x[0],
                ConstraintSet::Thrust => self.thrust(s, c, x),
            };
            g[1] = 2.0 * x[0] * c;
            g[2] = 2.0 * x[0] * s;
        }
        Ok(())
    }
    fn tangent(&self) -> Option<&dyn Tangent> {
        Some(self)
    }
    #[inline]
    fn constraints(&self, psi: f64, x: &[f64], th: &[f64], g: &mut [f64]) -> std::result::Result<(), ModelError> {
        let (s, c) = psi.sin_cos();
        g[0] = match self.set {
            ConstraintSet::Coning => x[0],
            ConstraintSet::Thrust => self.ct_over_sigma_a(psi, x, th),
        };
        g[1] = 2.0 * x[0] * c;
        g[2] = 2.0 * x[0] * s;
        Ok(())
    }
}

impl Tangent for FlapLagTorsion {
    /// The local Jacobian ∂f/∂[x; Θ] (6 × 9) from one evaluation of the generated expressions at
    /// dual numbers seeded with the identity, applied to the k directions.
    fn rhs_tangent(&self, psi: f64, x: &[f64], th: &[f64], k: usize, xt: &[f64], tht: &[f64], dx: &mut [f64], dxt: &mut [f64]) -> std::result::Result<(), ModelError> {
        let (s, c) = psi.sin_cos();
        let (xd, thd) = seeds(x, th);
        let mut out = [D9::constant(0.0); 6];
        self.accelerations_dual(s, c, &xd, &thd, &mut out);
        for (i, v) in dx.iter_mut().enumerate() {
            *v = if i % 2 == 0 { x[i + 1] } else { out[i].re };
        }
        for j in 0..k {
            let (v, u) = (&xt[6 * j..6 * j + 6], &tht[3 * j..3 * j + 3]);
            let col = &mut dxt[6 * j..6 * j + 6];
            for r in 0..3 {
                col[2 * r] = v[2 * r + 1];
                let e = &out[2 * r + 1].eps;
                let mut acc = 0.0;
                for i in 0..6 {
                    acc += e[i] * v[i];
                }
                for i in 0..3 {
                    acc += e[6 + i] * u[i];
                }
                col[2 * r + 1] = acc;
            }
        }
        Ok(())
    }
    fn constraints_tangent(&self, psi: f64, x: &[f64], th: &[f64], k: usize, xt: &[f64], tht: &[f64], g: &mut [f64], gt: &mut [f64]) -> std::result::Result<(), ModelError> {
        self.constraints(psi, x, th, g)?;
        let (s, c) = psi.sin_cos();
        let thrust = match self.set {
            ConstraintSet::Coning => None,
            ConstraintSet::Thrust => Some(self.thrust_dual(s, c, &seeds(x, th).0).eps),
        };
        for j in 0..k {
            let (v, u) = (&xt[6 * j..6 * j + 6], &tht[3 * j..3 * j + 3]);
            gt[3 * j] = match &thrust {
                None => v[0],
                Some(e) => (0..6).map(|i| e[i] * v[i]).sum::<f64>() + (0..3).map(|i| e[6 + i] * u[i]).sum::<f64>(),
            };
            gt[3 * j + 1] = 2.0 * v[0] * c;
            gt[3 * j + 2] = 2.0 * v[0] * s;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{period_map, trajectory, MapOptions};
    use crate::jacobian::{jacobian, JacobianOptions};
    use crate::models::flap::Flap;
    use faer::Mat;

    fn given(p: &[(&str, f64)]) -> Vec<(String, f64)> {
        p.iter().map(|(k, v)| (k.to_string(), *v)).collect()
    }
    fn model(p: &[(&str, f64)]) -> FlapLagTorsion {
        FlapLagTorsion::new(&given(p), "").unwrap()
    }
    fn err(p: &[(&str, f64)], constraints: &str) -> String {
        FlapLagTorsion::new(&given(p), constraints).unwrap_err().to_string()
    }

    use crate::test_rng::Rng;

    fn rhs(m: &dyn Model, psi: f64, x: &[f64], th: &[f64]) -> Vec<f64> {
        let mut dx = vec![0.0; m.n_states()];
        m.rhs(psi, x, th, &mut dx).unwrap();
        dx
    }

    /// ∂f/∂x by central differences at (ψ, x, Θ).
    fn linearise(m: &dyn Model, psi: f64, x: &[f64], th: &[f64]) -> Mat<f64> {
        let n = m.n_states();
        let h = 1e-6;
        let mut a = Mat::<f64>::zeros(n, n);
        for j in 0..n {
            let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
            xp[j] += h;
            xm[j] -= h;
            let (fp, fm) = (rhs(m, psi, &xp, th), rhs(m, psi, &xm, th));
            for i in 0..n {
                a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        a
    }

    #[test]
    fn flap_only_limit_is_the_flap_model() {
        // ζ ≡ 0, θ ≡ θ_b, c_d = 0, b = 0: the flap equation is exactly the `flap` model's (every
        // second-order flap term contains ζ or ζ'), for any amplitude and parameters.
        let mut rng = Rng(0x2545_F491_4F6C_DD1D);
        for _ in 0..40 {
            let (gamma, mu, pp, lam) = (5.0 + 3.0 * rng.next(), 0.25 + 0.25 * rng.next(), 1.2 + 0.2 * rng.next(), 0.05 * rng.next());
            let common = [("gamma", gamma), ("mu", mu), ("P", pp), ("lam", lam)];
            let mut p = common.to_vec();
            p.extend([("b", 0.0), ("cd_over_a", 0.0), ("J_theta", 0.02), ("J_zeta", 1.02)]);
            let flt = model(&p);
            let flap = Flap::new(&given(&common)).unwrap();
            let psi = 4.0 * rng.next();
            let th = [0.2 * rng.next(), 0.1 * rng.next(), 0.1 * rng.next()];
            let (s, c) = psi.sin_cos();
            let (theta_b, theta_b_dot) = (th[0] + th[1] * s + th[2] * c, th[1] * c - th[2] * s);
            let (beta, beta_dot) = (0.2 * rng.next(), 0.2 * rng.next());
            let a = rhs(&flt, psi, &[beta, beta_dot, 0.0, 0.0, theta_b, theta_b_dot], &th);
            let f = rhs(&flap, psi, &[beta, beta_dot], &th);
            assert!((a[1] - f[1]).abs() < 1e-13 * (1.0 + f[1].abs()), "beta'': {} vs {}", a[1], f[1]);
            assert_eq!(a[0], f[0]);
        }
    }

    #[test]
    fn lag_and_pitch_enter_the_flap_equation_at_second_order() {
        // With ζ, ζ', θ − θ_b of the same small size s as β, the flap acceleration departs from
        // the flap model by O(s²) once the pitch offset's own first-order lift is removed.
        let p = [("b", 0.0), ("cd_over_a", 0.0), ("lam", 0.0)];
        let flt = model(&p);
        let flap = Flap::new(&given(&[("lam", 0.0)])).unwrap();
        let (psi, dir) = (0.7f64, [0.8, -0.5, 0.6, 0.9, 0.4, -0.3]);
        let dev = |sc: f64| {
            let th = [sc * 0.5, sc * 0.2, -sc * 0.3];
            let (s, c) = psi.sin_cos();
            let tb = th[0] + th[1] * s + th[2] * c;
            let tbd = th[1] * c - th[2] * s;
            let x = [sc * dir[0], sc * dir[1], sc * dir[2], sc * dir[3], tb, tbd];
            rhs(&flt, psi, &x, &th)[1] - rhs(&flap, psi, &[x[0], x[1]], &th)[1]
        };
        let (d1, d2) = (dev(1e-3), dev(2e-3));
        assert!(d1.abs() > 0.0 && (d2 / d1 - 4.0).abs() < 0.02, "ratio {}", d2 / d1);
    }

    #[test]
    fn hover_roots_are_the_closed_forms_without_couplings() {
        // μ = 0, λ = 0, b = 0, c_d = 0, zero state: the pitch equation does not see the flap or
        // the lag, the lag is decoupled, so the roots are exactly those of
        // s² + (γ/8)s + (P − 1 + J_ζ − J_θ) and J_ζ s² + 2·dpl·ω_ζ s + ω_ζ² (−γ/16 ± i√(P − (γ/16)²)
        // and ≈ −dpl·ω_ζ ± iω_ζ at J_ζ = 1 + J_θ ≈ 1). The blade is a thin plate, J_ζ = 1 + J_θ
        // (otherwise the inertia couples flap and pitch rates).
        for (dpl, wz, jz) in [(0.1, 0.49, 1.01), (-0.01, 0.7, 1.01), (0.3, 1.4, 1.2)] {
            let jt = jz - 1.0;
            let p = [("mu", 0.0), ("lam", 0.0), ("b", 0.0), ("cd_over_a", 0.0), ("dpl", dpl), ("omega_zeta", wz), ("J_zeta", jz), ("J_theta", jt)];
            let m = model(&p);
            let a = linearise(&m, 0.3, &[0.0; 6], &[0.0; 3]);
            let ev = crate::linalg::eigenvalues(a.as_ref()).unwrap();
            let (g, pp) = (5.0, 1.1025);
            let kf = pp - 1.0 + jz - jt;
            let flap = faer::c64::new(-g / 16.0, (kf - (g / 16.0) * (g / 16.0)).sqrt());
            let lag = faer::c64::new(-dpl * wz / jz, (wz * wz / jz - (dpl * wz / jz).powi(2)).sqrt());
            for want in [flap, lag] {
                let d = ev.iter().map(|z| (z - want).norm()).fold(f64::INFINITY, f64::min);
                assert!(d < 1e-7, "{want:?} not among {ev:?}");
            }
        }
    }

    #[test]
    fn thrust_integrand_in_hover_is_theta_over_6_minus_lambda_over_4() {
        let m = FlapLagTorsion::new(&given(&[("mu", 0.0)]), "thrust").unwrap();
        let lam = m.k.lam;
        assert!((lam - (0.0015f64).sqrt()).abs() < 1e-12);
        for theta in [0.0, 0.05, 0.1] {
            let mut g = [0.0; 3];
            m.constraints(1.1, &[0.0, 0.0, 0.0, 0.0, theta, 0.0], &[theta, 0.0, 0.0], &mut g).unwrap();
            assert!((g[0] - (theta / 6.0 - lam / 4.0)).abs() < 1e-15, "{}", g[0]);
        }
        // and the coning set integrates beta itself
        let mut g = [0.0; 3];
        model(&[]).constraints(0.5, &[0.02, 0.0, 0.0, 0.0, 0.1, 0.0], &[0.1, 0.0, 0.0], &mut g).unwrap();
        assert_eq!(g, [0.02, 0.04 * 0.5f64.cos(), 0.04 * 0.5f64.sin()]);
    }

    #[test]
    fn rhs_is_finite_over_the_parameter_ranges() {
        let mut rng = Rng(42);
        for spec in SPECS {
            for v in [spec.min, spec.max] {
                if spec.name == "lam" || spec.name == "beta0_target" {
                    continue;
                }
                let m = model(&[(spec.name, v)]);
                for _ in 0..5 {
                    let x: Vec<f64> = (0..6).map(|_| 0.3 * rng.next()).collect();
                    let th = [0.2 * rng.next(), 0.1 * rng.next(), 0.1 * rng.next()];
                    let dx = rhs(&m, 6.0 * rng.next(), &x, &th);
                    assert!(dx.iter().all(|v| v.is_finite()), "{} = {v}: {dx:?}", spec.name);
                    let mut g = [0.0; 3];
                    m.constraints(0.1, &x, &th, &mut g).unwrap();
                    assert!(g.iter().all(|v| v.is_finite()));
                }
            }
        }
    }

    #[test]
    fn parameters_defaults_derived_values_and_validation() {
        let m = model(&[]);
        let params = m.parameters();
        let get = |n: &str| params.iter().find(|(k, _)| k == n).unwrap().1;
        assert_eq!(params.len(), SPECS.len());
        let lam = momentum_inflow(0.003, 0.3, 0.0).unwrap();
        assert_eq!(get("lam"), lam);
        let beta0 = (5.0 / 1.1025) * (3.0 * 0.003 / (4.0 * 0.1 * 2.0 * PI) + lam / 48.0);
        assert!((get("beta0_target") - beta0).abs() < 1e-15);
        assert_eq!(m.targets(), vec![get("beta0_target"), 0.0, 0.0]);
        for (n, v) in [("b", 0.1), ("cd_over_a", 0.0016), ("dpl", 0.1), ("P", 1.1025), ("omega_theta", 14.1), ("J_zeta", 1.01), ("J_theta", 0.01)] {
            assert_eq!(get(n), v, "{n}");
        }
        // shaft angle adds mu tan(alpha_s) to the inflow; a given lam wins
        let m = model(&[("alpha_s", 0.1)]);
        assert!((m.k.lam - momentum_inflow(0.003, 0.3, 0.1).unwrap()).abs() < 1e-15);
        assert_eq!(model(&[("lam", 0.02)]).k.lam, 0.02);
        // thrust set: target CT/(sigma a), names
        let t = FlapLagTorsion::new(&given(&[("CT", 0.006), ("beta1c_target", 0.01)]), "thrust").unwrap();
        assert_eq!(t.targets(), vec![0.006 / (0.1 * 2.0 * PI), 0.01, 0.0]);
        assert_eq!(t.constraint_names(), ["CT_over_sigma_a", "beta1c", "beta1s"]);
        assert_eq!(t.constraint_set(), ConstraintSet::Thrust);
        assert_eq!(model(&[]).constraint_names(), ["beta0", "beta1c", "beta1s"]);
        // rejected by name
        assert!(err(&[("omega_zeta", -0.1)], "").contains("'omega_zeta'"));
        assert!(err(&[("mu", 1.5)], "").contains("'mu'"));
        assert!(err(&[("J_theta", f64::NAN)], "").contains("not finite"));
        assert!(err(&[("bogus", 1.0)], "").contains("unknown parameter 'bogus'"));
        assert!(err(&[], "power").contains("'power' is not one of: coning, thrust"));
    }

    #[test]
    fn registry_names_and_shapes() {
        let info = crate::models::catalogue().into_iter().find(|i| i.name == "flap-lag-torsion").unwrap();
        assert_eq!(info.constraint_sets, ["coning", "thrust"]);
        let m = crate::models::builtin("flap-lag-torsion", &given(&[("mu", 0.4)]), "thrust").unwrap();
        assert_eq!((m.n_states(), m.n_controls(), m.n_constraints()), (6, 3, 3));
        assert_eq!(m.state_names(), ["beta", "beta_dot", "zeta", "zeta_dot", "theta", "theta_dot"]);
        assert_eq!(m.control_names(), ["theta0", "theta_s", "theta_c"]);
        assert_eq!(m.constraint_names()[0], "CT_over_sigma_a");
        assert!((m.period() - 2.0 * PI).abs() < 1e-15);
        assert!(crate::models::builtin("flap-lag-torsion", &[], "").is_ok());
    }

    /// Trim by Newton's method on F(x0, Θ) = [x(T) − x0; g − d] with the project's Jacobian, and
    /// return (x0, Θ, Φ).
    fn trim(m: &dyn Model) -> (Vec<f64>, Vec<f64>, Mat<f64>) {
        let map = MapOptions::new();
        let fd = JacobianOptions::default();
        let params = m.parameters();
        let get = |n: &str| params.iter().find(|(k, _)| k == n).unwrap().1;
        let (mu, lam) = (get("mu"), get("lam"));
        let th0 = (6.0 * get("CT") / (get("sigma") * get("a")) + 1.5 * lam) / (1.0 + 1.5 * mu * mu);
        let mut x = vec![get("beta0_target"), 0.0, 0.0, 0.0, th0, 0.0];
        let mut th = vec![th0, 0.0, 0.0];
        for _ in 0..12 {
            let jac = jacobian(m, &x, &th, &map, &fd).unwrap();
            let norm = jac.f.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            if norm < 1e-11 {
                return (x, th, crate::discrete::monodromy(jac.j.as_ref(), 6));
            }
            let rhs = Mat::<f64>::from_fn(9, 1, |i, _| -jac.f[i]);
            let dz = crate::linalg::solve(jac.j.as_ref(), rhs.as_ref(), "trim Jacobian").unwrap();
            (0..6).for_each(|i| x[i] += dz[(i, 0)]);
            (0..3).for_each(|i| th[i] += dz[(6 + i, 0)]);
        }
        panic!("trim did not converge");
    }

    #[test]
    fn paper_cases_baseline_stable_and_stiff_inplane_unstable() {
        // Case 1: the baseline trimmed orbit is stable; case 3 (omega_zeta 0.70, mu 0.4, dpl −0.01)
        // has the lag pair outside the unit circle. The SymPy/numpy study of the docs gives
        // |Λ_lag| = 0.7320 and 1.0375.
        for (p, lo, hi) in [(vec![], 0.72, 0.74), (vec![("omega_zeta", 0.7), ("mu", 0.4), ("dpl", -0.01)], 1.03, 1.045)] {
            let m = model(&p);
            let (x0, th, phi) = trim(&m);
            let fl = crate::floquet::Floquet::new(phi.as_ref(), 2.0 * PI).unwrap();
            let r = fl.spectral_radius();
            assert!(r > lo && r < hi, "{p:?}: spectral radius {r}, multipliers {:?}", fl.multipliers);
            // the dominant pair is complex (the lag mode, near omega_zeta per rev)
            assert!(fl.multipliers[0].im.abs() > 0.01 && (fl.multipliers[1].norm() - r).abs() < 1e-9);
            let freq = fl.exponents[0].im.abs();
            let wz = m.k.omega_zeta;
            assert!((freq - wz).abs() < 0.05 || (1.0 - freq - wz).abs() < 0.05, "lag frequency {freq}");
            // the orbit is trimmed
            let s = period_map(&m, &x0, &th, &MapOptions::new()).unwrap();
            assert!((s.g[0] - m.targets()[0]).abs() < 1e-10 && s.g[1].abs() < 1e-10 && s.g[2].abs() < 1e-10);
        }
    }

    #[test]
    fn liouville_formula_holds_for_the_monodromy() {
        // det Φ = exp(∮ tr ∂f/∂x dψ) along the trimmed baseline orbit, to the integrator's
        // accuracy: RK4 damps the 14/rev pitch mode by ~(hω)⁶/144 per step, a relative 5e-5 in
        // det Φ at 512 steps that falls as h⁵.
        let m = model(&[]);
        let (x0, th, _) = trim(&m);
        for (steps, tol) in [(512, 1e-4), (2048, 1e-6)] {
            let map = MapOptions { steps_per_period: Some(steps), ..Default::default() };
            let jac = jacobian(&m, &x0, &th, &map, &JacobianOptions::default()).unwrap();
            let phi = crate::discrete::monodromy(jac.j.as_ref(), 6);
            let det = crate::linalg::eigenvalues(phi.as_ref()).unwrap().iter().fold(faer::c64::new(1.0, 0.0), |p, z| p * z);
            let traj = trajectory(&m, &x0, &th, &map).unwrap();
            let nt = traj.t.len() - 1;
            // trapezoidal rule on a periodic integrand (spectrally accurate)
            let mut integral = 0.0;
            for k in 0..nt {
                let a = linearise(&m, traj.t[k], &traj.x[6 * k..6 * k + 6], &th);
                integral += (0..6).map(|i| a[(i, i)]).sum::<f64>() * (2.0 * PI / nt as f64);
            }
            let want = integral.exp();
            assert!(det.im.abs() < 1e-12 && (det.re / want - 1.0).abs() < tol, "{steps} steps: det {det:?} vs exp {want}");
        }
    }

    #[test]
    fn default_steps_resolve_the_pitch_mode() {
        // From a state with a 0.1 rad/rev pitch-rate transient, 512 steps put x(T) within 2e-5 of
        // the 4096-step map (RK4: the error falls 16-fold per halving; see the docs' study).
        let m = model(&[]);
        let x0 = [0.025, 0.01, 0.015, 0.009, 0.06, 0.07];
        let th = [0.04, -0.026, 0.01];
        let coarse = period_map(&m, &x0, &th, &MapOptions::new()).unwrap();
        let fine = period_map(&m, &x0, &th, &MapOptions { steps_per_period: Some(4096), ..Default::default() }).unwrap();
        let half = period_map(&m, &x0, &th, &MapOptions { steps_per_period: Some(256), ..Default::default() }).unwrap();
        let err = |s: &crate::integrate::Sample| s.x.iter().zip(&fine.x).fold(0.0f64, |e, (a, b)| e.max((a - b).abs()));
        let (e512, e256) = (err(&coarse), err(&half));
        assert!(e512 < 2e-5, "{e512}");
        assert!((e256 / e512) > 12.0 && (e256 / e512) < 20.0, "order: ratio {}", e256 / e512);
    }
}
