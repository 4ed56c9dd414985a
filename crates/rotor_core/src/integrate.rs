//! Fixed-step RK4 over one sampling interval, with the constraint time-averages integrated by the
//! same stages, optional dense output, and a lockstep (batched) variant.
//!
//! For the augmented system x' = f(x, t, Θ), q' = G(x, t, Θ) the classical RK4 step is
//!
//! ```text
//! k1 = f(x, t),  k2 = f(x + h/2 k1, t + h/2),  k3 = f(x + h/2 k2, t + h/2),  k4 = f(x + h k3, t + h)
//! x ← x + h/6 (k1 + 2k2 + 2k3 + k4),   q ← q + h/6 (G1 + 2G2 + 2G3 + G4)
//! ```
//!
//! with G_i evaluated at the stage states; g = q(τ)/τ is the time average over the interval.
//! Every interval starts at t = 0: the coefficients are τ-periodic (after
//! [`Model::relabel_passage`] when sampling per blade passage).

use crate::error::{Error, Result};
use crate::model::Model;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// How to integrate one sampling interval.
#[derive(Debug, Clone, Default)]
pub struct MapOptions {
    /// RK4 steps per period T; `None` takes the model's default. Must be a multiple of
    /// `samples_per_period`.
    pub steps_per_period: Option<usize>,
    /// Samples per period q (1: once per revolution; the number of blades: once per passage).
    /// 0 is read as 1.
    pub samples_per_period: usize,
    /// Set from another thread to stop the computation with [`Error::Interrupted`].
    pub cancel: Option<Arc<AtomicBool>>,
    /// The caller's number for this sampling interval (e.g. period k of a trim), carried into
    /// [`Error::Diverged`] and [`Error::Model`]; 0 when the caller gives none. The integrators
    /// cover one interval and cannot count the periods of a run themselves.
    pub period: usize,
}

impl MapOptions {
    /// Once per period with the model's default step count.
    pub fn new() -> Self {
        Self::default()
    }
    /// The sampling interval τ = T/q and the RK4 steps in it, validated against the model.
    pub fn interval(&self, model: &dyn Model) -> Result<(f64, usize)> {
        let q = self.samples_per_period.max(1);
        let period = model.period();
        if !(period.is_finite() && period > 0.0) {
            return Err(Error::invalid("period", format!("{period} must be finite and positive")));
        }
        let allowed = model.passages_per_period().max(1);
        if allowed % q != 0 {
            let why = if allowed == 1 {
                format!("model '{}' (with these parameters) can be sampled only once per period: its blade passages are not alike", model.name())
            } else {
                format!("model '{}' can be sampled by any divisor of {allowed} (its blade passages) per period, not {q}", model.name())
            };
            return Err(Error::invalid("samples_per_period", why));
        }
        let steps = self.steps_per_period.unwrap_or_else(|| model.default_steps_per_period());
        if steps == 0 {
            return Err(Error::invalid("steps_per_period", "must be at least 1"));
        }
        let per_sample = if self.steps_per_period.is_some() {
            if steps % q != 0 {
                return Err(Error::invalid(
                    "steps_per_period",
                    format!("{steps} is not a multiple of samples_per_period = {q}"),
                ));
            }
            steps / q
        } else {
            steps.div_ceil(q)
        };
        Ok((period / q as f64, per_sample))
    }
    fn cancelled(&self) -> bool {
        self.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed))
    }
}

/// The end of one sampling interval.
#[derive(Debug, Clone)]
pub struct Sample {
    /// x(τ), relabelled to t = 0 when sampling per blade passage.
    pub x: Vec<f64>,
    /// The constraint time averages g = (1/τ)∫G dt (not minus the targets).
    pub g: Vec<f64>,
}

/// A densely sampled trajectory over one interval (every RK4 step).
#[derive(Debug, Clone)]
pub struct Trajectory {
    /// Times of the samples, from 0 to τ.
    pub t: Vec<f64>,
    /// States, one row per time (row-major, `t.len()` × n), not relabelled.
    pub x: Vec<f64>,
    /// The end of the interval, as [`period_map`] returns it.
    pub end: Sample,
}

/// Scratch space for RK4 steps on a flat state of some length with a quadrature of some length;
/// reuse it to integrate without allocating.
#[derive(Debug, Clone)]
pub struct Workspace {
    slope: Vec<f64>,
    qslope: Vec<f64>,
    stage: Vec<f64>,
    sum: Vec<f64>,
}

impl Workspace {
    /// Scratch for a state of `n` values (a single case: n; k cases side by side: n·k; a state
    /// with k tangent directions: n(1 + k)) and a quadrature of `c` values (likewise).
    pub fn new(n: usize, c: usize) -> Self {
        Workspace { slope: vec![0.0; n], qslope: vec![0.0; c], stage: vec![0.0; n], sum: vec![0.0; n] }
    }
}

/// One classical RK4 step from t to t + h of y' = f(t, y) with the quadrature q' = G(t, y)
/// (accumulated into `q`), for any flat state: one case (x), k cases side by side (lockstep
/// batch), or a state with its tangent directions ([x; S]). `eval(t, y, dy, dq)` writes the
/// slopes f and G at a stage point. The one stage kernel of [`rk4_interval`],
/// [`period_map_batch`] and [`period_map_tangent`]:
///
/// ```text
/// k1 = f(t, y),  k2 = f(t + h/2, y + h/2 k1),  k3 = f(t + h/2, y + h/2 k2),  k4 = f(t + h, y + h k3)
/// y ← y + (h/6 k1 + h/3 k2 + h/3 k3 + h/6 k4),   q ← q + h/6 G1 + h/3 G2 + h/3 G3 + h/6 G4
/// ```
///
/// The stages are written out and each pass over the state is one zipped loop (no bounds checks):
/// for the small built-in models the loop overhead is a good part of a step.
#[inline(always)]
fn rk4_step<F>(y: &mut [f64], q: &mut [f64], t: f64, h: f64, ws: &mut Workspace, mut eval: F) -> Result<()>
where
    F: FnMut(f64, &[f64], &mut [f64], &mut [f64]) -> Result<()>,
{
    let w = [h / 6.0, h / 3.0, h / 3.0, h / 6.0];
    let Workspace { slope, qslope, stage, sum } = ws;
    let quadrature = |q: &mut [f64], g: &[f64], w: f64| {
        for (qi, gi) in q.iter_mut().zip(g) {
            *qi += w * gi;
        }
    };
    // stage 1 at t, from y
    eval(t, y, slope, qslope)?;
    let half = 0.5 * h;
    for (((s, p), &yi), &k) in sum.iter_mut().zip(stage.iter_mut()).zip(y.iter()).zip(slope.iter()) {
        *s = w[0] * k;
        *p = yi + half * k;
    }
    quadrature(q, qslope, w[0]);
    // stages 2 and 3 at t + h/2, the next stage points at y + h/2 k2 and y + h k3
    for (i, a) in [(1, half), (2, h)] {
        eval(t + half, stage, slope, qslope)?;
        for (((s, p), &yi), &k) in sum.iter_mut().zip(stage.iter_mut()).zip(y.iter()).zip(slope.iter()) {
            *s += w[i] * k;
            *p = yi + a * k;
        }
        quadrature(q, qslope, w[i]);
    }
    // stage 4 at t + h
    eval(t + h, stage, slope, qslope)?;
    for ((yi, &s), &k) in y.iter_mut().zip(sum.iter()).zip(slope.iter()) {
        *yi += s + w[3] * k;
    }
    quadrature(q, qslope, w[3]);
    Ok(())
}

fn check_inputs(model: &dyn Model, x0: &[f64], theta: &[f64]) -> Result<()> {
    if x0.len() != model.n_states() {
        return Err(Error::length("x0", model.n_states(), x0.len()));
    }
    if theta.len() != model.n_controls() {
        return Err(Error::length("controls", model.n_controls(), theta.len()));
    }
    if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(format!("x0[{i}]"), format!("{} is not finite", x0[i])));
    }
    if let Some(i) = theta.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(format!("controls[{i}]"), format!("{} is not finite", theta[i])));
    }
    Ok(())
}

fn model_err(model: &dyn Model, opts: &MapOptions, t: f64, e: crate::ModelError) -> Error {
    Error::Model { model: model.name().to_string(), period: opts.period, t, source: e }
}

fn check_state(model: &dyn Model, opts: &MapOptions, x: &[f64], t: f64) -> Result<()> {
    let bound = model.state_bound();
    for (i, v) in x.iter().enumerate() {
        if !v.is_finite() || v.abs() > bound {
            let names = model.state_names();
            let name = names.get(i).map(String::as_str).unwrap_or("?");
            return Err(Error::Diverged {
                period: opts.period,
                t,
                reason: if v.is_finite() {
                    format!("state {name} = {v:.3e} exceeds the bound {bound:.1e}")
                } else {
                    format!("state {name} became {v}")
                },
            });
        }
    }
    Ok(())
}

/// Integrate one interval [0, τ] from `x` in place with `steps` RK4 steps; accumulate ∫G into `q`.
/// `visit(t, x)` is called after each step (dense output). Allocation-free given `ws`.
#[allow(clippy::too_many_arguments)]
pub fn rk4_interval(
    model: &dyn Model,
    x: &mut [f64],
    theta: &[f64],
    tau: f64,
    steps: usize,
    q: &mut [f64],
    ws: &mut Workspace,
    opts: &MapOptions,
    mut visit: impl FnMut(f64, &[f64]),
) -> Result<()> {
    let h = tau / steps as f64;
    q.iter_mut().for_each(|v| *v = 0.0);
    for s in 0..steps {
        if opts.cancelled() {
            return Err(Error::Interrupted);
        }
        let t = s as f64 * h;
        rk4_step(x, q, t, h, ws, |ts, p, dy, dq| model.rhs_and_constraints(ts, p, theta, dy, dq).map_err(|e| model_err(model, opts, ts, e)))?;
        let t1 = t + h;
        check_state(model, opts, x, t1)?;
        visit(t1, x);
    }
    Ok(())
}

/// The one-interval map: x(τ) and g = (1/τ)∫G dt from x(0) = `x0` with controls `theta`.
pub fn period_map(model: &dyn Model, x0: &[f64], theta: &[f64], opts: &MapOptions) -> Result<Sample> {
    check_inputs(model, x0, theta)?;
    let (tau, steps) = opts.interval(model)?;
    let mut ws = Workspace::new(model.n_states(), model.n_constraints());
    let mut x = x0.to_vec();
    let mut g = vec![0.0; model.n_constraints()];
    rk4_interval(model, &mut x, theta, tau, steps, &mut g, &mut ws, opts, |_, _| {})?;
    finish(model, opts, &mut x, &mut g, tau);
    Ok(Sample { x, g })
}

fn finish(model: &dyn Model, opts: &MapOptions, x: &mut [f64], g: &mut [f64], tau: f64) {
    g.iter_mut().for_each(|v| *v /= tau);
    if opts.samples_per_period.max(1) > 1 {
        model.relabel_passage(x);
    }
}

/// [`period_map`] with dense output: the state after every RK4 step (and at t = 0).
pub fn trajectory(model: &dyn Model, x0: &[f64], theta: &[f64], opts: &MapOptions) -> Result<Trajectory> {
    check_inputs(model, x0, theta)?;
    let (tau, steps) = opts.interval(model)?;
    let n = model.n_states();
    let mut ws = Workspace::new(n, model.n_constraints());
    let mut x = x0.to_vec();
    let mut g = vec![0.0; model.n_constraints()];
    let mut ts = Vec::with_capacity(steps + 1);
    let mut xs = Vec::with_capacity((steps + 1) * n);
    ts.push(0.0);
    xs.extend_from_slice(x0);
    rk4_interval(model, &mut x, theta, tau, steps, &mut g, &mut ws, opts, |t, xv| {
        ts.push(t);
        xs.extend_from_slice(xv);
    })?;
    finish(model, opts, &mut x, &mut g, tau);
    Ok(Trajectory { t: ts, x: xs, end: Sample { x, g } })
}

/// Integrate k initial conditions in lockstep: `x0s` is n × k column-major (column j = case j),
/// `thetas` m × k. Each RK4 stage evaluates all k cases at once through the model's [`crate::model::Batch`]
/// (one call for a vectorized Python function), or case by case if it has none. Returns the k
/// samples.
pub fn period_map_batch(model: &dyn Model, x0s: &[f64], thetas: &[f64], k: usize, opts: &MapOptions) -> Result<Vec<Sample>> {
    let (n, m, c) = (model.n_states(), model.n_controls(), model.n_constraints());
    if x0s.len() != n * k {
        return Err(Error::length("batched x0", n * k, x0s.len()));
    }
    if thetas.len() != m * k {
        return Err(Error::length("batched controls", m * k, thetas.len()));
    }
    for j in 0..k {
        check_inputs(model, &x0s[j * n..(j + 1) * n], &thetas[j * m..(j + 1) * m])?;
    }
    let (tau, steps) = opts.interval(model)?;
    let h = tau / steps as f64;
    let mut x = x0s.to_vec();
    let mut q = vec![0.0; c * k];
    let mut ws = Workspace::new(n * k, c * k);
    let batch = model.batch();
    for s in 0..steps {
        if opts.cancelled() {
            return Err(Error::Interrupted);
        }
        let t = s as f64 * h;
        rk4_step(&mut x, &mut q, t, h, &mut ws, |ts, p, dy, dq| {
            let err = |e| model_err(model, opts, ts, e);
            match batch {
                Some(b) => {
                    b.rhs_batch(ts, p, thetas, k, dy).map_err(err)?;
                    if c > 0 {
                        b.constraints_batch(ts, p, thetas, k, dq).map_err(err)?;
                    }
                }
                None => {
                    for j in 0..k {
                        let (xs, th) = (&p[j * n..(j + 1) * n], &thetas[j * m..(j + 1) * m]);
                        model.rhs_and_constraints(ts, xs, th, &mut dy[j * n..(j + 1) * n], &mut dq[j * c..(j + 1) * c]).map_err(err)?;
                    }
                }
            }
            Ok(())
        })?;
        for j in 0..k {
            check_state(model, opts, &x[j * n..(j + 1) * n], t + h)?;
        }
    }
    Ok((0..k)
        .map(|j| {
            let mut xs = x[j * n..(j + 1) * n].to_vec();
            let mut gs = q[j * c..(j + 1) * c].to_vec();
            finish(model, opts, &mut xs, &mut gs, tau);
            Sample { x: xs, g: gs }
        })
        .collect())
}

/// The one-interval map with its derivative along k directions (the exact Jacobian).
#[derive(Debug, Clone)]
pub struct TangentSample {
    /// x(τ) and g, as [`period_map`] returns them.
    pub sample: Sample,
    /// ∂x(τ)/∂v · directions, n × k column-major.
    pub xt: Vec<f64>,
    /// ∂g/∂v · directions, c × k column-major.
    pub gt: Vec<f64>,
}

/// [`period_map`] and its exact directional derivatives: the discrete variational equations of
/// the RK4 scheme, i.e. the chain rule applied to every stage, so that the result is the exact
/// derivative of the discrete map x0 ↦ x(τ) (not an approximation of the ODE's).
///
/// With S the n × k tangent of x and T = `tht` the m × k tangent of Θ (constant over the interval):
///
/// ```text
/// Ṡ_1 = f'(x, t)·[S; T],  Ṡ_2 = f'(x + h/2 k1)·[S + h/2 Ṡ_1; T],  Ṡ_3 = …,  Ṡ_4 = f'(x + h k3)·[S + h Ṡ_3; T]
/// S ← S + h/6 (Ṡ_1 + 2Ṡ_2 + 2Ṡ_3 + Ṡ_4),   and likewise the constraint quadrature's tangent.
/// ```
///
/// The directional derivatives f'·[S; T] come from the model's [`crate::model::Tangent`] (dual numbers or
/// hand-written for the built-in models); the step is the shared kernel applied to [x; S]. `xt0` holds the k initial directions of x (n × k), `tht` those of Θ
/// (m × k). Sampling per blade passage applies [`Model::relabel_passage`] to each column, which
/// must then be linear (a permutation or sign change of coordinates).
#[allow(clippy::too_many_arguments)]
pub fn period_map_tangent(
    model: &dyn Model,
    x0: &[f64],
    theta: &[f64],
    xt0: &[f64],
    tht: &[f64],
    k: usize,
    opts: &MapOptions,
) -> Result<TangentSample> {
    check_inputs(model, x0, theta)?;
    let (n, m, c) = (model.n_states(), model.n_controls(), model.n_constraints());
    if xt0.len() != n * k {
        return Err(Error::length("state tangent directions", n * k, xt0.len()));
    }
    if tht.len() != m * k {
        return Err(Error::length("control tangent directions", m * k, tht.len()));
    }
    let Some(tangent) = model.tangent() else {
        return Err(Error::invalid(
            "difference",
            format!("model '{}' has no exact (tangent) right-hand side: use central or forward differences", model.name()),
        ));
    };
    let (tau, steps) = opts.interval(model)?;
    let h = tau / steps as f64;
    // the state and its tangent [x; S], the quadrature and its tangent [q; Q]
    let mut y = Vec::with_capacity(n * (1 + k));
    y.extend_from_slice(x0);
    y.extend_from_slice(xt0);
    let mut q = vec![0.0; c * (1 + k)];
    let mut ws = Workspace::new(n * (1 + k), c * (1 + k));
    for step in 0..steps {
        if opts.cancelled() {
            return Err(Error::Interrupted);
        }
        let t = step as f64 * h;
        rk4_step(&mut y, &mut q, t, h, &mut ws, |ts, p, dy, dq| {
            let err = |e| model_err(model, opts, ts, e);
            let (px, ps) = p.split_at(n);
            let (kx, ks) = dy.split_at_mut(n);
            tangent.rhs_tangent(ts, px, theta, k, ps, tht, kx, ks).map_err(err)?;
            if c > 0 {
                let (g, gt) = dq.split_at_mut(c);
                tangent.constraints_tangent(ts, px, theta, k, ps, tht, g, gt).map_err(err)?;
            }
            Ok(())
        })?;
        check_state(model, opts, &y[..n], t + h)?;
    }
    let mut s = y.split_off(n);
    let mut x = y;
    let mut qt = q.split_off(c);
    finish(model, opts, &mut x, &mut q, tau);
    qt.iter_mut().for_each(|v| *v /= tau);
    if opts.samples_per_period.max(1) > 1 {
        for col in s.chunks_mut(n) {
            model.relabel_passage(col);
        }
    }
    Ok(TangentSample { sample: Sample { x, g: q }, xt: s, gt: qt })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::flap::Flap;

    /// x' = a x + cos t has x(2π) in closed form; RK4's error falls as h⁴.
    struct Scalar(crate::ModelSpec);
    impl Scalar {
        fn new() -> Self {
            let spec = crate::ModelSpec { steps_per_period: 64, ..crate::ModelSpec::new("scalar", 1, 1, 1, 2.0 * std::f64::consts::PI) };
            Scalar(spec.validated().unwrap())
        }
    }
    impl Model for Scalar {
        fn spec(&self) -> &crate::ModelSpec {
            &self.0
        }
        fn rhs(&self, t: f64, x: &[f64], th: &[f64], dx: &mut [f64]) -> std::result::Result<(), crate::ModelError> {
            dx[0] = -0.5 * x[0] + t.cos() + th[0];
            Ok(())
        }
        fn constraints(&self, t: f64, _x: &[f64], _th: &[f64], g: &mut [f64]) -> std::result::Result<(), crate::ModelError> {
            g[0] = t.sin() * t.sin();
            Ok(())
        }
    }

    fn exact(x0: f64, u: f64) -> f64 {
        // x(t) = C e^{-t/2} + (0.5 cos t + sin t)/1.25 + 2u
        let tt = 2.0 * std::f64::consts::PI;
        let c = x0 - 0.5 / 1.25 - 2.0 * u;
        c * (-tt / 2.0).exp() + (0.5 * tt.cos() + tt.sin()) / 1.25 + 2.0 * u
    }

    #[test]
    fn fourth_order_and_quadrature() {
        let mut errs = vec![];
        for steps in [64, 128, 256] {
            let o = MapOptions { steps_per_period: Some(steps), ..Default::default() };
            let s = period_map(&Scalar::new(), &[0.3], &[0.1], &o).unwrap();
            errs.push((s.x[0] - exact(0.3, 0.1)).abs());
            assert!((s.g[0] - 0.5).abs() < 1e-3, "mean sin² = 1/2, got {}", s.g[0]);
        }
        for w in errs.windows(2) {
            let ratio = w[0] / w[1];
            assert!(ratio > 12.0 && ratio < 20.0, "RK4 ratio {ratio}");
        }
    }

    #[test]
    fn batch_equals_single() {
        let m = Flap::new(&[]).unwrap();
        let o = MapOptions::new();
        let x0s = [0.01, 0.0, 0.02, -0.1];
        let ths = [0.1, 0.0, 0.01, 0.12, -0.02, 0.0];
        let b = period_map_batch(&m, &x0s, &ths, 2, &o).unwrap();
        for j in 0..2 {
            let s = period_map(&m, &x0s[2 * j..2 * j + 2], &ths[3 * j..3 * j + 3], &o).unwrap();
            assert_eq!(s.x, b[j].x);
            for (a, c) in s.g.iter().zip(&b[j].g) {
                assert!((a - c).abs() < 1e-15);
            }
        }
    }

    /// One stage kernel: the single, the lockstep and the tangent integrations take the same
    /// steps, so their states agree to the last bit, and the tangent's quadrature matches too.
    #[test]
    fn the_three_integrators_share_their_steps() {
        let m = crate::models::builtin("flap-lag-torsion", &[], "thrust").unwrap();
        let o = MapOptions { steps_per_period: Some(64), ..Default::default() };
        let (x0, th) = ([0.02, 0.01, -0.01, 0.0, 0.005, 0.0], [0.12, -0.02, 0.03]);
        let s = period_map(m.as_ref(), &x0, &th, &o).unwrap();
        let b = period_map_batch(m.as_ref(), &x0, &th, 1, &o).unwrap();
        let mut xt = vec![0.0; 6 * 2];
        xt[0] = 1.0;
        xt[6 + 3] = 1.0;
        let t = period_map_tangent(m.as_ref(), &x0, &th, &xt, &[0.0; 6], 2, &o).unwrap();
        assert_eq!(s.x, b[0].x);
        assert_eq!(s.x, t.sample.x);
        assert_eq!(s.g, b[0].g);
        assert_eq!(s.g, t.sample.g);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let m = Flap::new(&[]).unwrap();
        let o = MapOptions::new();
        assert!(matches!(period_map(&m, &[0.0], &[0.0; 3], &o), Err(Error::Dimension { .. })));
        assert!(matches!(period_map(&m, &[f64::NAN, 0.0], &[0.0; 3], &o), Err(Error::InvalidValue { .. })));
        let o2 = MapOptions { samples_per_period: 2, ..Default::default() };
        assert!(matches!(period_map(&m, &[0.0; 2], &[0.0; 3], &o2), Err(Error::InvalidValue { .. })));
        let o3 = MapOptions { steps_per_period: Some(0), ..Default::default() };
        assert!(period_map(&m, &[0.0; 2], &[0.0; 3], &o3).is_err());
    }

    #[test]
    fn divergence_is_reported() {
        let m = Flap::new(&[("P".into(), 0.0), ("gamma".into(), 0.0)]).unwrap();
        // β'' = 0 with a huge initial rate leaves the bound.
        let o = MapOptions::new();
        let r = period_map(&m, &[0.0, 1e6], &[0.0; 3], &o);
        assert!(matches!(r, Err(Error::Diverged { period: 0, .. })), "{r:?}");
        // the caller's period number and the time reach the error, in every integrator
        let o = MapOptions { period: 7, ..Default::default() };
        let e = period_map(&m, &[0.0, 1e6], &[0.0; 3], &o).unwrap_err();
        let Error::Diverged { period, t, .. } = &e else { panic!("{e:?}") };
        let h = 2.0 * std::f64::consts::PI / 128.0;
        assert_eq!(*period, 7);
        // β = 1e6·t leaves the bound 1e6 at the end of the first step past t = 1
        let first = (1.0 / h).floor() * h + h;
        assert!((t - first).abs() < 1e-12, "{t} vs {first}");
        assert!(e.to_string().contains(&format!("in period 7 at t = {first:.6}")), "{e}");
        let b = period_map_batch(&m, &[0.0, 0.0, 0.0, 1e6], &[0.0; 6], 2, &o).unwrap_err();
        assert!(matches!(b, Error::Diverged { period: 7, .. }), "{b:?}");
        let j = crate::jacobian::jacobian(&m, &[0.0, 1e6], &[0.0; 3], &o, &crate::jacobian::JacobianOptions { difference: crate::jacobian::Difference::Exact, ..Default::default() }).unwrap_err();
        assert!(matches!(j, Error::Diverged { period: 7, .. }), "{j:?}");
    }
}
