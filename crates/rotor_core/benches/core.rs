//! Criterion benches of the Rust core: one period, one Jacobian (serial / parallel, finite
//! differences and exact), one DARE, and the whole trim of the paper's case 1.
//!
//! Quick run: `cargo bench -p rotor_core -- --warm-up-time 1 --measurement-time 3`
//! (benches/compare.py quotes `period/flap-lag-torsion` from target/criterion).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use faer::Mat;
use rotor_core::discrete::discrete_model;
use rotor_core::integrate::{period_map, MapOptions};
use rotor_core::jacobian::{jacobian, residual, Difference, JacobianOptions};
use rotor_core::models::builtin;
use rotor_core::riccati::dlqr;
use rotor_core::Model;
use std::hint::black_box;

fn model(name: &str, params: &[(&str, f64)]) -> Box<dyn Model> {
    let p: Vec<(String, f64)> = params.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    builtin(name, &p, "").expect("built-in model")
}

/// A transient test point (state, controls) for a model.
fn point(m: &dyn Model) -> (Vec<f64>, Vec<f64>) {
    match m.n_states() {
        6 => (vec![0.025, 0.01, 0.015, 0.009, 0.06, 0.07], vec![0.04, -0.026, 0.01]),
        n => ((0..n).map(|i| 0.01 * (i as f64 + 1.0).sin()).collect(), vec![0.1, -0.01, 0.02]),
    }
}

fn bench_period(c: &mut Criterion) {
    let mut g = c.benchmark_group("period");
    let map = MapOptions::new();
    for name in ["flap", "flap-lag-torsion"] {
        let m = model(name, &[]);
        let (x0, th) = point(m.as_ref());
        g.bench_function(name, |b| b.iter(|| period_map(m.as_ref(), black_box(&x0), black_box(&th), &map).unwrap()));
    }
    g.finish();
}

fn bench_jacobian(c: &mut Criterion) {
    let mut g = c.benchmark_group("jacobian");
    let map = MapOptions::new();
    for name in ["flap", "flap-lag-torsion"] {
        let m = model(name, &[]);
        let (x0, th) = point(m.as_ref());
        for (label, fd) in [
            ("central-serial", JacobianOptions { serial: true, ..Default::default() }),
            ("central-parallel", JacobianOptions::default()),
            ("exact-serial", JacobianOptions { serial: true, difference: Difference::Exact, ..Default::default() }),
            ("exact-parallel", JacobianOptions { difference: Difference::Exact, ..Default::default() }),
        ] {
            g.bench_function(BenchmarkId::new(name, label), |b| b.iter(|| jacobian(m.as_ref(), black_box(&x0), &th, &map, &fd).unwrap()));
        }
    }
    g.finish();
}

/// A deterministic random stabilizable (A, B): entries from xorshift, A scaled to spectral radius
/// ≈ 1.2 by its Frobenius norm over √n, m = 3 inputs.
fn dare_problem(n: usize) -> (Mat<f64>, Mat<f64>) {
    let mut s = 0x9E37_79B9_7F4A_7C15u64 ^ n as u64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let a = Mat::from_fn(n, n, |_, _| next());
    let rho = rotor_core::linalg::spectral_radius(a.as_ref()).unwrap();
    let a = Mat::from_fn(n, n, |i, j| a[(i, j)] * 1.2 / rho);
    let b = Mat::from_fn(n, 3, |_, _| next());
    (a, b)
}

fn bench_dare(c: &mut Criterion) {
    let mut g = c.benchmark_group("dare");
    g.sample_size(10);
    for n in [4usize, 5, 9, 20, 50, 200] {
        let (a, b) = dare_problem(n);
        let (q, r) = (Mat::<f64>::identity(n, n), Mat::<f64>::identity(3, 3));
        g.bench_function(BenchmarkId::from_parameter(n), |bch| bch.iter(|| dlqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref()).unwrap()));
    }
    g.finish();
}

/// The auto-pilot of the paper on the Rust API: one Jacobian at the initial guess, the LQR gain
/// with unit weights, then ΔΘ = −G Z once per period until max|Z| < tol. Returns the periods.
fn autopilot(m: &dyn Model, fd: &JacobianOptions, tol: f64) -> usize {
    let (n, nc) = (m.n_states(), m.n_controls());
    let map = MapOptions::new();
    let mut x = vec![0.0; n];
    let mut th = vec![0.0; nc];
    let jac = jacobian(m, &x, &th, &map, fd).unwrap();
    let (a, b) = discrete_model(jac.j.as_ref(), n).unwrap();
    let nz = a.nrows();
    let lqr = dlqr(a.as_ref(), b.as_ref(), Mat::<f64>::identity(nz, nz).as_ref(), Mat::<f64>::identity(nc, nc).as_ref()).unwrap();
    let mut next = jac.base;
    for k in 1..=200 {
        if k > 1 {
            next = period_map(m, &x, &th, &map).unwrap();
        }
        let z = residual(m, &x, &next);
        if z.iter().fold(0.0f64, |e, v| e.max(v.abs())) < tol {
            return k;
        }
        for (i, t) in th.iter_mut().enumerate() {
            *t -= (0..nz).map(|j| lqr.g[(i, j)] * z[j]).sum::<f64>();
        }
        x.clone_from(&next.x);
    }
    panic!("auto-pilot did not converge");
}

/// Newton periodic shooting on F(x0, Θ) = 0 with the same Jacobian. Returns the iterations.
fn newton(m: &dyn Model, fd: &JacobianOptions, tol: f64) -> usize {
    let (n, nc) = (m.n_states(), m.n_controls());
    let map = MapOptions::new();
    let mut v = vec![0.0; n + nc];
    for k in 1..=50 {
        let jac = jacobian(m, &v[..n], &v[n..], &map, fd).unwrap();
        if jac.f.iter().fold(0.0f64, |e, x| e.max(x.abs())) < tol {
            return k;
        }
        let rhs = Mat::from_fn(jac.f.len(), 1, |i, _| -jac.f[i]);
        let dv = rotor_core::linalg::solve(jac.j.as_ref(), rhs.as_ref(), "Newton").unwrap();
        v.iter_mut().enumerate().for_each(|(i, x)| *x += dv[(i, 0)]);
    }
    panic!("Newton did not converge");
}

fn bench_trim(c: &mut Criterion) {
    let mut g = c.benchmark_group("trim-case1");
    g.sample_size(10);
    let m = model("flap-lag-torsion", &[]);
    let central = JacobianOptions::default();
    let exact = JacobianOptions { difference: Difference::Exact, ..Default::default() };
    g.bench_function("autopilot-central", |b| b.iter(|| autopilot(m.as_ref(), &central, 1e-6)));
    g.bench_function("autopilot-exact", |b| b.iter(|| autopilot(m.as_ref(), &exact, 1e-6)));
    g.bench_function("newton-central", |b| b.iter(|| newton(m.as_ref(), &central, 1e-6)));
    g.bench_function("newton-exact", |b| b.iter(|| newton(m.as_ref(), &exact, 1e-6)));
    g.finish();
}

criterion_group!(benches, bench_period, bench_jacobian, bench_dare, bench_trim);
criterion_main!(benches);
