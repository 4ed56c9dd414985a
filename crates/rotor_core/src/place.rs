//! Pole placement, for comparison with the Riccati design.
//!
//! The paper reports that MATLAB's `place` gave gains of order 1000 and huge control changes.
//! This is the textbook multi-input route (e.g. Chen, *Linear System Theory and Design*, §8.4):
//! a preliminary feedback K₀ (pseudo-random, fixed seed) makes A₀ = A − BK₀ cyclic, so that
//! (A₀, b) with b = B v (v = normalized ones) is controllable whenever (A, B) is — even when A
//! has a repeated eigenvalue, as the trim problem's A does (its constraint block is I) — and
//! Ackermann's formula places the poles of the single-input pair:
//!
//! ```text
//! k = e_nᵀ [b, A₀b, …, A₀^{n−1}b]⁻¹ φ(A₀),   φ(s) = Π (s − λ_i),   G = K₀ + v k,
//! ```
//!
//! so that eig(A − BG) = {λ_i}. It is exact in exact arithmetic, ill-conditioned for n beyond ten
//! or so, and gives no control over the size of G: exactly the weakness the paper saw.

use crate::error::{Error, Result};
use crate::linalg::{self, check};
use faer::{c64, Mat, MatRef};

/// A gain G (m × n) with eig(A − BG) = `poles` (complex poles in conjugate pairs).
pub fn place(a: MatRef<'_, f64>, b: MatRef<'_, f64>, poles: &[c64]) -> Result<Mat<f64>> {
    let (n, m) = (a.nrows(), b.ncols());
    check(a, "A matrix", (n, n))?;
    check(b, "B matrix", (n, m))?;
    if poles.len() != n {
        return Err(Error::length("poles", n, poles.len()));
    }
    // Characteristic polynomial coefficients c_0..c_n (monic, c_n = 1), complex arithmetic.
    let mut coef = vec![c64::new(1.0, 0.0)];
    for &p in poles {
        let mut next = vec![c64::new(0.0, 0.0); coef.len() + 1];
        for (k, &c) in coef.iter().enumerate() {
            next[k + 1] += c;
            next[k] -= c * p;
        }
        coef = next;
    }
    if coef.iter().any(|c| c.im.abs() > 1e-9 * c.norm().max(1.0)) {
        return Err(Error::invalid("poles", "complex poles must come in conjugate pairs"));
    }
    let coef: Vec<f64> = coef.iter().map(|c| c.re).collect();
    let mut last = Error::Linalg("pole placement failed".into());
    for seed in 0..8u64 {
        match place_with(a, b, &coef, poles, seed) {
            Ok(g) => return Ok(g),
            Err(e) => last = e,
        }
    }
    Err(last)
}

/// A reproducible pseudo-random preliminary gain (m × n) scaled to ‖A‖/‖B‖ (zero for seed 0
/// when there is a single input: Ackermann needs no help then).
fn preliminary_gain(m: usize, n: usize, scale: f64, seed: u64) -> Mat<f64> {
    let mut state = 0x9E37_79B9_7F4A_7C15u64 ^ seed.wrapping_mul(0xD1B5_4A32_D192_ED03);
    Mat::from_fn(m, n, |_, _| {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        if m == 1 && seed == 0 {
            0.0
        } else {
            scale * (((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5)
        }
    })
}

fn place_with(a: MatRef<'_, f64>, b: MatRef<'_, f64>, coef: &[f64], poles: &[c64], seed: u64) -> Result<Mat<f64>> {
    let (n, m) = (a.nrows(), b.ncols());
    let k0 = preliminary_gain(m, n, a.norm_l2() / b.norm_l2().max(1e-300), seed);
    let a0 = a - b * &k0;
    let a = a0.as_ref();
    let v = Mat::<f64>::from_fn(m, 1, |_, _| 1.0 / (m as f64).sqrt());
    let bv = b * &v;
    let mut ctrb = Mat::<f64>::zeros(n, n);
    let mut col = bv.clone();
    for k in 0..n {
        for i in 0..n {
            ctrb[(i, k)] = col[(i, 0)];
        }
        col = a * &col;
    }
    // φ(A) by Horner.
    let mut phi = Mat::<f64>::zeros(n, n);
    for k in (0..=n).rev() {
        phi = a * &phi;
        for i in 0..n {
            phi[(i, i)] += coef[k];
        }
    }
    let mut en = Mat::<f64>::zeros(n, 1);
    en[(n - 1, 0)] = 1.0;
    // kᵀ = φ(A)ᵀ C⁻ᵀ e_n.
    let y = linalg::solve(ctrb.transpose(), en.as_ref(), "the controllability matrix of (A, Bv)")?;
    let k = phi.transpose() * &y;
    let g = Mat::<f64>::from_fn(m, n, |i, j| k0[(i, j)] + v[(i, 0)] * k[(j, 0)]);
    let closed = a0.as_ref() + b * &k0 - b * &g;
    let achieved = linalg::eigenvalues(closed.as_ref())?;
    let worst = poles
        .iter()
        .map(|p| achieved.iter().map(|z| (z - p).norm()).fold(f64::INFINITY, f64::min))
        .fold(0.0, f64::max);
    if !g.norm_max().is_finite() || worst > 1e-4 {
        return Err(Error::Linalg(format!("pole placement is ill-conditioned here: poles missed by {worst:.2e}")));
    }
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn places_poles() {
        let a = linalg::from_row_major(3, 3, &[1.1, 0.3, 0.0, -0.2, 0.9, 0.1, 0.0, 0.05, 1.0]);
        let b = linalg::from_row_major(3, 2, &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        let poles = [c64::new(0.1, 0.2), c64::new(0.1, -0.2), c64::new(0.3, 0.0)];
        let g = place(a.as_ref(), b.as_ref(), &poles).unwrap();
        let e = linalg::eigenvalues((&a - &b * &g).as_ref()).unwrap();
        for p in poles {
            assert!(e.iter().any(|z| (z - p).norm() < 1e-8));
        }
    }
}
