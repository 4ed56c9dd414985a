//! A model in Rust: implement `rotor_core::Model` in your own crate and use the core's API
//! directly, with no Python involved.
//!
//! The damped Mathieu oscillator with a force input u,
//!
//! ```text
//! x'' + c x' + (a − 2q cos 2t) x = u,      period T = π,
//! ```
//!
//! lies in its first instability tongue for a = 1, q = 0.3, c = 0.02 (a Floquet multiplier
//! outside the unit circle). Sampled once per period, the change of state Δx_n = x_n − x_{n−1}
//! obeys Δx_{n+1} = Φ Δx_n + Γ Δu_n with Φ = ∂x(T)/∂x(0) and Γ = ∂x(T)/∂u (the discrete model of
//! the paper's Eq. (11) with no constraints); the Riccati gain G = dlqr(Φ, Γ, I, I) applied once
//! per period, Δu_n = −G Δx_n, with u held over each period, flies the unstable oscillator
//! onto a periodic solution (Δx → 0) with a constant force.
//!
//! Exits with status 1 if any check fails.

use faer::Mat;
use rotor_core::discrete::discrete_model;
use rotor_core::floquet::Floquet;
use rotor_core::integrate::{period_map, MapOptions};
use rotor_core::jacobian::{jacobian, JacobianOptions};
use rotor_core::riccati::dlqr;
use rotor_core::{Model, ModelError, ModelSpec};
use std::f64::consts::PI;

/// x'' + c x' + (a − 2q cos 2t) x = u.
struct Mathieu {
    a: f64,
    q: f64,
    c: f64,
    /// What the model is: sizes, period, names, units (everything not given keeps the default
    /// of `ModelSpec::new`).
    spec: ModelSpec,
}

impl Mathieu {
    fn new(a: f64, q: f64, c: f64) -> Result<Self, rotor_core::Error> {
        let spec = ModelSpec {
            steps_per_period: 200,
            state_names: vec!["x".into(), "x_dot".into()],
            control_names: vec!["u".into()],
            ..ModelSpec::new("mathieu", 2, 1, 0, PI)
        }
        .validated()?;
        Ok(Mathieu { a, q, c, spec })
    }
}

impl Model for Mathieu {
    fn spec(&self) -> &ModelSpec {
        &self.spec
    }
    fn rhs(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) -> Result<(), ModelError> {
        dx[0] = x[1];
        dx[1] = u[0] - self.c * x[1] - (self.a - 2.0 * self.q * (2.0 * t).cos()) * x[0];
        Ok(())
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = Mathieu::new(1.0, 0.3, 0.02)?;
    let (n, map, fd) = (model.n_states(), MapOptions::new(), JacobianOptions::default());
    let mut ok = true;
    let mut check = |what: &str, pass: bool| {
        println!("  [{}] {what}", if pass { "ok" } else { "FAILED" });
        ok &= pass;
    };

    // The one-period map's Jacobian at rest, and the discrete model.
    let jac = jacobian(&model, &[0.0, 0.0], &[0.0], &map, &fd)?;
    let (phi, gamma) = discrete_model(jac.j.as_ref(), n)?;
    let fl = Floquet::new(phi.as_ref(), model.period())?;
    println!("Mathieu oscillator a = {}, q = {}, c = {} (period π)", model.a, model.q, model.c);
    for z in &fl.multipliers {
        println!("  Floquet multiplier {:+.6} {:+.6}i  |Λ| = {:.6}", z.re, z.im, z.norm());
    }
    let det = phi[(0, 0)] * phi[(1, 1)] - phi[(0, 1)] * phi[(1, 0)];
    check(&format!("Liouville: det Φ = {det:.10} = exp(−cT) = {:.10}", (-model.c * PI).exp()), (det - (-model.c * PI).exp()).abs() < 1e-8);
    check(&format!("open loop unstable: ρ(Φ) = {:.6} > 1", fl.spectral_radius()), fl.spectral_radius() > 1.0);

    // The Riccati gain with unit weights.
    let lqr = dlqr(phi.as_ref(), gamma.as_ref(), Mat::<f64>::identity(n, n).as_ref(), Mat::<f64>::identity(1, 1).as_ref())?;
    let rho = lqr.closed_loop.iter().map(|z| z.norm()).fold(0.0, f64::max);
    println!("  G = [{:+.6}, {:+.6}], DARE relative residual {:.1e}", lqr.g[(0, 0)], lqr.g[(0, 1)], lqr.residual);
    check(&format!("closed loop stable: ρ(Φ − ΓG) = {rho:.6} < 1"), rho < 1.0);

    // Fly it: the nonlinear (here linear) one-period map with u changed once per period.
    let (mut x, mut u) = (vec![0.1, 0.0], 0.0);
    let (mut free, mut first, mut last) = (x.clone(), f64::NAN, f64::NAN);
    for k in 1..=40 {
        let s = period_map(&model, &x, &[u], &map)?;
        let dx: Vec<f64> = s.x.iter().zip(&x).map(|(a, b)| a - b).collect();
        let du = -(lqr.g[(0, 0)] * dx[0] + lqr.g[(0, 1)] * dx[1]);
        if k == 1 {
            first = norm(&dx);
        }
        last = norm(&dx);
        if k % 5 == 0 {
            println!("  period {k:>2}: |Δx| = {last:.3e}, u = {u:+.6}");
        }
        u += du;
        x = s.x;
        if k <= 20 {
            free = period_map(&model, &free, &[0.0], &map)?.x;
        }
    }
    check(&format!("free response grows: |x| = 0.1 → {:.3e} in 20 periods", norm(&free)), norm(&free) > 10.0);
    check(&format!("controlled: |Δx| from {first:.3e} to {last:.3e} in 40 periods"), last < 1e-8);
    if ok {
        println!("all checks passed");
        Ok(())
    } else {
        std::process::exit(1);
    }
}
