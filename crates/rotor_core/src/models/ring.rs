//! `ring`: a scalable test model — N = n/2 coupled periodic oscillators on a ring.
//!
//! ```text
//! q_i'' + c q_i' + ω_i²(1 + ε cos(ψ + φ_i)) q_i + α q_i³ + κ(2q_i − q_{i−1} − q_{i+1})
//!     = f0 (1 + sin(ψ + φ_i)) + Σ_j u_j δ_{i, i_j},
//! ω_i = ω (1 + s (2i/(N−1) − 1)),   φ_i = 2πi/N,   indices mod N,
//! ```
//!
//! with ()' = d/dψ and period 2π. The stiffnesses vary along the ring (0.8ω … 1.2ω at the default
//! spread s = 0.2) so that no two modes share a multiplier; each oscillator's stiffness is
//! modulated once per revolution with its own phase, and a once-per-revolution load f0 acts on
//! every oscillator. The m = 3 controls u_j are constant forces on the oscillators i_j = ⌊jN/3⌋;
//! the 3 constraints are the mean displacements of those same oscillators, with targets `target`.
//! At the defaults (c = 0.3, ε = 0.2, κ = 0.2, ω = 1.5) every mode is damped (|Λ| ≈ e^{−cπ} ≈ 0.39
//! per revolution, well away from the parametric resonances ω ≈ k/2), so the auto-pilot trims it
//! with unit weights from Θ = 0 whatever n.
//!
//! States: x = (q_0 … q_{N−1}, q_0' … q_{N−1}') (displacements first: the right-hand side and its
//! tangent are then unit-stride loops). The cubic term α keeps the model (mildly) nonlinear. Its
//! tangent (the exact Jacobian) is written by hand and costs O(n) per direction.

use super::ModelInfo;
use crate::error::{Error, ModelError, Result};
use crate::model::{Tangent, Model, ModelSpec, ParamSpec, Params};
use std::f64::consts::PI;

const SPECS: &[ParamSpec] = &[
    ParamSpec::new("n", 20.0, 6.0, 20000.0, "number of states (even: n/2 oscillators)"),
    ParamSpec::new("omega", 1.5, 0.1, 10.0, "mean natural frequency ω, per rev"),
    ParamSpec::new("spread", 0.2, 0.0, 0.9, "relative spread s of the natural frequencies along the ring"),
    ParamSpec::new("damping", 0.3, 0.0, 10.0, "viscous damping c, per rev"),
    ParamSpec::new("eps", 0.2, 0.0, 0.9, "once-per-rev stiffness modulation ε"),
    ParamSpec::new("kappa", 0.2, 0.0, 10.0, "nearest-neighbour coupling stiffness κ, per rev²"),
    ParamSpec::new("cubic", 0.1, 0.0, 10.0, "cubic (hardening) stiffness α"),
    ParamSpec::new("f0", 0.1, -10.0, 10.0, "amplitude of the once-per-rev load on every oscillator"),
    ParamSpec::new("target", 0.05, -10.0, 10.0, "desired mean displacement of the controlled oscillators"),
    ParamSpec::new("steps", 64.0, 4.0, 100000.0, "default RK4 steps per revolution"),
];

/// The registry entry.
pub static INFO: ModelInfo = ModelInfo {
    name: "ring",
    doc: "n/2 coupled periodic oscillators on a ring (scalable: n states, 3 trim controls)",
    params: SPECS,
    constraint_sets: &[],
    build: |given, _constraints| Ok(Box::new(Ring::new(given)?)),
};

/// The ring of oscillators; see the module documentation.
#[derive(Debug, Clone)]
pub struct Ring {
    n_osc: usize,
    damping: f64,
    eps: f64,
    kappa: f64,
    cubic: f64,
    f0: f64,
    /// ω_i².
    w2: Vec<f64>,
    /// cos φ_i, sin φ_i.
    cphi: Vec<f64>,
    sphi: Vec<f64>,
    /// The oscillators the controls act on (and whose means are constrained).
    ctrl: [usize; 3],
    spec: ModelSpec,
}

impl Ring {
    /// Build from (name, value) pairs; `n` must be an even integer.
    pub fn new(given: &[(String, f64)]) -> Result<Self> {
        let p = Params::new("ring", SPECS, given)?;
        let n = p.value("n");
        if n.fract() != 0.0 || (n as usize) % 2 != 0 {
            return Err(Error::invalid("parameter 'n' of model 'ring'", format!("{n} must be an even integer (n/2 oscillators)")));
        }
        let steps = p.value("steps");
        if steps.fract() != 0.0 {
            return Err(Error::invalid("parameter 'steps' of model 'ring'", format!("{steps} must be an integer")));
        }
        let n_osc = n as usize / 2;
        let (omega, spread) = (p.value("omega"), p.value("spread"));
        let w2 = (0..n_osc)
            .map(|i| {
                let w = omega * (1.0 + spread * (2.0 * i as f64 / (n_osc - 1) as f64 - 1.0));
                w * w
            })
            .collect();
        let phi: Vec<f64> = (0..n_osc).map(|i| 2.0 * PI * i as f64 / n_osc as f64).collect();
        let ctrl = [0, n_osc / 3, 2 * n_osc / 3];
        let params = SPECS.iter().map(|s| (s.name.to_string(), p.value(s.name))).collect();
        // Time is the azimuth ψ (one revolution is 2π); displacements, rates and forces are
        // nondimensional, so they carry no unit and none is an angle.
        let spec = ModelSpec {
            steps_per_period: steps as usize,
            targets: vec![p.value("target"); 3],
            state_names: (0..n_osc).map(|i| format!("q{i}")).chain((0..n_osc).map(|i| format!("q{i}_dot"))).collect(),
            control_names: ctrl.iter().map(|i| format!("u{i}")).collect(),
            constraint_names: ctrl.iter().map(|i| format!("q{i}_mean")).collect(),
            time_unit: "rad".into(),
            rate_unit: "per rev".into(),
            parameters: params,
            ..ModelSpec::new("ring", 2 * n_osc, 3, 3, 2.0 * PI)
        }
        .validated()?;
        Ok(Ring {
            n_osc,
            damping: p.value("damping"),
            eps: p.value("eps"),
            kappa: p.value("kappa"),
            cubic: p.value("cubic"),
            f0: p.value("f0"),
            w2,
            cphi: phi.iter().map(|v| v.cos()).collect(),
            sphi: phi.iter().map(|v| v.sin()).collect(),
            ctrl,
            spec,
        })
    }

    /// The oscillators the three controls act on.
    pub fn controlled(&self) -> [usize; 3] {
        self.ctrl
    }

    /// The stiffness k_i(ψ) = ω_i²(1 + ε cos(ψ + φ_i)) of oscillator i at (sin ψ, cos ψ).
    #[inline(always)]
    fn stiffness(&self, i: usize, s: f64, c: f64) -> f64 {
        self.w2[i] * (1.0 + self.eps * (c * self.cphi[i] - s * self.sphi[i]))
    }
}

impl Model for Ring {
    fn spec(&self) -> &ModelSpec {
        &self.spec
    }
    fn rhs(&self, psi: f64, x: &[f64], th: &[f64], dx: &mut [f64]) -> std::result::Result<(), ModelError> {
        let no = self.n_osc;
        let (s, c) = psi.sin_cos();
        let (q, v) = x.split_at(no);
        let (dq, dv) = dx.split_at_mut(no);
        dq.copy_from_slice(v);
        let (cd, kap, al, f0) = (self.damping, self.kappa, self.cubic, self.f0);
        for i in 0..no {
            let qm = q[if i == 0 { no - 1 } else { i - 1 }];
            let qp = q[if i + 1 == no { 0 } else { i + 1 }];
            let load = f0 * (1.0 + s * self.cphi[i] + c * self.sphi[i]);
            let qi = q[i];
            dv[i] = load - cd * v[i] - self.stiffness(i, s, c) * qi - al * qi * qi * qi - kap * (2.0 * qi - qm - qp);
        }
        for (j, &i) in self.ctrl.iter().enumerate() {
            dv[i] += th[j];
        }
        Ok(())
    }
    fn constraints(&self, _psi: f64, x: &[f64], _th: &[f64], g: &mut [f64]) -> std::result::Result<(), ModelError> {
        for (j, &i) in self.ctrl.iter().enumerate() {
            g[j] = x[i];
        }
        Ok(())
    }
    fn tangent(&self) -> Option<&dyn Tangent> {
        Some(self)
    }
}

impl Tangent for Ring {
    fn rhs_tangent(&self, psi: f64, x: &[f64], th: &[f64], k: usize, xt: &[f64], tht: &[f64], dx: &mut [f64], dxt: &mut [f64]) -> std::result::Result<(), ModelError> {
        self.rhs(psi, x, th, dx)?;
        let (no, n) = (self.n_osc, 2 * self.n_osc);
        let (s, c) = psi.sin_cos();
        let (cd, kap) = (self.damping, self.kappa);
        // the diagonal of ∂q''/∂q, once for all directions
        let diag: Vec<f64> = (0..no).map(|i| self.stiffness(i, s, c) + 3.0 * self.cubic * x[i] * x[i] + 2.0 * kap).collect();
        for j in 0..k {
            let col = &xt[j * n..(j + 1) * n];
            let (tq, tv) = col.split_at(no);
            let out = &mut dxt[j * n..(j + 1) * n];
            let (oq, ov) = out.split_at_mut(no);
            oq.copy_from_slice(tv);
            ov[0] = -cd * tv[0] - diag[0] * tq[0] + kap * (tq[no - 1] + tq[1]);
            for i in 1..no - 1 {
                ov[i] = -cd * tv[i] - diag[i] * tq[i] + kap * (tq[i - 1] + tq[i + 1]);
            }
            ov[no - 1] = -cd * tv[no - 1] - diag[no - 1] * tq[no - 1] + kap * (tq[no - 2] + tq[0]);
            for (l, &i) in self.ctrl.iter().enumerate() {
                ov[i] += tht[3 * j + l];
            }
        }
        Ok(())
    }
    fn constraints_tangent(&self, psi: f64, x: &[f64], th: &[f64], k: usize, xt: &[f64], _tht: &[f64], g: &mut [f64], gt: &mut [f64]) -> std::result::Result<(), ModelError> {
        self.constraints(psi, x, th, g)?;
        let n = 2 * self.n_osc;
        for j in 0..k {
            for (l, &i) in self.ctrl.iter().enumerate() {
                gt[3 * j + l] = xt[j * n + i];
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::MapOptions;
    use crate::jacobian::{jacobian, Difference, JacobianOptions};

    fn ring(n: f64) -> Ring {
        Ring::new(&[("n".into(), n)]).unwrap()
    }

    #[test]
    fn shapes_names_and_validation() {
        let m = ring(10.0);
        assert_eq!((m.n_states(), m.n_controls(), m.n_constraints()), (10, 3, 3));
        assert_eq!(m.controlled(), [0, 1, 3]);
        assert_eq!(m.state_names()[5], "q0_dot");
        assert_eq!(m.constraint_names(), ["q0_mean", "q1_mean", "q3_mean"]);
        assert!(Ring::new(&[("n".into(), 11.0)]).unwrap_err().to_string().contains("even integer"));
        assert!(Ring::new(&[("n".into(), 2.0)]).is_err());
        assert!(crate::models::builtin("ring", &[("n".into(), 1000.0)], "").is_ok());
    }

    #[test]
    fn tangent_matches_central_differences_and_orbit_is_stable() {
        let m = ring(16.0);
        let x0: Vec<f64> = (0..16).map(|i| 0.05 * ((i as f64) * 0.7).sin()).collect();
        let th = [0.1, -0.05, 0.02];
        let map = MapOptions::new();
        let fd = jacobian(&m, &x0, &th, &map, &JacobianOptions::default()).unwrap();
        let ex = jacobian(&m, &x0, &th, &map, &JacobianOptions { difference: Difference::Exact, ..Default::default() }).unwrap();
        let d = (&fd.j - &ex.j).norm_max();
        assert!(d < 1e-8, "exact vs central {d}");
        let phi = crate::discrete::monodromy(ex.j.as_ref(), 16);
        let r = crate::linalg::spectral_radius(phi.as_ref()).unwrap();
        assert!(r < 0.6, "spectral radius {r}");
    }
}
