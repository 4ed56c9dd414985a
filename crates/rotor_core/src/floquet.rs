//! Floquet analysis of a periodic orbit from its monodromy matrix.
//!
//! The multipliers are Λ = eig(Φ), Φ = ∂x(τ)/∂x(0) over one sampling interval τ. The
//! characteristic exponents are η = ln(Λ)/τ = ln|Λ|/τ + i arg(Λ)/τ: the real part is the modal
//! growth rate (negative = damped; `damping` below is −Re η), the imaginary part the frequency,
//! which is determined only modulo 2π/τ (ω = arg(Λ)/τ + k·2π/τ for any integer k: the principal
//! value in (−π/τ, π/τ] is returned). A real negative multiplier has frequency π/τ.

use crate::error::{Error, Result};
use faer::{c64, Mat, MatRef};

/// The Floquet decomposition.
#[derive(Debug, Clone)]
pub struct Floquet {
    /// Multipliers, sorted by modulus, largest first.
    pub multipliers: Vec<c64>,
    /// Right eigenvectors of Φ, one column per multiplier, unit 2-norm.
    pub eigenvectors: Mat<c64>,
    /// Exponents η = ln(Λ)/τ (principal branch).
    pub exponents: Vec<c64>,
    /// The sampling interval τ the monodromy spans.
    pub interval: f64,
}

impl Floquet {
    /// Decompose `phi` (n × n) sampled over `interval`.
    pub fn new(phi: MatRef<'_, f64>, interval: f64) -> Result<Self> {
        crate::linalg::with_parallelism(phi.nrows(), || Self::decompose(phi, interval))
    }

    fn decompose(phi: MatRef<'_, f64>, interval: f64) -> Result<Self> {
        let n = phi.nrows();
        crate::linalg::check(phi, "monodromy matrix", (n, n))?;
        if !(interval.is_finite() && interval > 0.0) {
            return Err(Error::invalid("interval", format!("{interval} must be positive")));
        }
        let eig = phi.eigen().map_err(|e| Error::Linalg(format!("eigen-decomposition failed: {e:?}")))?;
        let s = eig.S().column_vector();
        let u = eig.U();
        let mut order: Vec<usize> = (0..n).collect();
        let vals: Vec<c64> = (0..n).map(|i| s[i]).collect();
        // Largest modulus first; ties by positive imaginary part first, so conjugate pairs stay
        // adjacent in a fixed order.
        order.sort_by(|&i, &j| {
            let (a, b) = (vals[i], vals[j]);
            b.norm().partial_cmp(&a.norm()).unwrap_or(std::cmp::Ordering::Equal).then(b.im.partial_cmp(&a.im).unwrap_or(std::cmp::Ordering::Equal))
        });
        let multipliers: Vec<c64> = order.iter().map(|&i| vals[i]).collect();
        let mut eigenvectors = Mat::<c64>::from_fn(n, n, |r, c| {
            let col = order[c];
            let norm: f64 = (0..n).map(|k| u[(k, col)].norm_sqr()).sum::<f64>().sqrt();
            u[(r, col)] * c64::new(1.0 / norm.max(1e-300), 0.0)
        });
        repair_repeated(phi, &multipliers, &mut eigenvectors)?;
        let exponents = multipliers
            .iter()
            .map(|z| {
                let r = z.norm();
                c64::new(if r > 0.0 { r.ln() / interval } else { f64::NEG_INFINITY }, z.im.atan2(z.re) / interval)
            })
            .collect();
        Ok(Floquet { multipliers, eigenvectors, exponents, interval })
    }
    /// max |Λ|.
    pub fn spectral_radius(&self) -> f64 {
        self.multipliers.first().map_or(0.0, |z| z.norm())
    }
    /// Whether every multiplier is strictly inside the unit circle.
    pub fn is_stable(&self) -> bool {
        self.spectral_radius() < 1.0
    }
}

/// ‖Φv − λv‖ for unit v (the tests' check; [`repair_repeated`] computes all at once).
#[cfg(test)]
fn eig_residual(phi: MatRef<'_, f64>, lambda: c64, v: &Mat<c64>, col: usize) -> f64 {
    let n = phi.nrows();
    (0..n)
        .map(|i| {
            let mut s = -lambda * v[(i, col)];
            for k in 0..n {
                s += v[(k, col)] * phi[(i, k)];
            }
            s.norm_sqr()
        })
        .sum::<f64>()
        .sqrt()
}

/// The eigen-solver's vectors can be wrong for a repeated multiplier (faer 0.24 returns a
/// non-eigenvector for the second of a pair). Where a vector's residual is poor, replace the
/// vectors of its cluster of equal multipliers by an orthonormal basis of the numerical null
/// space of Φ − λI (the right singular vectors of its smallest singular values).
fn repair_repeated(phi: MatRef<'_, f64>, mult: &[c64], vecs: &mut Mat<c64>) -> Result<()> {
    let n = phi.nrows();
    let scale = phi.norm_l2().max(1e-300);
    let tol = 1e-8 * scale;
    // all the residuals ‖Φv_i − λ_i v_i‖ at once: one complex matrix product (BLAS-3)
    let phic = Mat::<c64>::from_fn(n, n, |r, c| c64::new(phi[(r, c)], 0.0));
    let pv = &phic * &*vecs;
    let residuals: Vec<f64> = (0..n).map(|i| (0..n).map(|r| (pv[(r, i)] - mult[i] * vecs[(r, i)]).norm_sqr()).sum::<f64>().sqrt()).collect();
    let mut done = vec![false; n];
    for i in 0..n {
        if done[i] || residuals[i] <= tol {
            continue;
        }
        let cluster: Vec<usize> = (0..n)
            .filter(|&j| !done[j] && (mult[j] - mult[i]).norm() <= 1e-6 * mult[i].norm().max(1e-3))
            .collect();
        let shifted = Mat::<c64>::from_fn(n, n, |r, c| c64::new(phi[(r, c)], 0.0) - if r == c { mult[i] } else { c64::new(0.0, 0.0) });
        let svd = shifted.svd().map_err(|e| Error::Linalg(format!("SVD failed: {e:?}")))?;
        let v = svd.V();
        for (k, &j) in cluster.iter().enumerate() {
            let src = n - 1 - k;
            for r in 0..n {
                vecs[(r, j)] = v[(r, src)];
            }
            done[j] = true;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn rotation_scaled() {
        let (r, w) = (0.9f64, 0.7f64);
        let phi = crate::linalg::from_row_major(2, 2, &[r * w.cos(), -r * w.sin(), r * w.sin(), r * w.cos()]);
        let f = Floquet::new(phi.as_ref(), 2.0).unwrap();
        assert!((f.exponents[0].re - r.ln() / 2.0).abs() < 1e-14);
        assert!((f.exponents[0].im.abs() - w / 2.0).abs() < 1e-14);
        assert!(f.multipliers[0].im > 0.0);
        assert!(f.is_stable());
    }

    #[test]
    fn repeated_multiplier_gets_true_eigenvectors() {
        // Φ = blockdiag(R, R) with the same rotation twice: each multiplier is double.
        let (c, s) = (0.8f64 * 0.3f64.cos(), 0.8f64 * 0.3f64.sin());
        let mut phi = Mat::<f64>::zeros(5, 5);
        for b in [0, 2] {
            phi[(b, b)] = c;
            phi[(b, b + 1)] = -s;
            phi[(b + 1, b)] = s;
            phi[(b + 1, b + 1)] = c;
        }
        phi[(4, 4)] = 0.1;
        let f = Floquet::new(phi.as_ref(), 1.0).unwrap();
        for k in 0..5 {
            assert!(eig_residual(phi.as_ref(), f.multipliers[k], &f.eigenvectors, k) < 1e-12, "mode {k}");
        }
        // the pair's two vectors span the eigenspace (are independent)
        let dot: c64 = (0..5).map(|r| f.eigenvectors[(r, 0)].conj() * f.eigenvectors[(r, 1)]).sum();
        assert!((f.multipliers[0] - f.multipliers[1]).norm() < 1e-12);
        assert!(dot.norm() < 1.0 - 1e-6);
    }
}
