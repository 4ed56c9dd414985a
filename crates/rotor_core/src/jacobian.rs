//! Finite-difference Jacobian of the period map F(x0, Θ) = [x(τ) − x0; g − d] with respect to
//! [x0; Θ], its columns computed in parallel.
//!
//! Step rule (as in argmin's `finitediff`): for variable v_j the step is
//! h_j = s·max(|v_j|, 1) with s = √ε ≈ 1.5e-8 for forward differences (truncation O(h) and
//! round-off O(ε/h) balance there) and s = ∛ε ≈ 6.1e-6 for central differences (truncation O(h²)),
//! then rounded so that v_j + h_j − v_j = h_j exactly. The caller may scale s (`rel_step`).
//! Central differences are the default: they resolve multipliers down to about 1e-10.
//!
//! [`Difference::Exact`] differentiates the discrete RK4 map itself (its discrete variational
//! equations, [`period_map_tangent`]) for models that provide a [`crate::model::Tangent`] (the
//! built-in ones, through dual numbers or by hand): no step to choose, exact to round-off, so
//! multipliers down to ~1e-15·‖Φ‖ are resolved. The n + m directions are split into chunks of
//! [`EXACT_CHUNK`] columns integrated in parallel (each chunk re-integrates the O(n) base
//! trajectory, and its n × chunk tangent block stays in cache).

use crate::error::{Error, Result};
use crate::integrate::{period_map, period_map_batch, period_map_tangent, MapOptions, Sample};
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
    /// The exact derivative of the discrete RK4 map (models with a [`crate::model::Tangent`]).
    Exact,
}

/// Columns per parallel chunk of the exact Jacobian.
pub const EXACT_CHUNK: usize = 16;

/// How to compute the Jacobian: by which difference (or exactly), with which step, on how many
/// threads.
#[derive(Debug, Clone, Default)]
pub struct JacobianOptions {
    /// Forward or central differences, or the exact derivative of the RK4 map.
    pub difference: Difference,
    /// Multiplies the default relative step (√ε forward, ∛ε central); `None` = 1.
    pub rel_step: Option<f64>,
    /// Integrate the columns one after another instead of in parallel.
    pub serial: bool,
    /// Threads for the columns; `None` uses rayon's global pool (`RAYON_NUM_THREADS`).
    pub threads: Option<usize>,
}

/// The old name of [`JacobianOptions`] (it also selects the exact Jacobian, which is no
/// finite difference).
#[deprecated(since = "0.1.0", note = "renamed JacobianOptions")]
pub type FdOptions = JacobianOptions;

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
pub fn jacobian(model: &dyn Model, x0: &[f64], theta: &[f64], map: &MapOptions, fd: &JacobianOptions) -> Result<Jacobian> {
    let (n, m, c) = (model.n_states(), model.n_controls(), model.n_constraints());
    if x0.len() != n {
        return Err(Error::length("x0", n, x0.len()));
    }
    if theta.len() != m {
        return Err(Error::length("controls", m, theta.len()));
    }
    if fd.difference == Difference::Exact {
        return exact_jacobian(model, x0, theta, map, fd);
    }
    let scale = fd.rel_step.unwrap_or(1.0);
    if !(scale.is_finite() && scale > 0.0) {
        return Err(Error::invalid("rel_step", format!("{scale} must be finite and positive")));
    }
    let s = scale
        * match fd.difference {
            Difference::Forward => f64::EPSILON.sqrt(),
            Difference::Central => f64::EPSILON.cbrt(),
            Difference::Exact => unreachable!("handled above"),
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
        Difference::Central | Difference::Exact => &[1.0, -1.0],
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
                Difference::Central | Difference::Exact => (f[1 + 2 * j][i] - f[2 + 2 * j][i]) / (2.0 * steps[j]),
            };
        }
    }
    let base = samples.into_iter().next().expect("base point");
    Ok(Jacobian { j: jm, f: f.swap_remove(0), base })
}

/// The exact Jacobian through the RK4 stages; see the module docs.
fn exact_jacobian(model: &dyn Model, x0: &[f64], theta: &[f64], map: &MapOptions, fd: &JacobianOptions) -> Result<Jacobian> {
    let (n, m, c) = (model.n_states(), model.n_controls(), model.n_constraints());
    let nv = n + m;
    let chunk = if fd.serial { nv.max(1) } else { EXACT_CHUNK };
    let starts: Vec<usize> = (0..nv).step_by(chunk.max(1)).collect();
    let one = |&j0: &usize| {
        let k = chunk.min(nv - j0);
        let mut xt = vec![0.0; n * k];
        let mut tht = vec![0.0; m * k];
        for col in 0..k {
            let j = j0 + col;
            if j < n {
                xt[col * n + j] = 1.0;
            } else {
                tht[col * m + (j - n)] = 1.0;
            }
        }
        period_map_tangent(model, x0, theta, &xt, &tht, k, map)
    };
    let parts: Vec<_> = if fd.serial || starts.len() == 1 {
        starts.iter().map(one).collect::<Result<_>>()?
    } else {
        match fd.threads {
            Some(t) => pool(t)?.install(|| starts.par_iter().map(one).collect::<Result<_>>())?,
            None => starts.par_iter().map(one).collect::<Result<_>>()?,
        }
    };
    let rows = n + c;
    let mut jm = Mat::<f64>::zeros(rows, nv);
    for (&j0, p) in starts.iter().zip(&parts) {
        let k = chunk.min(nv - j0);
        for col in 0..k {
            let j = j0 + col;
            for i in 0..n {
                jm[(i, j)] = p.xt[col * n + i] - if i == j { 1.0 } else { 0.0 };
            }
            for i in 0..c {
                jm[(n + i, j)] = p.gt[col * c + i];
            }
        }
    }
    let base = parts.into_iter().next().map(|p| p.sample).ok_or_else(|| Error::invalid("model", "has no states or controls"))?;
    let f = residual(model, x0, &base);
    Ok(Jacobian { j: jm, f, base })
}

/// A rayon pool of `t` threads, built once per thread count and reused.
fn pool(t: usize) -> Result<std::sync::Arc<rayon::ThreadPool>> {
    use std::collections::HashMap;
    use std::sync::{Arc, Mutex, OnceLock};
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    let t = t.max(1);
    let mut pools = POOLS.get_or_init(|| Mutex::new(HashMap::new())).lock().unwrap_or_else(|e| e.into_inner());
    if let Some(p) = pools.get(&t) {
        return Ok(p.clone());
    }
    let p = Arc::new(rayon::ThreadPoolBuilder::new().num_threads(t).build().map_err(|e| Error::invalid("threads", e.to_string()))?);
    pools.insert(t, p.clone());
    Ok(p)
}

/// Integrate many [x0; Θ] points: in lockstep for models with a [`crate::model::Batch`], else in
/// parallel.
pub fn integrate_points(model: &dyn Model, points: &[Vec<f64>], n: usize, map: &MapOptions, fd: &JacobianOptions) -> Result<Vec<Sample>> {
    if model.batch().is_some() {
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
        Some(t) => pool(t)?.install(|| points.par_iter().map(one).collect()),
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
        let c = jacobian(&m, &x0, &th, &map, &JacobianOptions::default()).unwrap();
        let s = jacobian(&m, &x0, &th, &map, &JacobianOptions { serial: true, ..Default::default() }).unwrap();
        let t1 = jacobian(&m, &x0, &th, &map, &JacobianOptions { threads: Some(1), ..Default::default() }).unwrap();
        let f = jacobian(&m, &x0, &th, &map, &JacobianOptions { difference: Difference::Forward, ..Default::default() }).unwrap();
        assert_eq!(c.j, s.j);
        assert_eq!(c.j, t1.j);
        assert_eq!((c.j.nrows(), c.j.ncols()), (5, 5));
        let diff = (&c.j - &f.j).norm_max();
        assert!(diff < 1e-6, "forward vs central {diff}");
        // flap is linear: the control columns are exact up to round-off in either scheme.
        let th2 = [0.2, 0.0, 0.0];
        let c2 = jacobian(&m, &x0, &th2, &map, &JacobianOptions::default()).unwrap();
        assert!((&c.j - &c2.j).norm_max() < 1e-8);
    }

    fn exact() -> JacobianOptions {
        JacobianOptions { difference: Difference::Exact, ..Default::default() }
    }

    #[test]
    fn exact_is_the_derivative_of_the_discrete_map_of_a_linear_model() {
        // flap is affine in [x0; Θ], so is its RK4 map: a difference with a unit step is then
        // exact up to round-off, with no truncation error, and must equal the exact Jacobian.
        let m = Flap::new(&[]).unwrap();
        let map = MapOptions::new();
        let (x0, th) = ([0.02, 0.01], [0.1, -0.01, 0.02]);
        let ex = jacobian(&m, &x0, &th, &map, &exact()).unwrap();
        let big = jacobian(&m, &x0, &th, &map, &JacobianOptions { difference: Difference::Forward, rel_step: Some(1.0 / f64::EPSILON.sqrt()), ..Default::default() }).unwrap();
        let d = (&ex.j - &big.j).norm_max();
        assert!(d < 1e-13, "exact vs unit-step difference {d}");
        // the base point is the map's value
        let s = period_map(&m, &x0, &th, &map).unwrap();
        for (a, b) in s.x.iter().zip(&ex.base.x) {
            assert!((a - b).abs() < 1e-15);
        }
        // serial, chunked and single-thread runs agree exactly
        let ser = jacobian(&m, &x0, &th, &map, &JacobianOptions { serial: true, ..exact() }).unwrap();
        assert_eq!(ser.j, ex.j);
        assert_eq!(ser.f, ex.f);
    }

    #[test]
    fn exact_agrees_with_central_differences_on_flap_lag_torsion() {
        use crate::models::flap_lag_torsion::FlapLagTorsion;
        let map = MapOptions::new();
        let x0 = [0.025, 0.01, 0.015, 0.009, 0.06, 0.07];
        let th = [0.04, -0.026, 0.01];
        for set in ["coning", "thrust"] {
            let m = FlapLagTorsion::new(&[], set).unwrap();
            let ex = jacobian(&m, &x0, &th, &map, &exact()).unwrap();
            let ce = jacobian(&m, &x0, &th, &map, &JacobianOptions::default()).unwrap();
            let d = (&ex.j - &ce.j).norm_max();
            assert!(d < 1e-8, "{set}: exact vs central {d}");
            // chunked in parallel = one chunk serially
            let ser = jacobian(&m, &x0, &th, &map, &JacobianOptions { serial: true, ..exact() }).unwrap();
            assert!((&ser.j - &ex.j).norm_max() < 1e-15);
        }
    }

    #[test]
    fn exact_hover_multipliers_are_the_rk4_closed_form() {
        // In hover (μ = 0) flap is x' = A x + b with constant A; the RK4 map's monodromy is
        // R(hA)^N, R(z) = 1 + z + z²/2 + z³/6 + z⁴/24, so its multipliers are R(hλ)^N for the
        // roots λ = −γ/16 ± i√(P − (γ/16)²) of A. With γ = 40 and few steps the multipliers are
        // ~1e-13: FD at ∛ε relative step cannot resolve them, the exact Jacobian does.
        use faer::c64;
        for (gamma, steps) in [(5.0, 128usize), (40.0, 64)] {
            let m = Flap::new(&[("mu".into(), 0.0), ("gamma".into(), gamma)]).unwrap();
            let map = MapOptions { steps_per_period: Some(steps), ..Default::default() };
            let ex = jacobian(&m, &[0.0, 0.0], &[0.1, 0.0, 0.0], &map, &exact()).unwrap();
            let phi = crate::discrete::monodromy(ex.j.as_ref(), 2);
            let fl = crate::floquet::Floquet::new(phi.as_ref(), 2.0 * std::f64::consts::PI).unwrap();
            let (g16, p) = (gamma / 16.0, 1.1025f64);
            let h = 2.0 * std::f64::consts::PI / steps as f64;
            let want: Vec<c64> = [1.0, -1.0]
                .iter()
                .map(|sg| {
                    let root = c64::new(g16 * g16 - p, 0.0).sqrt() * *sg - g16;
                    let z = root * h;
                    let r = c64::new(1.0, 0.0) + z + z * z * 0.5 + z * z * z * (1.0 / 6.0) + z * z * z * z * (1.0 / 24.0);
                    (0..steps).fold(c64::new(1.0, 0.0), |acc, _| acc * r)
                })
                .collect();
            for w in &want {
                let d = fl.multipliers.iter().map(|z| (z - w).norm()).fold(f64::INFINITY, f64::min);
                assert!(d <= 1e-12 * w.norm() + 1e-15, "γ = {gamma}: {w:?} vs {:?} (|Λ| = {:.2e})", fl.multipliers, w.norm());
            }
        }
    }

    #[test]
    fn exact_is_refused_for_models_without_a_tangent() {
        struct NoTangent(Flap, crate::ModelSpec);
        impl Model for NoTangent {
            fn spec(&self) -> &crate::ModelSpec {
                &self.1
            }
            fn rhs(&self, t: f64, x: &[f64], th: &[f64], dx: &mut [f64]) -> std::result::Result<(), crate::ModelError> {
                self.0.rhs(t, x, th, dx)
            }
        }
        let f = Flap::new(&[]).unwrap();
        let spec = crate::ModelSpec { steps_per_period: 64, name: "plain".into(), ..f.spec().clone() };
        let m = NoTangent(f, spec);
        let e = jacobian(&m, &[0.0; 2], &[0.0; 3], &MapOptions::new(), &exact()).unwrap_err();
        assert!(e.to_string().contains("no exact"), "{e}");
    }
}
