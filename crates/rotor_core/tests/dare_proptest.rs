//! Property tests of the DARE solver on random systems.
//!
//! For random (A, B) whose unstable modes B can move (PBH margin above a threshold), with
//! Q = CᵀC + εI ≻ 0 and R = DᵀD + δI ≻ 0, `dlqr` must return the stabilizing solution: a small
//! Riccati residual, P symmetric positive semi-definite, the gain identity
//! G = (R + BᵀPB)⁻¹BᵀPA, and every eigenvalue of A − BG inside the unit circle. When an unstable
//! mode is made uncontrollable on purpose, it must return `Error::Riccati` naming it.

use faer::{Mat, MatRef, Side};
use proptest::prelude::*;
use rotor_core::linalg::{eigenvalues, pbh_margin};
use rotor_core::riccati::dlqr;
use rotor_core::Error;

fn mat(rows: usize, cols: usize, v: &[f64]) -> Mat<f64> {
    Mat::from_fn(rows, cols, |i, j| v[i * cols + j])
}

/// (A, B, Q, R) with n in 1..=6 states and m in 1..=3 inputs, entries of A up to `a_max`.
fn system(a_max: f64) -> impl Strategy<Value = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>)> {
    (1usize..=6, 1usize..=3).prop_flat_map(move |(n, m)| {
        (
            prop::collection::vec(-a_max..a_max, n * n),
            prop::collection::vec(-2.0..2.0f64, n * m),
            prop::collection::vec(-1.0..1.0f64, n * n),
            prop::collection::vec(-1.0..1.0f64, m * m),
            1e-3..1.0f64,
            1e-2..1.0f64,
        )
            .prop_map(move |(a, b, c, d, eps, delta)| {
                let c = mat(n, n, &c);
                let d = mat(m, m, &d);
                let q = c.transpose() * &c + Mat::<f64>::identity(n, n) * faer::Scale(eps);
                let r = d.transpose() * &d + Mat::<f64>::identity(m, m) * faer::Scale(delta);
                (mat(n, n, &a), mat(n, m, &b), q, r)
            })
    })
}

/// The smallest PBH margin over the eigenvalues of A on or outside the unit circle (∞ if none).
fn stabilizability_margin(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> f64 {
    eigenvalues(a)
        .unwrap()
        .into_iter()
        .filter(|l| l.norm() >= 0.99)
        .map(|l| pbh_margin(a, b, l).unwrap())
        .fold(f64::INFINITY, f64::min)
}

fn check_solution(a: MatRef<'_, f64>, b: MatRef<'_, f64>, q: MatRef<'_, f64>, r: MatRef<'_, f64>) -> Result<(), TestCaseError> {
    let l = dlqr(a, b, q, r).map_err(|e| TestCaseError::fail(format!("stabilizable system rejected: {e}")))?;
    let p = &l.p;
    // Residual of P = AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q, relative to ‖P‖.
    let s = r + b.transpose() * p * b;
    let bpa = b.transpose() * p * a;
    let s_llt = s.llt(Side::Lower).map_err(|_| TestCaseError::fail("R + BᵀPB is not positive definite"))?;
    let g = faer::linalg::solvers::Solve::solve(&s_llt, &bpa);
    let res = a.transpose() * p * a - p - a.transpose() * p * b * &g + q;
    let scale = p.norm_l2().max(1.0);
    prop_assert!(res.norm_l2() <= 1e-9 * scale, "residual {:.3e} (‖P‖ = {scale:.3e})", res.norm_l2());
    prop_assert!((p - p.transpose()).norm_max() <= 1e-10 * scale, "P is not symmetric");
    let pmin = p.self_adjoint_eigenvalues(Side::Lower).unwrap()[0];
    prop_assert!(pmin >= -1e-9 * scale, "P is not positive semi-definite: {pmin:.3e}");
    prop_assert!((&l.g - &g).norm_max() <= 1e-8 * g.norm_max().max(1.0), "gain identity");
    let ac = a - b * &l.g;
    let rho = eigenvalues(ac.as_ref()).unwrap().iter().map(|z| z.norm()).fold(0.0, f64::max);
    prop_assert!(rho < 1.0, "closed loop spectral radius {rho}");
    prop_assert!(l.closed_loop.iter().all(|z| z.norm() < 1.0));
    prop_assert!(l.residual <= 1e-9, "reported residual {:.3e}", l.residual);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Mostly unstable open loops (entries of A up to 2): stabilized, small residual.
    #[test]
    fn random_stabilizable_systems((a, b, q, r) in system(2.0)) {
        prop_assume!(stabilizability_margin(a.as_ref(), b.as_ref()) > 1e-3);
        check_solution(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref())?;
    }

    /// Near-stable open loops (small A), including singular A when an entry pattern allows it.
    #[test]
    fn random_mild_systems((a, b, q, r) in system(0.6)) {
        prop_assume!(stabilizability_margin(a.as_ref(), b.as_ref()) > 1e-3);
        check_solution(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref())?;
    }

    /// Append an unstable mode λ (|λ| > 1) that B cannot reach: a typed Riccati error naming it.
    #[test]
    fn uncontrollable_unstable_mode_is_an_error(
        (a, b, q, r) in system(1.0),
        lambda in prop_oneof![1.05..3.0f64, -3.0..-1.05f64],
    ) {
        let (n, m) = (a.nrows(), b.ncols());
        let a2 = Mat::from_fn(n + 1, n + 1, |i, j| if i < n && j < n { a[(i, j)] } else if i == n && j == n { lambda } else { 0.0 });
        let b2 = Mat::from_fn(n + 1, m, |i, j| if i < n { b[(i, j)] } else { 0.0 });
        let q2 = Mat::from_fn(n + 1, n + 1, |i, j| if i < n && j < n { q[(i, j)] } else if i == j { 1.0 } else { 0.0 });
        match dlqr(a2.as_ref(), b2.as_ref(), q2.as_ref(), r.as_ref()) {
            Err(Error::Riccati(msg)) => {
                prop_assert!(msg.contains("not stabilizable") || msg.contains("no stabilizing solution"), "{msg}");
                if msg.contains("not stabilizable") {
                    prop_assert!(msg.contains(&format!("{:.6}", lambda)), "{msg} does not name {lambda}");
                }
            }
            other => prop_assert!(false, "expected a Riccati error, got {:?}", other.map(|l| l.residual)),
        }
    }
}
