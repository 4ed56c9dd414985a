//! The discrete algebraic Riccati equation, the LQR gain and the observer gain.
//!
//! ```text
//! P = AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA + Q,      G = (R + BᵀPB)⁻¹ BᵀPA
//! ```
//!
//! for A (n × n), any rectangular B (n × m) (the paper's "ndlqr"), Q = Qᵀ ⪰ 0 and R = Rᵀ ≻ 0;
//! A may be singular.
//!
//! Method: the structure-preserving doubling algorithm (SDA; Chu, Fan, Lin & Wang, 2004) with
//! A₀ = A, G₀ = BR⁻¹Bᵀ, H₀ = Q and, with W = I + G_kH_k,
//!
//! ```text
//! A_{k+1} = A_k W⁻¹ A_k,   G_{k+1} = G_k + A_k W⁻¹ G_k A_kᵀ,   H_{k+1} = H_k + A_kᵀ H_k W⁻¹ A_k,
//! ```
//!
//! which converges quadratically, H_k → P, when (A, B) is stabilizable and (A, Q^{1/2}) has no
//! unobservable mode on the unit circle. It needs no inverse of A and costs only LU solves and
//! matrix products (BLAS-3). SDA is followed by Newton–Hewer refinement in correction form:
//! with A_c = A − BG the correction ΔP solves the Stein equation A_cᵀΔPA_c − ΔP + Res(P) = 0
//! (Smith's doubling), which drives the relative residual to a few ulps of ‖P‖; it runs only when
//! SDA's residual is above 1e-14, and the doubling's own decay of A_c^(2^k) stands in for an
//! eigenvalue test of A_c (eigen-decompositions dominate the cost at n ≈ 1000).
//! The solution is then checked: finite, symmetric, and ρ(A − BG) < 1; otherwise a
//! [`Error::Riccati`] says why (an uncontrollable unstable mode by the PBH test, or no convergence).

use crate::error::{Error, Result};
use crate::linalg::{self, check, pbh_margin, symmetrize};
use faer::linalg::solvers::Solve;
use faer::{c64, Mat, MatRef, Side};

mod small;
pub use small::SMALL_MAX;

/// Iteration limits and tolerances.
#[derive(Debug, Clone)]
pub struct DareOptions {
    /// Maximum doubling steps.
    pub max_iter: usize,
    /// Relative change ‖H_{k+1} − H_k‖/‖H_{k+1}‖ at which SDA stops.
    pub tol: f64,
    /// Newton–Hewer refinement steps after SDA (each only if it lowers the residual).
    pub refine: usize,
}

impl Default for DareOptions {
    fn default() -> Self {
        DareOptions { max_iter: 100, tol: 1e-14, refine: 2 }
    }
}

/// The LQR design: gain, Riccati solution, closed-loop eigenvalues.
#[derive(Debug, Clone)]
pub struct Lqr {
    /// G = (R + BᵀPB)⁻¹BᵀPA, m × n; the control law is u = −G z.
    pub g: Mat<f64>,
    /// The stabilizing solution P.
    pub p: Mat<f64>,
    /// Eigenvalues of A − BG.
    pub closed_loop: Vec<c64>,
    /// ‖Res(P)‖_F / max(1, ‖P‖_F).
    pub residual: f64,
    /// Doubling steps taken.
    pub iterations: usize,
}

fn validate(a: MatRef<'_, f64>, b: MatRef<'_, f64>, q: MatRef<'_, f64>, r: MatRef<'_, f64>) -> Result<()> {
    let (n, m) = (a.nrows(), b.ncols());
    check(a, "A matrix", (n, n))?;
    check(b, "B matrix", (n, m))?;
    check(q, "Q matrix", (n, n))?;
    check(r, "R matrix", (m, m))?;
    if m == 0 {
        return Err(Error::invalid("B matrix", "has no columns (no control)"));
    }
    let asym = |x: MatRef<'_, f64>| (x - x.transpose()).norm_max() / x.norm_max().max(1.0);
    if asym(q) > 1e-10 {
        return Err(Error::invalid("Q matrix", "is not symmetric"));
    }
    if asym(r) > 1e-10 {
        return Err(Error::invalid("R matrix", "is not symmetric"));
    }
    if r.llt(Side::Lower).is_err() {
        return Err(Error::invalid("R matrix", "is not positive definite"));
    }
    // Q ⪰ 0 (to 1e-10·max|Q|): a Cholesky factorization of Q + δI (n³/3 flops) succeeds; only when
    // it fails are the eigenvalues computed, to name the offending one.
    let delta = 1e-10 * q.norm_max().max(1.0);
    let shifted = Mat::from_fn(q.nrows(), q.ncols(), |i, j| q[(i, j)] + if i == j { delta } else { 0.0 });
    if shifted.llt(Side::Lower).is_err() {
        let qmin = q.self_adjoint_eigenvalues(Side::Lower).map_err(|e| Error::Linalg(format!("{e:?}")))?;
        if qmin.first().is_some_and(|&v| v < -delta) {
            return Err(Error::invalid("Q matrix", format!("is not positive semi-definite (eigenvalue {:.3e})", qmin[0])));
        }
    }
    Ok(())
}

/// The DARE residual A ᵀPA − P − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q and the gain G.
fn residual_and_gain(a: MatRef<'_, f64>, b: MatRef<'_, f64>, q: MatRef<'_, f64>, r: MatRef<'_, f64>, p: MatRef<'_, f64>) -> Result<(Mat<f64>, Mat<f64>)> {
    let pa = p * a;
    let pb = p * b;
    let s = r + b.transpose() * &pb;
    let bpa = b.transpose() * &pa;
    let g = solve_spd(s.as_ref(), bpa.as_ref(), "R + BᵀPB")?;
    let mut res = a.transpose() * &pa - p - (a.transpose() * &pb) * &g + q;
    symmetrize(&mut res);
    Ok((res, g))
}

fn solve_spd(s: MatRef<'_, f64>, rhs: MatRef<'_, f64>, what: &str) -> Result<Mat<f64>> {
    match s.llt(Side::Lower) {
        Ok(llt) => Ok(llt.solve(rhs)),
        Err(_) => linalg::solve(s, rhs, what),
    }
}

/// Solve the Stein equation X = A_cᵀ X A_c + M by Smith's doubling. `None` when the powers
/// A_c^(2^k) do not decay, i.e. ρ(A_c) ≥ 1 (or too close to 1 for 60 doublings): the doubling
/// doubles as the stability test, with no eigen-decomposition.
fn stein(ac: MatRef<'_, f64>, m: MatRef<'_, f64>) -> Option<Mat<f64>> {
    let mut x = m.to_owned();
    let mut ak = ac.to_owned();
    for _ in 0..60 {
        let dx = ak.transpose() * &x * &ak;
        let small = dx.norm_l2() <= 1e-17 * x.norm_l2().max(1e-300);
        x += &dx;
        if small {
            symmetrize(&mut x);
            return Some(x);
        }
        ak = &ak * &ak;
        let size = ak.norm_max();
        if !size.is_finite() || size > 1e100 {
            return None;
        }
        if size < 1e-300 {
            symmetrize(&mut x);
            return Some(x);
        }
    }
    None
}

/// The stabilizing solution P of the DARE, with its gain; see the module docs.
///
/// Orders n, m ≤ [`SMALL_MAX`] take a path with the same method on plain dense loops (see
/// `riccati/small.rs`); [`dare_general`] is the faer path every order can take.
pub fn dare(a: MatRef<'_, f64>, b: MatRef<'_, f64>, q: MatRef<'_, f64>, r: MatRef<'_, f64>, opts: &DareOptions) -> Result<Lqr> {
    if a.nrows() <= SMALL_MAX && b.ncols() <= SMALL_MAX && a.nrows() > 0 {
        return small::dare_small(a, b, q, r, opts);
    }
    dare_general(a, b, q, r, opts)
}

/// [`dare`] on faer's kernels at any order (the path above [`SMALL_MAX`]); public so that the
/// two paths can be compared.
pub fn dare_general(a: MatRef<'_, f64>, b: MatRef<'_, f64>, q: MatRef<'_, f64>, r: MatRef<'_, f64>, opts: &DareOptions) -> Result<Lqr> {
    linalg::with_parallelism(a.nrows(), || dare_inner(a, b, q, r, opts))
}

/// Eigenvalues, by the small path's QR iteration at orders ≤ [`SMALL_MAX`].
fn eig(m: MatRef<'_, f64>) -> Result<Vec<c64>> {
    if m.nrows() <= SMALL_MAX {
        small::eigenvalues(m)
    } else {
        linalg::eigenvalues(m)
    }
}

fn dare_inner(a: MatRef<'_, f64>, b: MatRef<'_, f64>, q: MatRef<'_, f64>, r: MatRef<'_, f64>, opts: &DareOptions) -> Result<Lqr> {
    validate(a, b, q, r)?;
    let n = a.nrows();
    let rinv_bt = solve_spd(r, b.transpose(), "R")?;
    let mut gk = b * &rinv_bt;
    symmetrize(&mut gk);
    let mut ak = a.to_owned();
    let mut hk = q.to_owned();
    let eye = Mat::<f64>::identity(n, n);
    let mut iterations = 0;
    let mut converged = false;
    let scale0 = a.norm_l2() + gk.norm_l2() + q.norm_l2() + 1.0;
    for it in 0..opts.max_iter {
        iterations = it + 1;
        let w = &eye + &gk * &hk;
        let lu = w.partial_piv_lu();
        let y1 = lu.solve(&ak); // W⁻¹A
        let y2 = lu.solve(&gk); // W⁻¹G
        let a_next = &ak * &y1;
        let mut g_next = &gk + &ak * &y2 * ak.transpose();
        let mut h_next = &hk + ak.transpose() * &hk * &y1;
        symmetrize(&mut g_next);
        symmetrize(&mut h_next);
        let hn = h_next.norm_l2();
        if !hn.is_finite() || hn > 1e15 * scale0 {
            break;
        }
        let change = (&h_next - &hk).norm_l2() / hn.max(1e-300);
        ak = a_next;
        gk = g_next;
        hk = h_next;
        if change <= opts.tol || ak.norm_l2() <= 1e-300 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(explain_failure(a, b, "the doubling iteration did not converge"));
    }
    let mut p = hk;
    let (mut res, mut g) = residual_and_gain(a, b, q, r, p.as_ref())?;
    let mut rel = res.norm_l2() / p.norm_l2().max(1.0);
    for _ in 0..opts.refine {
        // SDA's answer is usually at round-off already; refine only when it is not
        if rel <= 1e-14 {
            break;
        }
        let ac = a - b * &g;
        let Some(dp) = stein(ac.as_ref(), res.as_ref()) else {
            break;
        };
        let p_new = &p + &dp;
        let (res_new, g_new) = residual_and_gain(a, b, q, r, p_new.as_ref())?;
        let rel_new = res_new.norm_l2() / p_new.norm_l2().max(1.0);
        if rel_new.partial_cmp(&rel) != Some(std::cmp::Ordering::Less) {
            break;
        }
        p = p_new;
        res = res_new;
        g = g_new;
        rel = rel_new;
    }
    if !p.norm_max().is_finite() || !g.norm_max().is_finite() {
        return Err(explain_failure(a, b, "the solution is not finite"));
    }
    let ac = a - b * &g;
    let closed_loop = linalg::eigenvalues(ac.as_ref())?;
    let rho = closed_loop.iter().map(|z| z.norm()).fold(0.0, f64::max);
    if rho >= 1.0 - 1e-12 {
        return Err(explain_failure(a, b, &format!("the closed loop A − BG has spectral radius {rho:.6} ≥ 1")));
    }
    if rel > 1e-6 {
        return Err(Error::Riccati(format!("relative residual {rel:.2e} after refinement: the problem is too ill-conditioned")));
    }
    Ok(Lqr { g, p, closed_loop, residual: rel, iterations })
}

/// Name the reason a DARE has no stabilizing solution: an unstable mode B cannot reach.
fn explain_failure(a: MatRef<'_, f64>, b: MatRef<'_, f64>, what: &str) -> Error {
    let mut bad = vec![];
    if let Ok(eigs) = linalg::eigenvalues(a) {
        for l in eigs {
            if l.norm() >= 1.0 - 1e-9 {
                if let Ok(margin) = pbh_margin(a, b, l) {
                    if margin < 1e-9 {
                        bad.push(format!("{:.6}{:+.6}i (|λ| = {:.6})", l.re, l.im, l.norm()));
                    }
                }
            }
        }
    }
    if bad.is_empty() {
        Error::Riccati(format!("no stabilizing solution: {what} (is (A, Q) detectable?)"))
    } else {
        Error::Riccati(format!(
            "(A, B) is not stabilizable: the eigenvalue(s) {} of A lie on or outside the unit circle and B cannot move them ({what})",
            bad.join(", ")
        ))
    }
}

/// The discrete LQR gain for z_{k+1} = A z_k + B u_k minimizing Σ zᵀQz + uᵀRu.
pub fn dlqr(a: MatRef<'_, f64>, b: MatRef<'_, f64>, q: MatRef<'_, f64>, r: MatRef<'_, f64>) -> Result<Lqr> {
    dare(a, b, q, r, &DareOptions::default())
}

/// The observer design: gain and error dynamics.
#[derive(Debug, Clone)]
pub struct Observer {
    /// L (n × p): the current estimator Ẑ_k = Z̄_k + L(Y_k − C Z̄_k).
    pub l: Mat<f64>,
    /// Riccati solution of the dual problem.
    pub p: Mat<f64>,
    /// Eigenvalues of A − L C A, the error dynamics E_k = (A − LCA) E_{k−1}.
    pub error_dynamics: Vec<c64>,
    /// Relative residual of the dual DARE.
    pub residual: f64,
}

/// The observer gain L that makes eig(A − L C A) small: the dual problem on (Aᵀ, (CA)ᵀ) with
/// weights `q` (n × n) and `r` (p × p), L = Gᵀ. A typed error when (A, CA) is not detectable.
pub fn observer_gain(a: MatRef<'_, f64>, c: MatRef<'_, f64>, q: MatRef<'_, f64>, r: MatRef<'_, f64>) -> Result<Observer> {
    let n = a.nrows();
    check(a, "A matrix", (n, n))?;
    if c.ncols() != n {
        return Err(Error::shape("C matrix", (c.nrows().max(1), n), (c.nrows(), c.ncols())));
    }
    check(c, "C matrix", (c.nrows(), n))?;
    let ca = c * a;
    let at = a.transpose().to_owned();
    let cat = ca.transpose().to_owned();
    let d = dare(at.as_ref(), cat.as_ref(), q, r, &DareOptions::default()).map_err(|e| match e {
        Error::Riccati(msg) => Error::Riccati(format!("observer: (A, CA) is not detectable or the dual DARE failed: {msg}")),
        other => other,
    })?;
    let l = d.g.transpose().to_owned();
    let err = a - &l * &ca;
    let error_dynamics = eig(err.as_ref())?;
    Ok(Observer { l, p: d.p, error_dynamics, residual: d.residual })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(r: usize, c: usize, v: &[f64]) -> Mat<f64> {
        crate::linalg::from_row_major(r, c, v)
    }

    #[test]
    fn scalar_closed_form() {
        // p = a²p − a²p²b²/(r + b²p) + q, a=2, b=1, q=1, r=1: p² − 4p − 1 = 0 → p = 2 + √5.
        let l = dlqr(m(1, 1, &[2.0]).as_ref(), m(1, 1, &[1.0]).as_ref(), m(1, 1, &[1.0]).as_ref(), m(1, 1, &[1.0]).as_ref()).unwrap();
        assert!((l.p[(0, 0)] - (2.0 + 5f64.sqrt())).abs() < 1e-12);
        let g = 2.0 * l.p[(0, 0)] / (1.0 + l.p[(0, 0)]);
        assert!((l.g[(0, 0)] - g).abs() < 1e-12);
    }

    #[test]
    fn singular_a_and_rectangular_b() {
        let a = m(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
        let b = m(3, 1, &[0.0, 0.0, 1.0]);
        let l = dlqr(a.as_ref(), b.as_ref(), Mat::identity(3, 3).as_ref(), Mat::identity(1, 1).as_ref()).unwrap();
        assert!(l.residual < 1e-13, "{}", l.residual);
        assert!(l.closed_loop.iter().all(|z| z.norm() < 1.0));
    }

    #[test]
    fn not_stabilizable_is_a_typed_error() {
        let a = m(2, 2, &[1.5, 0.0, 0.0, 0.5]);
        let b = m(2, 1, &[0.0, 1.0]);
        let e = dlqr(a.as_ref(), b.as_ref(), Mat::identity(2, 2).as_ref(), Mat::identity(1, 1).as_ref()).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, Error::Riccati(_)), "{msg}");
        assert!(msg.contains("not stabilizable") && msg.contains("1.5"), "{msg}");
    }

    #[test]
    fn bad_weights() {
        let a = Mat::<f64>::identity(2, 2);
        let b = m(2, 1, &[0.0, 1.0]);
        let r = m(1, 1, &[-1.0]);
        assert!(matches!(dlqr(a.as_ref(), b.as_ref(), a.as_ref(), r.as_ref()), Err(Error::InvalidValue { .. })));
        let q = m(2, 3, &[0.0; 6]);
        assert!(matches!(dlqr(a.as_ref(), b.as_ref(), q.as_ref(), Mat::identity(1, 1).as_ref()), Err(Error::Dimension { .. })));
    }

    #[test]
    fn observer_error_dynamics_stable() {
        let a = m(3, 3, &[1.1, 0.3, 0.0, -0.2, 0.9, 0.1, 0.0, 0.05, 1.0]);
        let c = m(1, 3, &[0.0, 0.0, 1.0]);
        let o = observer_gain(a.as_ref(), c.as_ref(), Mat::identity(3, 3).as_ref(), Mat::identity(1, 1).as_ref()).unwrap();
        assert!(o.error_dynamics.iter().all(|z| z.norm() < 1.0));
    }
}
