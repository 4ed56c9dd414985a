//! Finite-difference Jacobian of the period map F(x0, Θ) = [x(τ) − x0; g − d] with respect to
//! [x0; Θ], its columns computed in parallel.
//!
//! Step rule (as in argmin's `finitediff`): for variable v_j the step is
//! h_j = s·max(|v_j|, 1) with s = √ε ≈ 1.5e-8 for forward differences (truncation O(h) and
//! round-off O(ε/h) balance there) and s = ∛ε ≈ 6.1e-6 for central differences (truncation O(h²)),
//! then rounded so that v_j + h_j − v_j = h_j exactly. The caller may scale s (`rel_step`).
//! Central differences are the default: they resolve multipliers down to about 1e-10.

use crate::error::{Error, Result};
use crate::integrate::{period_map, period_map_batch, MapOptions, Sample};
use crate::model::Model;
use faer::Mat;
use rayon::prelude::*;

/// Forward or central differences.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Difference {
    /// (F(v + h e_j) − F(v))/h: n + m + 1 integrations.
    Forward,
    /// (F(v + h e_j) − F(v − h e_j))/(2h): 2(n + m) + 1 integrations.
    #[default]
    Central,
}

/// How to difference.
#[derive(Debug, Clone, Default)]
pub struct FdOptions {
    /// Forward or central.
    pub difference: Difference,
    /// Multiplies the default relative step (√ε forward, ∛ε central); `None` = 1.
    pub rel_step: Option<f64>,
    /// Integrate the columns one after another instead of in parallel.
    pub serial: bool,
    /// Threads for the columns; `None` uses rayon's global pool (`RAYON_NUM_THREADS`).
    pub threads: Option<usize>,
}

/// The Jacobian and the map at the base point.
#[derive(Debug, Clone)]
pub struct Jacobian {
    /// J = ∂F/∂[x0; Θ], (n + c) × (n + m).
    pub j: Mat<f64>,
    /// F(x0, Θ) = [x(τ) − x0; g − d] at the base point.
    pub f: Vec<f64>,
    /// The base point's sample (x(τ), g).
    pub base: Sample,
}

/// F = [x(τ) − x0; g − d].
pub fn residual(model: &dyn Model, x0: &[f64], s: &Sample) -> Vec<f64> {
    let d = model.targets();
    let mut f: Vec<f64> = s.x.iter().zip(x0).map(|(a, b)| a - b).collect();
    f.extend(s.g.iter().zip(&d).map(|(a, b)| a - b));
    f
}

/// The Jacobian of the period map by finite differences; see the module docs for the step rule.
pub fn jacobian(model: &dyn Model, x0: &[f64], theta: &[f64], map: &MapOptions, fd: &FdOptions) -> Result<Jacobian> {
    let (n, m, c) = (model.n_states(), model.n_controls(), model.n_constraints());
    if x0.len() != n {
        return Err(Error::length("x0", n, x0.len()));
    }
    if theta.len() != m {
        return Err(Error::length("controls", m, theta.len()));
    }
    let scale = fd.rel_step.unwrap_or(1.0);
    if !(scale.is_finite() && scale > 0.0) {
        return Err(Error::invalid("rel_step", format!("{scale} must be finite and positive")));
    }
    let s = scale
        * match fd.difference {
            Difference::Forward => f64::EPSILON.sqrt(),
            Difference::Central => f64::EPSILON.cbrt(),
        };
    let base_v: Vec<f64> = x0.iter().chain(theta).copied().collect();
    let steps: Vec<f64> = base_v
        .iter()
        .map(|&v| {
            let h = s * v.abs().max(1.0);
            (v + h) - v
        })
        .collect();
    // The points to integrate: the base, then +h (and −h) along each variable.
    let nv = n + m;
    let signs: &[f64] = match fd.difference {
        Difference::Forward => &[1.0],
        Difference::Central => &[1.0, -1.0],
    };
    let mut points: Vec<Vec<f64>> = vec![base_v.clone()];
    for j in 0..nv {
        for &sg in signs {
            let mut p = base_v.clone();
            p[j] += sg * steps[j];
            points.push(p);
        }
    }
    let samples = integrate_points(model, &points, n, map, fd)?;
    let mut f: Vec<Vec<f64>> = points.iter().zip(&samples).map(|(p, s)| residual(model, &p[..n], s)).collect();
    let rows = n + c;
    let mut jm = Mat::<f64>::zeros(rows, nv);
    for j in 0..nv {
        for i in 0..rows {
            jm[(i, j)] = match fd.difference {
                Difference::Forward => (f[1 + j][i] - f[0][i]) / steps[j],
                Difference::Central => (f[1 + 2 * j][i] - f[2 + 2 * j][i]) / (2.0 * steps[j]),
            };
        }
    }
    let base = samples.into_iter().next().expect("base point");
    Ok(Jacobian { j: jm, f: f.swap_remove(0), base })
}

/// Integrate many [x0; Θ] points: in lockstep for batch-preferring models, else in parallel.
pub fn integrate_points(model: &dyn Model, points: &[Vec<f64>], n: usize, map: &MapOptions, fd: &FdOptions) -> Result<Vec<Sample>> {
    if model.prefers_batch() {
        let k = points.len();
        let m = model.n_controls();
        let mut xs = Vec::with_capacity(n * k);
        let mut ths = Vec::with_capacity(m * k);
        for p in points {
            xs.extend_from_slice(&p[..n]);
            ths.extend_from_slice(&p[n..]);
        }
        return period_map_batch(model, &xs, &ths, k, map);
    }
    let one = |p: &Vec<f64>| period_map(model, &p[..n], &p[n..], map);
    if fd.serial {
        return points.iter().map(one).collect();
    }
    match fd.threads {
        Some(t) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t.max(1))
                .build()
                .map_err(|e| Error::invalid("threads", e.to_string()))?;
            pool.install(|| points.par_iter().map(one).collect())
        }
        None => points.par_iter().map(one).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::flap::Flap;

    #[test]
    fn parallel_serial_forward_central_agree() {
        let m = Flap::new(&[]).unwrap();
        let map = MapOptions::new();
        let x0 = [0.02, 0.01];
        let th = [0.1, -0.01, 0.02];
        let c = jacobian(&m, &x0, &th, &map, &FdOptions::default()).unwrap();
        let s = jacobian(&m, &x0, &th, &map, &FdOptions { serial: true, ..Default::default() }).unwrap();
        let t1 = jacobian(&m, &x0, &th, &map, &FdOptions { threads: Some(1), ..Default::default() }).unwrap();
        let f = jacobian(&m, &x0, &th, &map, &FdOptions { difference: Difference::Forward, ..Default::default() }).unwrap();
        assert_eq!(c.j, s.j);
        assert_eq!(c.j, t1.j);
        assert_eq!((c.j.nrows(), c.j.ncols()), (5, 5));
        let diff = (&c.j - &f.j).norm_max();
        assert!(diff < 1e-6, "forward vs central {diff}");
        // flap is linear: the control columns are exact up to round-off in either scheme.
        let th2 = [0.2, 0.0, 0.0];
        let c2 = jacobian(&m, &x0, &th2, &map, &FdOptions::default()).unwrap();
        assert!((&c.j - &c2.j).norm_max() < 1e-8);
    }
}
