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
        let eigenvectors = Mat::<c64>::from_fn(n, n, |r, c| {
            let col = order[c];
            let norm: f64 = (0..n).map(|k| u[(k, col)].norm_sqr()).sum::<f64>().sqrt();
            u[(r, col)] * c64::new(1.0 / norm.max(1e-300), 0.0)
        });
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
}
