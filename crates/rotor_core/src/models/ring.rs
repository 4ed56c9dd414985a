//! `ring`: a scalable test model — N = n/2 coupled periodic oscillators on a ring.
//!
//! ```text
//! q_i'' + c_i q_i' + ω_i²(1 + ε cos(ψ + φ_i)) q_i + α q_i³ + κ(2q_i − q_{i−1} − q_{i+1})
//!     = f0 (1 + sin(ψ + φ_i)) + Σ_j u_j δ_{i, i_j},
//! ω_i = ω (1 + s (2i/(N−1) − 1)),   φ_i = 2πi/N,   indices mod N,
//! c_i = c, except c_u = `unstable_damping` for the one oscillator u = `unstable` (if ≥ 0),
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
//! `unstable = u ≥ 0` gives oscillator u the damping `unstable_damping` (negative: it feeds
//! energy in). Uncoupled (κ = 0) that oscillator's free response grows by the multiplier
//! |Λ| = e^{−c_u π} per revolution whatever ε (Liouville: det Φ_u = e^{−2π c_u} for its 2 × 2
//! block, whose multipliers are a complex pair away from the parametric resonances); coupled, det Φ =
//! e^{−2π Σ c_i} still, and an oscillator with c_u < 0 next to the controls makes an unstable ring
//! that the auto-pilot and the black-box loop must stabilize while they trim it.
//!
//! States: x = (q_0 … q_{N−1}, q_0' … q_{N−1}') (displacements first: the right-hand side and its
//! tangent are then unit-stride loops). The cubic term α keeps the model (mildly) nonlinear. Its
//! tangent (the exact Jacobian) is written by hand and costs O(n) per direction.

use super::ModelInfo;
use crate::error::{Error, ModelError, Result};
use crate::model::{Tangent, Model, ModelSpec, ParamSpec, Params};
use std::f64::consts::PI;

const SPECS: &[ParamSpec] = &[
    ParamSpec::new("n", 20.0, 6.0, 200000.0, "number of states (even: n/2 oscillators)"),
    ParamSpec::new("omega", 1.5, 0.1, 10.0, "mean natural frequency ω, per rev"),
    ParamSpec::new("spread", 0.2, 0.0, 0.9, "relative spread s of the natural frequencies along the ring"),
    ParamSpec::new("damping", 0.3, 0.0, 10.0, "viscous damping c, per rev"),
    ParamSpec::new("eps", 0.2, 0.0, 0.9, "once-per-rev stiffness modulation ε"),
    ParamSpec::new("kappa", 0.2, 0.0, 10.0, "nearest-neighbour coupling stiffness κ, per rev²"),
    ParamSpec::new("cubic", 0.1, 0.0, 10.0, "cubic (hardening) stiffness α"),
    ParamSpec::new("f0", 0.1, -10.0, 10.0, "amplitude of the once-per-rev load on every oscillator"),
    ParamSpec::new("target", 0.05, -10.0, 10.0, "desired mean displacement of the controlled oscillators"),
    ParamSpec::new("steps", 64.0, 4.0, 100000.0, "default RK4 steps per revolution"),
    ParamSpec::new("unstable", -1.0, -1.0, 99999.0, "index u of the oscillator with damping unstable_damping (−1: none)"),
    ParamSpec::new("unstable_damping", -0.15, -10.0, 10.0, "damping c_u of oscillator u (negative: unstable), per rev"),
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
    /// The oscillator with its own damping, and c − c_u (added to its q'' as (c − c_u) q').
    unstable: Option<usize>,
    damping_excess: f64,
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
        let u = p.value("unstable");
        if u.fract() != 0.0 || u >= n_osc as f64 {
            return Err(Error::invalid(
                "parameter 'unstable' of model 'ring'",
                format!("{u} must be −1 (none) or an integer oscillator index below n/2 = {n_osc}"),
            ));
        }
        let unstable = (u >= 0.0).then_some(u as usize);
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
            unstable,
            damping_excess: p.value("damping") - p.value("unstable_damping"),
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

    /// The oscillator with its own damping `unstable_damping`, if any.
    pub fn unstable(&self) -> Option<usize> {
        self.unstable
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
        if let Some(u) = self.unstable {
            dv[u] += self.damping_excess * v[u];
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
            if let Some(u) = self.unstable {
                ov[u] += self.damping_excess * tv[u];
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
    use faer::Mat;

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

    fn monodromy_of(m: &Ring) -> Mat<f64> {
        let n = m.n_states();
        let ex = jacobian(m, &vec![0.0; n], &[0.0; 3], &MapOptions::new(), &JacobianOptions { difference: Difference::Exact, ..Default::default() }).unwrap();
        crate::discrete::monodromy(ex.j.as_ref(), n)
    }

    #[test]
    fn negative_damping_grows_at_the_predicted_rate() {
        // uncoupled and linear: oscillator 2's 2×2 block has det e^{−2π c_u} (Liouville) and
        // complex multipliers, so |Λ| = e^{−c_u π}; every other block e^{−cπ}
        let cu = -0.2;
        let given = |kappa: f64| -> Vec<(String, f64)> {
            [("n", 16.0), ("kappa", kappa), ("cubic", 0.0), ("f0", 0.0), ("steps", 256.0), ("unstable", 2.0), ("unstable_damping", cu)]
                .iter()
                .map(|(k, v)| (k.to_string(), *v))
                .collect()
        };
        let m = Ring::new(&given(0.0)).unwrap();
        assert_eq!(m.unstable(), Some(2));
        let phi = monodromy_of(&m);
        let rate = (-cu * PI).exp();
        let r = crate::linalg::spectral_radius(phi.as_ref()).unwrap();
        assert!((r - rate).abs() < 1e-7 * rate, "spectral radius {r}, predicted {rate}");
        let block = Mat::from_fn(2, 2, |i, j| phi[(2 + 8 * i, 2 + 8 * j)]);
        let eig = crate::linalg::eigenvalues(block.as_ref()).unwrap();
        assert!(eig.iter().all(|l| l.im.abs() > 1e-3 && (l.norm() - rate).abs() < 1e-7 * rate), "{eig:?}");
        // the free response itself: 40 revolutions from q_2 = 1e-9, by the period map
        let mut x = vec![0.0_f64; 16];
        x[2] = 1e-9;
        let e0 = (x[2] * x[2] + x[10] * x[10]).sqrt();
        let mut amp = Vec::new();
        for _ in 0..40 {
            x = crate::integrate::period_map(&m, &x, &[0.0; 3], &MapOptions::new()).unwrap().x;
            amp.push((x[2] * x[2] + x[10] * x[10]).sqrt() / e0);
        }
        // the norm of M^k x0 is rate^k times a bounded, oscillating factor: its geometric mean
        // growth over revolutions 20..40 is the rate to within that factor's 20th root
        let growth = (amp[39] / amp[19]).powf(1.0 / 20.0);
        assert!((growth / rate - 1.0).abs() < 0.02, "free response grows by {growth} per rev, predicted {rate}");
        assert!(amp[39] > 10.0);
        // coupled: det Φ = e^{−2π Σ c_i} (Liouville; RK4 at 256 steps keeps it to ~1e-7
        // relative), and the ring is still unstable (ρ ≈ 1.50 here: κ spreads the mode onto
        // damped neighbours; c_u = −0.07 would give ρ ≈ 0.91)
        let m = Ring::new(&given(0.2)).unwrap();
        let phi = monodromy_of(&m);
        let eig = crate::linalg::eigenvalues(phi.as_ref()).unwrap();
        let logdet: f64 = eig.iter().map(|l| l.norm().ln()).sum();
        let predicted = -2.0 * PI * (7.0 * 0.3 + cu);
        assert!((logdet - predicted).abs() < 1e-5, "log|det Φ| = {logdet}, Liouville {predicted}");
        assert!(crate::linalg::spectral_radius(phi.as_ref()).unwrap() > 1.0);
    }

    #[test]
    fn unstable_index_is_validated() {
        let bad = |u: f64| Ring::new(&[("n".into(), 10.0), ("unstable".into(), u)]).unwrap_err().to_string();
        assert!(bad(5.0).contains("'unstable'"), "{}", bad(5.0));
        assert!(bad(1.5).contains("below n/2 = 5"));
        assert!(Ring::new(&[("n".into(), 10.0), ("unstable".into(), -2.0)]).is_err());
        assert_eq!(Ring::new(&[("n".into(), 10.0), ("unstable".into(), 4.0)]).unwrap().unstable(), Some(4));
        assert_eq!(ring(10.0).unstable(), None);
    }

    #[test]
    fn largest_ring_builds_and_one_period_stays_bounded() {
        // n = 200,000 (the parameter's maximum): one revolution by RK4 at the default 64 steps,
        // from rest with the load on, stays bounded (the fastest mode, ω_max²(1 + ε) + 4κ, gives
        // h|λ| ≈ 0.2, far inside RK4's stability limit whatever n)
        let m = ring(200000.0);
        let x = crate::integrate::period_map(&m, &vec![0.0; 200000], &[0.0; 3], &MapOptions::new()).unwrap().x;
        assert!(x.iter().all(|v| v.is_finite() && v.abs() < 1.0));
    }
}
