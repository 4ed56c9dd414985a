//! The DARE at small orders (n, m ≤ [`SMALL_MAX`]) on plain column-major arrays.
//!
//! The same method as the general path (SDA, then Newton–Hewer refinement only when SDA's
//! residual is above round-off, then the eigenvalues of A − BG), with the matrix products, LU and
//! Cholesky factorizations written as dense loops and the eigenvalues by balancing, reduction to
//! Hessenberg form and the shifted QR iteration (EISPACK's `balanc`/`elmhes`/`hqr`). At these
//! orders faer's kernels spend most of their time on dispatch and workspace (a 20 × 20 product
//! takes 17 µs there, 2 µs here; the eigenvalues 130 µs against 25 µs). On x86-64 with AVX2
//! the loops are compiled a second time for it and chosen at run time; no fused multiply-add is
//! used, so both versions give the same bits.

use super::{explain_failure, validate, DareOptions, Lqr};
use crate::error::{Error, Result};
use crate::linalg;
use faer::{c64, Mat, MatRef};

/// The largest order n (and input count m) the small path takes.
pub const SMALL_MAX: usize = 32;

/// A dense column-major matrix.
#[derive(Clone, Debug)]
pub(super) struct D {
    r: usize,
    c: usize,
    v: Vec<f64>,
}

impl D {
    fn zeros(r: usize, c: usize) -> D {
        D { r, c, v: vec![0.0; r * c] }
    }
    fn from_ref(m: MatRef<'_, f64>) -> D {
        let (r, c) = (m.nrows(), m.ncols());
        let mut v = Vec::with_capacity(r * c);
        for j in 0..c {
            for i in 0..r {
                v.push(m[(i, j)]);
            }
        }
        D { r, c, v }
    }
    fn to_mat(&self) -> Mat<f64> {
        Mat::from_fn(self.r, self.c, |i, j| self.v[i + j * self.r])
    }
    #[inline(always)]
    fn at(&self, i: usize, j: usize) -> f64 {
        self.v[i + j * self.r]
    }
    /// Frobenius norm.
    #[inline(always)]
    fn fro(&self) -> f64 {
        self.v.iter().map(|x| x * x).sum::<f64>().sqrt()
    }
    #[inline(always)]
    fn max_abs(&self) -> f64 {
        self.v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
    }
}

#[inline(always)]
fn transpose(a: &D) -> D {
    let mut t = D::zeros(a.c, a.r);
    transpose_into(&mut t.v, &a.v, a.r, a.c);
    t
}

/// dst (c × r) = srcᵀ for a column-major src (r × c).
#[inline(always)]
fn transpose_into(dst: &mut [f64], src: &[f64], r: usize, c: usize) {
    for j in 0..c {
        for i in 0..r {
            dst[j + i * c] = src[i + j * r];
        }
    }
}

/// out += a·b, register-blocked: blocks of up to eight rows by four columns of `out` are
/// accumulated in fixed-size arrays (kept in vector registers), reading a and b in place.
#[inline(always)]
fn gemm_acc(out: &mut D, a: &D, b: &D) {
    debug_assert!(a.c == b.r && out.r == a.r && out.c == b.c);
    gemm_raw(&mut out.v, &a.v, &b.v, a.r, a.c, b.c);
}

/// out (r × c) += a (r × k) · b (k × c), all column-major slices.
#[inline(always)]
fn gemm_raw(out: &mut [f64], a: &[f64], b: &[f64], r: usize, k: usize, c: usize) {
    let mut j0 = 0;
    while j0 + 4 <= c {
        gemm_rows::<4>(out, a, b, r, k, j0);
        j0 += 4;
    }
    while j0 < c {
        gemm_rows::<1>(out, a, b, r, k, j0);
        j0 += 1;
    }
}

#[inline(always)]
fn gemm_rows<const CB: usize>(out: &mut [f64], a: &[f64], b: &[f64], r: usize, k: usize, j0: usize) {
    let mut i0 = 0;
    while i0 + 8 <= r {
        gemm_block::<8, CB>(out, a, b, r, k, i0, j0);
        i0 += 8;
    }
    if i0 + 4 <= r {
        gemm_block::<4, CB>(out, a, b, r, k, i0, j0);
        i0 += 4;
    }
    while i0 < r {
        gemm_block::<1, CB>(out, a, b, r, k, i0, j0);
        i0 += 1;
    }
}

/// out[i0..i0+RB, j0..j0+CB] += a[i0..i0+RB, :]·b[:, j0..j0+CB].
#[inline(always)]
fn gemm_block<const RB: usize, const CB: usize>(out: &mut [f64], a: &[f64], b: &[f64], r: usize, k: usize, i0: usize, j0: usize) {
    let mut acc = [[0.0f64; RB]; CB];
    for l in 0..k {
        let av: &[f64; RB] = a[l * r + i0..l * r + i0 + RB].try_into().unwrap();
        for (jj, accj) in acc.iter_mut().enumerate() {
            let s = b[l + (j0 + jj) * k];
            for t in 0..RB {
                accj[t] += av[t] * s;
            }
        }
    }
    for (jj, accj) in acc.iter().enumerate() {
        let o = &mut out[(j0 + jj) * r + i0..(j0 + jj) * r + i0 + RB];
        for t in 0..RB {
            o[t] += accj[t];
        }
    }
}

#[inline(always)]
fn mul(a: &D, b: &D) -> D {
    let mut out = D::zeros(a.r, b.c);
    gemm_acc(&mut out, a, b);
    out
}

/// x + y·s elementwise (same shapes).
#[inline(always)]
fn axpy(x: &mut D, y: &D, s: f64) {
    for (a, &b) in x.v.iter_mut().zip(&y.v) {
        *a += b * s;
    }
}

#[inline(always)]
fn symmetrize(m: &mut D) {
    let n = m.r;
    for j in 0..n {
        for i in 0..j {
            let v = 0.5 * (m.v[i + j * n] + m.v[j + i * n]);
            m.v[i + j * n] = v;
            m.v[j + i * n] = v;
        }
    }
}

/// LU with partial pivoting in place; the row permutation as `piv[k]` = row swapped with k.
/// A zero pivot is left in place (the solves then give infinities, which the callers detect).
#[inline(always)]
fn lu(a: &mut D) -> Vec<usize> {
    let mut piv = vec![0; a.r];
    lu_into(a, &mut piv);
    piv
}

#[inline(always)]
fn lu_into(a: &mut D, piv: &mut [usize]) {
    let n = a.r;
    for k in 0..n {
        let mut p = k;
        let mut best = a.v[k + k * n].abs();
        for i in k + 1..n {
            let v = a.v[i + k * n].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        piv[k] = p;
        if p != k {
            for j in 0..n {
                a.v.swap(k + j * n, p + j * n);
            }
        }
        let d = a.v[k + k * n];
        if d != 0.0 {
            let inv = 1.0 / d;
            for i in k + 1..n {
                a.v[i + k * n] *= inv;
            }
        }
        let (left, right) = a.v.split_at_mut((k + 1) * n);
        let lk = &left[k * n + k + 1..k * n + n];
        for j in 0..n - k - 1 {
            let col = &mut right[j * n..(j + 1) * n];
            let s = col[k];
            if s != 0.0 {
                for (o, &l) in col[k + 1..].iter_mut().zip(lk) {
                    *o -= l * s;
                }
            }
        }
    }
}

/// Solve (LU) x = b for every column of b at once: the right-hand sides are worked on by rows
/// (of bᵀ, contiguous), so each elimination step is one long vector update.
#[inline(always)]
fn lu_solve(f: &D, piv: &[usize], b: &mut D) {
    let mut work = vec![0.0; b.v.len()];
    lu_solve_ws(f, piv, b, &mut work);
}

/// [`lu_solve`] with a workspace of b's size.
#[inline(always)]
fn lu_solve_ws(f: &D, piv: &[usize], b: &mut D, work: &mut [f64]) {
    let (n, c) = (f.r, b.c);
    transpose_into(work, &b.v, n, c); // c × n: column i is row i of b
    for (k, &p) in piv.iter().enumerate() {
        if p != k {
            let (lo, hi) = work.split_at_mut(p * c);
            lo[k * c..(k + 1) * c].swap_with_slice(&mut hi[..c]);
        }
    }
    for k in 0..n {
        let (lo, hi) = work.split_at_mut((k + 1) * c);
        let xk = &lo[k * c..];
        for i in k + 1..n {
            let l = f.v[i + k * n];
            if l != 0.0 {
                for (o, &v) in hi[(i - k - 1) * c..(i - k) * c].iter_mut().zip(xk) {
                    *o -= l * v;
                }
            }
        }
    }
    for k in (0..n).rev() {
        let (lo, hi) = work.split_at_mut(k * c);
        let xk = &mut hi[..c];
        let inv = 1.0 / f.v[k + k * n];
        for v in xk.iter_mut() {
            *v *= inv;
        }
        for i in 0..k {
            let u = f.v[i + k * n];
            if u != 0.0 {
                for (o, &v) in lo[i * c..(i + 1) * c].iter_mut().zip(xk.iter()) {
                    *o -= u * v;
                }
            }
        }
    }
    transpose_into(&mut b.v, work, c, n);
}

/// Cholesky factor L (lower) of a symmetric matrix, or `None` when a pivot is not positive.
#[inline(always)]
fn cholesky(a: &D) -> Option<D> {
    let n = a.r;
    let mut l = D::zeros(n, n);
    for j in 0..n {
        let mut d = a.v[j + j * n];
        for k in 0..j {
            d -= l.v[j + k * n] * l.v[j + k * n];
        }
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return None;
        }
        let d = d.sqrt();
        l.v[j + j * n] = d;
        for i in j + 1..n {
            let mut s = a.v[i + j * n];
            for k in 0..j {
                s -= l.v[i + k * n] * l.v[j + k * n];
            }
            l.v[i + j * n] = s / d;
        }
    }
    Some(l)
}

/// Solve (L Lᵀ) x = b in place.
#[inline(always)]
fn cholesky_solve(l: &D, b: &mut D) {
    let n = l.r;
    for j in 0..b.c {
        let x = &mut b.v[j * n..(j + 1) * n];
        for k in 0..n {
            x[k] /= l.v[k + k * n];
            let xk = x[k];
            let col = &l.v[k * n + k + 1..(k + 1) * n];
            for (o, &v) in x[k + 1..].iter_mut().zip(col) {
                *o -= v * xk;
            }
        }
        for k in (0..n).rev() {
            let col = &l.v[k * n + k + 1..(k + 1) * n];
            let s: f64 = col.iter().zip(&x[k + 1..]).map(|(a, b)| a * b).sum();
            x[k] = (x[k] - s) / l.v[k + k * n];
        }
    }
}

/// s⁻¹ rhs for a symmetric s: Cholesky, or LU when s is not positive definite (then a singular
/// s is an error naming `what`), as `solve_spd` of the general path.
#[inline(always)]
fn solve_spd(s: &D, rhs: &D, what: &str) -> Result<D> {
    let mut x = rhs.clone();
    if let Some(l) = cholesky(s) {
        cholesky_solve(&l, &mut x);
        return Ok(x);
    }
    let mut f = s.clone();
    let piv = lu(&mut f);
    lu_solve(&f, &piv, &mut x);
    if x.v.iter().all(|v| v.is_finite()) {
        Ok(x)
    } else {
        Err(Error::Linalg(format!("{what} is singular")))
    }
}

/// The DARE residual and the gain, as `residual_and_gain` of the general path.
#[inline(always)]
fn residual_and_gain(a: &D, at: &D, b: &D, bt: &D, q: &D, r: &D, p: &D) -> Result<(D, D)> {
    let pa = mul(p, a);
    let pb = mul(p, b);
    let mut s = r.clone();
    gemm_acc(&mut s, bt, &pb);
    let bpa = mul(bt, &pa);
    let g = solve_spd(&s, &bpa, "R + BᵀPB")?;
    let mut res = mul(at, &pa);
    let atpb = mul(at, &pb);
    let atpbg = mul(&atpb, &g);
    for (((o, &pv), &qv), &k) in res.v.iter_mut().zip(&p.v).zip(&q.v).zip(&atpbg.v) {
        *o = *o - pv - k + qv;
    }
    symmetrize(&mut res);
    Ok((res, g))
}

/// Smith's doubling for X = A_cᵀ X A_c + M, as `stein` of the general path.
#[inline(always)]
fn stein(ac: &D, m: &D) -> Option<D> {
    let mut x = m.clone();
    let mut ak = ac.clone();
    for _ in 0..60 {
        let akt = transpose(&ak);
        let dx = mul(&mul(&akt, &x), &ak);
        let small = dx.fro() <= 1e-17 * x.fro().max(1e-300);
        axpy(&mut x, &dx, 1.0);
        if small {
            symmetrize(&mut x);
            return Some(x);
        }
        ak = mul(&ak, &ak);
        let size = ak.max_abs();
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

/// The quick checks of `validate` on dense copies; when one fails the general `validate` is run
/// to name the reason (so the errors are the same on both paths).
#[inline(always)]
fn quick_valid(q: &D, r: &D) -> bool {
    let asym = |x: &D| {
        let n = x.r;
        let mut d = 0.0f64;
        for j in 0..n {
            for i in 0..j {
                d = d.max((x.v[i + j * n] - x.v[j + i * n]).abs());
            }
        }
        d / x.max_abs().max(1.0)
    };
    if asym(q) > 1e-10 || asym(r) > 1e-10 || cholesky(r).is_none() {
        return false;
    }
    let delta = 1e-10 * q.max_abs().max(1.0);
    let mut shifted = q.clone();
    for i in 0..q.r {
        shifted.v[i * (q.r + 1)] += delta;
    }
    cholesky(&shifted).is_some()
}

struct Solved {
    p: D,
    g: D,
    ac: D,
    residual: f64,
    iterations: usize,
}

/// Everything but the eigenvalues; `Err(None)` asks the caller to explain a failure.
#[inline(always)]
fn solve_impl(a: &D, b: &D, q: &D, r: &D, opts: &DareOptions) -> std::result::Result<Solved, Option<Error>> {
    let n = a.r;
    let at = transpose(a);
    let bt = transpose(b);
    let rinv_bt = solve_spd(r, &bt, "R").map_err(Some)?;
    let mut gk = mul(b, &rinv_bt);
    symmetrize(&mut gk);
    let mut ak = a.clone();
    let mut hk = q.clone();
    let mut iterations = 0;
    let mut converged = false;
    let scale0 = a.fro() + gk.fro() + q.fro() + 1.0;
    let nn = n * n;
    let mut rhs = D::zeros(n, 2 * n);
    let mut work = vec![0.0; 2 * nn];
    let mut piv = vec![0; n];
    let (mut w, mut akt, mut t) = (D::zeros(n, n), D::zeros(n, n), D::zeros(n, n));
    let (mut a_next, mut g_next, mut h_next) = (D::zeros(n, n), D::zeros(n, n), D::zeros(n, n));
    let mut prev_change = f64::INFINITY;
    // (residual, gain, relative residual) of an H_k accepted before `change` reached `tol`
    let mut early: Option<(D, D, f64)> = None;
    for it in 0..opts.max_iter {
        iterations = it + 1;
        w.v.fill(0.0);
        for i in 0..n {
            w.v[i * (n + 1)] = 1.0;
        }
        gemm_acc(&mut w, &gk, &hk);
        lu_into(&mut w, &mut piv);
        rhs.v[..nn].copy_from_slice(&ak.v);
        rhs.v[nn..].copy_from_slice(&gk.v);
        lu_solve_ws(&w, &piv, &mut rhs, &mut work); // [Y₁, Y₂] = [W⁻¹A, W⁻¹G]
        let (y1, y2) = rhs.v.split_at(nn);
        transpose_into(&mut akt.v, &ak.v, n, n);
        // H_{k+1} = H + (AᵀH)Y₁
        t.v.fill(0.0);
        gemm_acc(&mut t, &akt, &hk);
        h_next.v.copy_from_slice(&hk.v);
        gemm_raw(&mut h_next.v, &t.v, y1, n, n, n);
        symmetrize(&mut h_next);
        let hn = h_next.fro();
        if !hn.is_finite() || hn > 1e15 * scale0 {
            break;
        }
        let mut diff = 0.0;
        for (x, y) in h_next.v.iter().zip(&hk.v) {
            diff += (x - y) * (x - y);
        }
        let change = diff.sqrt() / hn.max(1e-300);
        std::mem::swap(&mut hk, &mut h_next);
        if change <= opts.tol {
            // A_{k+1} and G_{k+1} are not needed any more
            converged = true;
            break;
        }
        // The convergence is quadratic, change_{k+1} ≈ c·change_k², with c estimated from the last
        // two steps. When the next change is predicted below `tol`, H_k is taken if its residual
        // is at round-off already (the test the refinement below makes), which saves the last
        // doubling step (it only confirms); else the doubling goes on. Tried once.
        if early.is_none() && change <= 1e-6 && prev_change.is_finite() {
            let c = change / (prev_change * prev_change);
            if c * change * change <= opts.tol {
                let (res, g) = residual_and_gain(a, &at, b, &bt, q, r, &hk).map_err(Some)?;
                let rel = res.fro() / hk.fro().max(1.0);
                let accept = rel <= 1e-14;
                early = Some((res, g, rel));
                if accept {
                    converged = true;
                    break;
                }
            }
        }
        prev_change = change;
        // A_{k+1} = A Y₁, G_{k+1} = G + (A Y₂)Aᵀ
        a_next.v.fill(0.0);
        gemm_raw(&mut a_next.v, &ak.v, y1, n, n, n);
        t.v.fill(0.0);
        gemm_raw(&mut t.v, &ak.v, y2, n, n, n);
        g_next.v.copy_from_slice(&gk.v);
        gemm_acc(&mut g_next, &t, &akt);
        symmetrize(&mut g_next);
        std::mem::swap(&mut ak, &mut a_next);
        std::mem::swap(&mut gk, &mut g_next);
        if ak.fro() <= 1e-300 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(None);
    }
    let mut p = hk;
    let (mut res, mut g, mut rel) = match early {
        Some((res, g, rel)) if rel <= 1e-14 => (res, g, rel),
        _ => {
            let (res, g) = residual_and_gain(a, &at, b, &bt, q, r, &p).map_err(Some)?;
            let rel = res.fro() / p.fro().max(1.0);
            (res, g, rel)
        }
    };
    let closed = |g: &D| {
        let mut ac = a.clone();
        axpy(&mut ac, &mul(b, g), -1.0);
        ac
    };
    for _ in 0..opts.refine {
        if rel <= 1e-14 {
            break;
        }
        let ac = closed(&g);
        let Some(dp) = stein(&ac, &res) else {
            break;
        };
        let mut p_new = p.clone();
        axpy(&mut p_new, &dp, 1.0);
        let (res_new, g_new) = residual_and_gain(a, &at, b, &bt, q, r, &p_new).map_err(Some)?;
        let rel_new = res_new.fro() / p_new.fro().max(1.0);
        if rel_new.partial_cmp(&rel) != Some(std::cmp::Ordering::Less) {
            break;
        }
        p = p_new;
        res = res_new;
        g = g_new;
        rel = rel_new;
    }
    let ac = closed(&g);
    Ok(Solved { p, g, ac, residual: rel, iterations })
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn solve_avx2(a: &D, b: &D, q: &D, r: &D, opts: &DareOptions) -> std::result::Result<Solved, Option<Error>> {
    solve_impl(a, b, q, r, opts)
}

fn solve_dispatch(a: &D, b: &D, q: &D, r: &D, opts: &DareOptions) -> std::result::Result<Solved, Option<Error>> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, detected just above.
            return unsafe { solve_avx2(a, b, q, r, opts) };
        }
    }
    solve_impl(a, b, q, r, opts)
}

/// The small-order DARE; same contract and errors as the general path.
pub(super) fn dare_small(a: MatRef<'_, f64>, b: MatRef<'_, f64>, q: MatRef<'_, f64>, r: MatRef<'_, f64>, opts: &DareOptions) -> Result<Lqr> {
    let (n, m) = (a.nrows(), b.ncols());
    linalg::check(a, "A matrix", (n, n))?;
    linalg::check(b, "B matrix", (n, m))?;
    linalg::check(q, "Q matrix", (n, n))?;
    linalg::check(r, "R matrix", (m, m))?;
    if m == 0 {
        return Err(Error::invalid("B matrix", "has no columns (no control)"));
    }
    let (da, db, dq, dr) = (D::from_ref(a), D::from_ref(b), D::from_ref(q), D::from_ref(r));
    if !quick_valid(&dq, &dr) {
        validate(a, b, q, r)?;
    }
    let s = match solve_dispatch(&da, &db, &dq, &dr, opts) {
        Ok(s) => s,
        Err(Some(e)) => return Err(e),
        Err(None) => return Err(explain_failure(a, b, "the doubling iteration did not converge")),
    };
    if !s.p.max_abs().is_finite() || !s.g.max_abs().is_finite() {
        return Err(explain_failure(a, b, "the solution is not finite"));
    }
    let closed_loop = eigenvalues_dense(s.ac)?;
    let rho = closed_loop.iter().map(|z| z.norm()).fold(0.0, f64::max);
    if rho >= 1.0 - 1e-12 {
        return Err(explain_failure(a, b, &format!("the closed loop A − BG has spectral radius {rho:.6} ≥ 1")));
    }
    if s.residual > 1e-6 {
        return Err(Error::Riccati(format!("relative residual {:.2e} after refinement: the problem is too ill-conditioned", s.residual)));
    }
    Ok(Lqr { g: s.g.to_mat(), p: s.p.to_mat(), closed_loop, residual: s.residual, iterations: s.iterations })
}

/// Eigenvalues of a small real square matrix (n ≤ [`SMALL_MAX`] by the callers): balancing,
/// Hessenberg reduction and the Francis double-shift QR iteration; faer's eigenvalues when the
/// QR iteration does not converge.
pub fn eigenvalues(m: MatRef<'_, f64>) -> Result<Vec<c64>> {
    eigenvalues_dense(D::from_ref(m))
}

fn eigenvalues_dense(m: D) -> Result<Vec<c64>> {
    let n = m.r;
    if n == 0 {
        return Ok(vec![]);
    }
    match hqr_eigenvalues(&m) {
        Some(v) => Ok(v),
        None => linalg::eigenvalues(m.to_mat().as_ref()),
    }
}

/// `balanc`, `elmhes` and `hqr` of EISPACK (in the Numerical Recipes form), 1-based inside.
fn hqr_eigenvalues(m: &D) -> Option<Vec<c64>> {
    let n = m.r;
    let w = n + 1;
    let mut h = vec![0.0; w * w];
    macro_rules! a {
        ($i:expr, $j:expr) => {
            h[($i) * w + ($j)]
        };
    }
    for i in 1..=n {
        for j in 1..=n {
            a!(i, j) = m.at(i - 1, j - 1);
        }
    }
    // balance (exact: scalings by powers of two)
    let radix = 2.0f64;
    let sqrdx = radix * radix;
    let mut done = false;
    while !done {
        done = true;
        for i in 1..=n {
            let (mut r, mut c) = (0.0f64, 0.0f64);
            for j in 1..=n {
                if j != i {
                    c += a!(j, i).abs();
                    r += a!(i, j).abs();
                }
            }
            if c != 0.0 && r != 0.0 {
                let mut g = r / radix;
                let mut f = 1.0;
                let s = c + r;
                while c < g {
                    f *= radix;
                    c *= sqrdx;
                }
                g = r * radix;
                while c > g {
                    f /= radix;
                    c /= sqrdx;
                }
                if (c + r) / f < 0.95 * s {
                    done = false;
                    let g = 1.0 / f;
                    for j in 1..=n {
                        a!(i, j) *= g;
                    }
                    for j in 1..=n {
                        a!(j, i) *= f;
                    }
                }
            }
        }
    }
    // reduce to upper Hessenberg form by stabilized elementary similarities
    for mm in 2..n {
        let mut x = 0.0f64;
        let mut i = mm;
        for j in mm..=n {
            if a!(j, mm - 1).abs() > x.abs() {
                x = a!(j, mm - 1);
                i = j;
            }
        }
        if i != mm {
            for j in (mm - 1)..=n {
                h.swap(i * w + j, mm * w + j);
            }
            for j in 1..=n {
                h.swap(j * w + i, j * w + mm);
            }
        }
        if x != 0.0 {
            for i in (mm + 1)..=n {
                let mut y = a!(i, mm - 1);
                if y != 0.0 {
                    y /= x;
                    a!(i, mm - 1) = y;
                    for j in mm..=n {
                        a!(i, j) -= y * a!(mm, j);
                    }
                    for j in 1..=n {
                        a!(j, mm) += y * a!(j, i);
                    }
                }
            }
        }
    }
    for i in 1..=n {
        for j in 1..=n {
            if i > j + 1 {
                a!(i, j) = 0.0;
            }
        }
    }
    // QR iteration on the Hessenberg matrix
    let sign = |a: f64, b: f64| if b >= 0.0 { a.abs() } else { -a.abs() };
    let mut wr = vec![0.0; w];
    let mut wi = vec![0.0; w];
    let mut anorm = 0.0;
    for i in 1..=n {
        for j in i.saturating_sub(1).max(1)..=n {
            anorm += a!(i, j).abs();
        }
    }
    let mut nn = n as isize;
    let mut t = 0.0;
    while nn >= 1 {
        let mut its = 0;
        loop {
            let nu = nn as usize;
            let mut l = nu;
            while l >= 2 {
                let mut s = a!(l - 1, l - 1).abs() + a!(l, l).abs();
                if s == 0.0 {
                    s = anorm;
                }
                if a!(l, l - 1).abs() + s == s {
                    a!(l, l - 1) = 0.0;
                    break;
                }
                l -= 1;
            }
            let mut x = a!(nu, nu);
            if l == nu {
                wr[nu] = x + t;
                wi[nu] = 0.0;
                nn -= 1;
            } else {
                let mut y = a!(nu - 1, nu - 1);
                let mut ww = a!(nu, nu - 1) * a!(nu - 1, nu);
                if l == nu - 1 {
                    let p = 0.5 * (y - x);
                    let q = p * p + ww;
                    let mut z = q.abs().sqrt();
                    x += t;
                    if q >= 0.0 {
                        z = p + sign(z, p);
                        wr[nu - 1] = x + z;
                        wr[nu] = x + z;
                        if z != 0.0 {
                            wr[nu] = x - ww / z;
                        }
                        wi[nu - 1] = 0.0;
                        wi[nu] = 0.0;
                    } else {
                        wr[nu - 1] = x + p;
                        wr[nu] = x + p;
                        wi[nu - 1] = -z;
                        wi[nu] = z;
                    }
                    nn -= 2;
                } else {
                    if its == 60 {
                        return None;
                    }
                    if its == 10 || its == 20 || its == 40 {
                        t += x;
                        for i in 1..=nu {
                            a!(i, i) -= x;
                        }
                        let s = a!(nu, nu - 1).abs() + a!(nu - 1, nu - 2).abs();
                        x = 0.75 * s;
                        y = x;
                        ww = -0.4375 * s * s;
                    }
                    its += 1;
                    let mut mm = nu - 2;
                    let (mut p, mut q, mut r);
                    loop {
                        let z = a!(mm, mm);
                        let r0 = x - z;
                        let s0 = y - z;
                        p = (r0 * s0 - ww) / a!(mm + 1, mm) + a!(mm, mm + 1);
                        q = a!(mm + 1, mm + 1) - z - r0 - s0;
                        r = a!(mm + 2, mm + 1);
                        let s = p.abs() + q.abs() + r.abs();
                        p /= s;
                        q /= s;
                        r /= s;
                        if mm == l {
                            break;
                        }
                        let u = a!(mm, mm - 1).abs() * (q.abs() + r.abs());
                        let v = p.abs() * (a!(mm - 1, mm - 1).abs() + z.abs() + a!(mm + 1, mm + 1).abs());
                        if u + v == v {
                            break;
                        }
                        mm -= 1;
                    }
                    for i in (mm + 2)..=nu {
                        a!(i, i - 2) = 0.0;
                        if i != mm + 2 {
                            a!(i, i - 3) = 0.0;
                        }
                    }
                    let mut k = mm;
                    while k < nu {
                        if k != mm {
                            p = a!(k, k - 1);
                            q = a!(k + 1, k - 1);
                            r = 0.0;
                            if k != nu - 1 {
                                r = a!(k + 2, k - 1);
                            }
                            x = p.abs() + q.abs() + r.abs();
                            if x != 0.0 {
                                p /= x;
                                q /= x;
                                r /= x;
                            }
                        }
                        let s = sign((p * p + q * q + r * r).sqrt(), p);
                        if s != 0.0 {
                            if k == mm {
                                if l != mm {
                                    a!(k, k - 1) = -a!(k, k - 1);
                                }
                            } else {
                                a!(k, k - 1) = -s * x;
                            }
                            p += s;
                            x = p / s;
                            y = q / s;
                            let z = r / s;
                            q /= p;
                            r /= p;
                            for j in k..=nu {
                                let mut pp = a!(k, j) + q * a!(k + 1, j);
                                if k != nu - 1 {
                                    pp += r * a!(k + 2, j);
                                    a!(k + 2, j) -= pp * z;
                                }
                                a!(k + 1, j) -= pp * y;
                                a!(k, j) -= pp * x;
                            }
                            let mmin = if nu < k + 3 { nu } else { k + 3 };
                            for i in l..=mmin {
                                let mut pp = x * a!(i, k) + y * a!(i, k + 1);
                                if k != nu - 1 {
                                    pp += z * a!(i, k + 2);
                                    a!(i, k + 2) -= pp * r;
                                }
                                a!(i, k + 1) -= pp * q;
                                a!(i, k) -= pp;
                            }
                        }
                        k += 1;
                    }
                }
            }
            if nn < 1 || l as isize >= nn - 1 {
                break;
            }
        }
    }
    let out: Vec<c64> = (1..=n).map(|i| c64::new(wr[i], wi[i])).collect();
    if out.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
        Some(out)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eig(v: &[f64], n: usize) -> Vec<c64> {
        let m = D { r: n, c: n, v: (0..n * n).map(|k| v[(k % n) * n + k / n]).collect() }; // row-major v
        hqr_eigenvalues(&m).expect("QR iteration converged")
    }

    /// Every expected eigenvalue has a partner within `tol` (a greedy matching).
    fn same(found: &[c64], expected: &[c64], tol: f64) {
        assert_eq!(found.len(), expected.len());
        let mut free = found.to_vec();
        for z in expected {
            let (k, d) = free.iter().enumerate().map(|(k, w)| (k, (z - w).norm())).min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
            assert!(d <= tol, "{z} not found in {found:?} (nearest at {d:.2e})");
            free.swap_remove(k);
        }
    }

    #[test]
    fn closed_forms() {
        same(&eig(&[0.0; 9], 3), &[c64::new(0.0, 0.0); 3], 0.0);
        let (c, s) = (0.6f64, 0.8f64);
        same(&eig(&[c, -s, s, c], 2), &[c64::new(c, s), c64::new(c, -s)], 1e-15);
        // companion matrix of (z − 1)(z − 2)(z + 3)(z² + 1) = z⁵ − z² ... expanded below
        // p(z) = (z² − 3z + 2)(z + 3)(z² + 1) = (z³ − 7z + 6)(z² + 1) = z⁵ − 6z³ + 6z² − 7z + 6
        let coeffs = [0.0, -6.0, 6.0, -7.0, 6.0]; // z⁵ + c₁z⁴ + … + c₅
        let n = 5;
        let mut comp = vec![0.0; n * n];
        for j in 0..n {
            comp[j] = -coeffs[j];
        }
        for i in 1..n {
            comp[i * n + i - 1] = 1.0;
        }
        let roots = [c64::new(1.0, 0.0), c64::new(2.0, 0.0), c64::new(-3.0, 0.0), c64::new(0.0, 1.0), c64::new(0.0, -1.0)];
        same(&eig(&comp, n), &roots, 1e-12);
        // upper triangular with entries of very different sizes (balancing at work)
        let t = [1e-6, 1e6, 3.0, 0.0, 2.0, 1e8, 0.0, 0.0, -5.0];
        same(&eig(&t, 3), &[c64::new(1e-6, 0.0), c64::new(2.0, 0.0), c64::new(-5.0, 0.0)], 1e-9);
        // a defective Jordan block: the eigenvalue to ~ε^(1/4)
        let j = [0.5, 1.0, 0.0, 0.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.5];
        same(&eig(&j, 4), &[c64::new(0.5, 0.0); 4], 1e-3);
    }

    #[test]
    fn random_matrices_match_faer() {
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for n in 1..=SMALL_MAX {
            let v: Vec<f64> = (0..n * n).map(|_| next()).collect();
            let m = crate::linalg::from_row_major(n, n, &v);
            let reference = crate::linalg::eigenvalues(m.as_ref()).unwrap();
            same(&eig(&v, n), &reference, 1e-10 * (n as f64));
        }
    }
}
