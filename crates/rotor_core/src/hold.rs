//! A model whose chosen states are held, on average over each sampling interval, at chosen
//! values: the means (1/τ)∫x_i dt become trim constraints with those targets.
//!
//! Stabilization by feedback on Δx reaches *a* periodic solution, not a particular one (the
//! ground-resonance body settles leaning in roll under a steady roll moment). Holding the mean
//! roll at zero adds it to the discrete model as the integrated error of Eq. (11), so that the
//! loop brings the body back upright. The held model has the same states, controls, right-hand
//! side and exact tangent as the model it wraps; only its constraints differ.

use crate::error::{Error, ModelError, Result};
use crate::model::{Batch, Model, ModelSpec, Tangent};
use std::sync::Arc;

/// `inner` with the constraints g_j = mean of x_{i_j} over the sampling interval, targets d_j.
pub struct Held {
    inner: Arc<dyn Model>,
    index: Vec<usize>,
    spec: ModelSpec,
}

impl Held {
    /// Hold the states named in `held` at their values; the model's own constraints, if any, are
    /// replaced (a stabilization problem has none). Unknown or repeated names, non-finite targets
    /// and an empty list are errors naming the offender.
    pub fn new(inner: Arc<dyn Model>, held: &[(String, f64)]) -> Result<Self> {
        let base = inner.spec();
        if held.is_empty() {
            return Err(Error::invalid("hold", "names no state"));
        }
        let mut index = Vec::with_capacity(held.len());
        for (name, target) in held {
            let Some(i) = base.state_names.iter().position(|s| s == name) else {
                return Err(Error::invalid(
                    format!("hold of model '{}'", base.name),
                    format!("'{name}' is not a state; the states are: {}", base.state_names.join(", ")),
                ));
            };
            if index.contains(&i) {
                return Err(Error::invalid(format!("hold of model '{}'", base.name), format!("'{name}' is held twice")));
            }
            if !target.is_finite() {
                return Err(Error::invalid(format!("hold target of '{name}'"), format!("{target} is not finite")));
            }
            index.push(i);
        }
        let mut spec = base.clone();
        spec.n_constraints = index.len();
        spec.targets = held.iter().map(|(_, v)| *v).collect();
        spec.constraint_names = held.iter().map(|(n, _)| format!("mean_{n}")).collect();
        spec.constraint_units = index.iter().map(|&i| base.state_units[i].clone()).collect();
        spec.constraint_angles = index.iter().map(|&i| base.state_angles[i]).collect();
        spec.constraints = "hold".into();
        Ok(Held { inner, index, spec })
    }

    fn fill(&self, x: &[f64], g: &mut [f64]) {
        for (gj, &i) in g.iter_mut().zip(&self.index) {
            *gj = x[i];
        }
    }
}

impl Model for Held {
    fn spec(&self) -> &ModelSpec {
        &self.spec
    }
    fn passages_per_period(&self) -> usize {
        self.inner.passages_per_period()
    }
    fn relabel_passage(&self, x: &mut [f64]) {
        self.inner.relabel_passage(x)
    }
    fn rhs(&self, t: f64, x: &[f64], theta: &[f64], dx: &mut [f64]) -> std::result::Result<(), ModelError> {
        self.inner.rhs(t, x, theta, dx)
    }
    fn constraints(&self, _t: f64, x: &[f64], _theta: &[f64], g: &mut [f64]) -> std::result::Result<(), ModelError> {
        self.fill(x, g);
        Ok(())
    }
    fn rhs_and_constraints(&self, t: f64, x: &[f64], theta: &[f64], dx: &mut [f64], g: &mut [f64]) -> std::result::Result<(), ModelError> {
        self.inner.rhs(t, x, theta, dx)?;
        self.fill(x, g);
        Ok(())
    }
    fn tangent(&self) -> Option<&dyn Tangent> {
        self.inner.tangent().map(|_| self as &dyn Tangent)
    }
    fn batch(&self) -> Option<&dyn Batch> {
        self.inner.batch().map(|_| self as &dyn Batch)
    }
}

impl Tangent for Held {
    fn rhs_tangent(&self, t: f64, x: &[f64], theta: &[f64], k: usize, xt: &[f64], tht: &[f64], dx: &mut [f64], dxt: &mut [f64]) -> std::result::Result<(), ModelError> {
        let inner = self.inner.tangent().expect("Held::tangent() is Some only when the inner model's is");
        inner.rhs_tangent(t, x, theta, k, xt, tht, dx, dxt)
    }
    fn constraints_tangent(&self, _t: f64, x: &[f64], _theta: &[f64], k: usize, xt: &[f64], _tht: &[f64], g: &mut [f64], gt: &mut [f64]) -> std::result::Result<(), ModelError> {
        let (n, c) = (self.spec.n_states, self.index.len());
        self.fill(x, g);
        for col in 0..k {
            for (j, &i) in self.index.iter().enumerate() {
                gt[col * c + j] = xt[col * n + i];
            }
        }
        Ok(())
    }
}

impl Batch for Held {
    fn rhs_batch(&self, t: f64, x: &[f64], theta: &[f64], k: usize, dx: &mut [f64]) -> std::result::Result<(), ModelError> {
        let inner = self.inner.batch().expect("Held::batch() is Some only when the inner model's is");
        inner.rhs_batch(t, x, theta, k, dx)
    }
    fn constraints_batch(&self, _t: f64, x: &[f64], _theta: &[f64], k: usize, g: &mut [f64]) -> std::result::Result<(), ModelError> {
        let (n, c) = (self.spec.n_states, self.index.len());
        for col in 0..k {
            self.fill(&x[col * n..(col + 1) * n], &mut g[col * c..(col + 1) * c]);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{period_map, MapOptions};
    use crate::jacobian::{jacobian, Difference, JacobianOptions};

    fn gr() -> Arc<dyn Model> {
        Arc::from(crate::models::builtin("ground-resonance", &[], "").unwrap())
    }

    #[test]
    fn the_constraint_is_the_period_mean_of_the_state() {
        let m = gr();
        let roll = m.state_names().iter().position(|s| s == "roll").unwrap();
        let h = Held::new(m.clone(), &[("roll".into(), 0.0)]).unwrap();
        let mut x0 = vec![0.0; m.n_states()];
        x0[roll] = 0.01;
        let o = MapOptions::default();
        let s = period_map(&h, &x0, &[0.0], &o).unwrap();
        let free = period_map(m.as_ref(), &x0, &[0.0], &o).unwrap();
        assert_eq!(s.x, free.x, "the held model moves as the model it wraps");
        // the mean of a decaying/oscillating roll lies between its extremes over the period
        assert!(s.g[0].abs() <= 0.01 * 1.5 && s.g[0].is_finite());
    }

    #[test]
    fn the_exact_constraint_rows_match_finite_differences() {
        // flap-lag-torsion has the exact tangent; its own constraints are replaced by the holds
        let m: Arc<dyn Model> = Arc::from(crate::models::builtin("flap-lag-torsion", &[], "").unwrap());
        let names = m.state_names();
        let h = Held::new(m.clone(), &[(names[0].clone(), 0.01), (names[2].clone(), 0.0)]).unwrap();
        assert!(h.tangent().is_some());
        let (n, nc) = (h.n_states(), h.n_controls());
        let x0: Vec<f64> = (0..n).map(|i| 1e-3 * (i as f64 + 1.0).sin()).collect();
        let th = vec![0.05; nc];
        let o = MapOptions::default();
        let exact = jacobian(&h, &x0, &th, &o, &JacobianOptions { difference: Difference::Exact, ..Default::default() }).unwrap();
        let fd = jacobian(&h, &x0, &th, &o, &JacobianOptions { difference: Difference::Central, ..Default::default() }).unwrap();
        for i in n..n + 2 {
            for j in 0..n + nc {
                let (a, b) = (exact.j[(i, j)], fd.j[(i, j)]);
                assert!((a - b).abs() <= 1e-6 * (1.0 + b.abs()), "J[{i},{j}]: exact {a} vs FD {b}");
            }
        }
    }

    #[test]
    fn bad_names_are_errors_naming_them() {
        let e = Held::new(gr(), &[("bogus".into(), 0.0)]).err().unwrap().to_string();
        assert!(e.contains("'bogus' is not a state"), "{e}");
        let e = Held::new(gr(), &[("roll".into(), 0.0), ("roll".into(), 1.0)]).err().unwrap().to_string();
        assert!(e.contains("held twice"), "{e}");
        assert!(Held::new(gr(), &[]).is_err());
    }
}
