//! `flap`: the rigid, centrally hinged, spring-restrained flapping blade in forward flight.
//!
//! ```text
//! β'' + (γ/8)(1 + (4/3)μ sinψ) β' + [P + (γ/8)((4/3)μ cosψ + μ² sin2ψ)] β
//!     = (γ/8)[θ(1 + (8/3)μ sinψ + 2μ² sin²ψ) − λ(4/3 + 2μ sinψ)],
//! θ = θ0 + θs sinψ + θc cosψ,
//! ```
//! with ()' = d/dψ, uniform inflow and no reversed flow. States (β, β'); controls (θ0, θs, θc);
//! constraint integrands (β, 2β cosψ, 2β sinψ), whose means are the coning and the
//! tip-path-plane tilts β1c, β1s.

use super::inflow::momentum_inflow;
use super::ModelInfo;
use crate::error::{ModelError, Result};
use crate::model::{Tangent, strings, Model, ModelSpec, ParamSpec, Params};
use std::f64::consts::PI;

const SPECS: &[ParamSpec] = &[
    ParamSpec::new("gamma", 5.0, 0.0, 50.0, "Lock number ρacR⁴/J_β"),
    ParamSpec::new("P", 1.1025, 0.0, 100.0, "flap frequency squared, per rev² (1.05²)"),
    ParamSpec::new("mu", 0.3, 0.0, 1.0, "advance ratio V_x/ΩR"),
    ParamSpec::derived("lam", -1.0, 1.0, "inflow ratio; default from momentum theory with CT"),
    ParamSpec::new("CT", 0.003, 1e-6, 0.1, "thrust coefficient (sets the inflow)"),
    ParamSpec::new("sigma", 0.1, 1e-3, 1.0, "solidity Qc/πR (only for the default coning target)"),
    ParamSpec::new("a", 2.0 * PI, 0.1, 10.0, "lift-curve slope, 1/rad (only for the default coning target)"),
    ParamSpec::derived("beta0_target", -1.0, 1.0, "desired mean coning, rad; default (γ/P)(3CT/(4σa) + λ/48)"),
    ParamSpec::new("beta1c_target", 0.0, -1.0, 1.0, "desired mean 2β cosψ (longitudinal tilt), rad"),
    ParamSpec::new("beta1s_target", 0.0, -1.0, 1.0, "desired mean 2β sinψ (lateral tilt), rad"),
];

/// The registry entry.
pub static INFO: ModelInfo = ModelInfo {
    name: "flap",
    doc: "rigid flapping blade in forward flight (linear, 2 states, 3 trim controls)",
    params: SPECS,
    constraint_sets: &["coning"],
    build: |given, _constraints| Ok(Box::new(Flap::new(given)?)),
};

/// The flapping-blade model; see the module documentation.
#[derive(Debug, Clone)]
pub struct Flap {
    gamma: f64,
    p: f64,
    mu: f64,
    lam: f64,
    spec: ModelSpec,
}

impl Flap {
    /// Build from (name, value) pairs; unknown names and values out of range are errors.
    pub fn new(given: &[(String, f64)]) -> Result<Self> {
        let p = Params::new("flap", SPECS, given)?;
        let (gamma, pp, mu, ct) = (p.value("gamma"), p.value("P"), p.value("mu"), p.value("CT"));
        let lam = match p.get("lam") {
            Some(l) => l,
            None => momentum_inflow(ct, mu, 0.0)?,
        };
        let beta0 = match p.get("beta0_target") {
            Some(b) => b,
            None => {
                // No aerodynamics (γ = 0): no lift, no coning, whatever P.
                let b = if gamma == 0.0 { 0.0 } else { (gamma / pp) * (3.0 * ct / (4.0 * p.value("sigma") * p.value("a")) + lam / 48.0) };
                if !(b.is_finite() && (-1.0..=1.0).contains(&b)) {
                    return Err(crate::Error::invalid(
                        "parameter 'beta0_target' of model 'flap'",
                        format!("its default (γ/P)(3CT/(4σa) + λ/48) = {b} with P = {pp} is not in [-1, 1]: give beta0_target"),
                    ));
                }
                b
            }
        };
        let targets = [beta0, p.value("beta1c_target"), p.value("beta1s_target")];
        let mut params: Vec<(String, f64)> = SPECS.iter().map(|s| (s.name.to_string(), p.get(s.name).unwrap_or(f64::NAN))).collect();
        for (name, v) in params.iter_mut() {
            if name == "lam" {
                *v = lam;
            } else if name == "beta0_target" {
                *v = beta0;
            }
        }
        let spec = ModelSpec {
            steps_per_period: 128,
            targets: targets.to_vec(),
            state_names: strings(&["beta", "beta_dot"]),
            control_names: strings(&["theta0", "theta_s", "theta_c"]),
            constraint_names: strings(&["beta0", "beta1c", "beta1s"]),
            constraints: "coning".into(),
            time_unit: "rad".into(),
            rate_unit: "per rev".into(),
            // β' = dβ/dψ: radians of flap per radian of azimuth
            state_units: strings(&["rad", "rad/rad"]),
            control_units: strings(&["rad"; 3]),
            constraint_units: strings(&["rad"; 3]),
            control_angles: vec![true; 3],
            constraint_angles: vec![true; 3],
            state_groups: strings(&["flap", "flap"]),
            parameters: params,
            ..ModelSpec::new("flap", 2, 3, 3, 2.0 * PI)
        }
        .validated()?;
        Ok(Flap { gamma, p: pp, mu, lam, spec })
    }
}

impl Model for Flap {
    fn spec(&self) -> &ModelSpec {
        &self.spec
    }
    #[inline]
    fn rhs(&self, psi: f64, x: &[f64], th: &[f64], dx: &mut [f64]) -> std::result::Result<(), ModelError> {
        let (s, c) = psi.sin_cos();
        let (g8, mu) = (self.gamma / 8.0, self.mu);
        let theta = th[0] + th[1] * s + th[2] * c;
        let damping = g8 * (1.0 + 4.0 / 3.0 * mu * s);
        let stiffness = self.p + g8 * (4.0 / 3.0 * mu * c + mu * mu * 2.0 * s * c);
        let forcing = g8 * (theta * (1.0 + 8.0 / 3.0 * mu * s + 2.0 * mu * mu * s * s) - self.lam * (4.0 / 3.0 + 2.0 * mu * s));
        dx[0] = x[1];
        dx[1] = forcing - damping * x[1] - stiffness * x[0];
        Ok(())
    }
    #[inline]
    fn constraints(&self, psi: f64, x: &[f64], _th: &[f64], g: &mut [f64]) -> std::result::Result<(), ModelError> {
        let (s, c) = psi.sin_cos();
        g[0] = x[0];
        g[1] = 2.0 * x[0] * c;
        g[2] = 2.0 * x[0] * s;
        Ok(())
    }
    fn tangent(&self) -> Option<&dyn Tangent> {
        Some(self)
    }
}

impl Tangent for Flap {
    /// The model is linear in (x, Θ): the tangent is the same expression without the free terms.
    fn rhs_tangent(&self, psi: f64, x: &[f64], th: &[f64], k: usize, xt: &[f64], tht: &[f64], dx: &mut [f64], dxt: &mut [f64]) -> std::result::Result<(), ModelError> {
        self.rhs(psi, x, th, dx)?;
        let (s, c) = psi.sin_cos();
        let (g8, mu) = (self.gamma / 8.0, self.mu);
        let damping = g8 * (1.0 + 4.0 / 3.0 * mu * s);
        let stiffness = self.p + g8 * (4.0 / 3.0 * mu * c + mu * mu * 2.0 * s * c);
        let gain = g8 * (1.0 + 8.0 / 3.0 * mu * s + 2.0 * mu * mu * s * s);
        for j in 0..k {
            let (v, u) = (&xt[2 * j..2 * j + 2], &tht[3 * j..3 * j + 3]);
            dxt[2 * j] = v[1];
            dxt[2 * j + 1] = gain * (u[0] + u[1] * s + u[2] * c) - damping * v[1] - stiffness * v[0];
        }
        Ok(())
    }
    fn constraints_tangent(&self, psi: f64, x: &[f64], th: &[f64], k: usize, xt: &[f64], _tht: &[f64], g: &mut [f64], gt: &mut [f64]) -> std::result::Result<(), ModelError> {
        self.constraints(psi, x, th, g)?;
        let (s, c) = psi.sin_cos();
        for j in 0..k {
            let b = xt[2 * j];
            gt[3 * j] = b;
            gt[3 * j + 1] = 2.0 * b * c;
            gt[3 * j + 2] = 2.0 * b * s;
        }
        Ok(())
    }
}
