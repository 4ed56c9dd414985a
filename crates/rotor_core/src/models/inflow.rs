//! Uniform inflow from momentum theory.

use crate::error::{Error, Result};

/// Inflow ratio λ = λ_i + μ tan α_s with λ_i = C_T / (2√(μ² + λ²)), solved by fixed-point
/// iteration (Glauert's momentum theory, uniform inflow).
///
/// `alpha_s` is the shaft angle in radians (positive tilting the disk so the free stream flows
/// up through it, which adds μ tan α_s to λ). The iteration starts from the hover value
/// √(C_T/2) and is damped by one half, which converges for every μ ≥ 0 and C_T > 0.
pub fn momentum_inflow(ct: f64, mu: f64, alpha_s: f64) -> Result<f64> {
    if ct <= 0.0 || !ct.is_finite() {
        return Err(Error::invalid("CT", format!("{ct} must be positive to derive the inflow")));
    }
    let lam_fs = mu * alpha_s.tan();
    let mut lam = (ct / 2.0).sqrt() + lam_fs;
    for _ in 0..500 {
        let new = lam_fs + ct / (2.0 * (mu * mu + lam * lam).sqrt());
        let next = 0.5 * (lam + new);
        if (next - lam).abs() < 1e-15 {
            return Ok(next);
        }
        lam = next;
    }
    Err(Error::invalid("inflow", format!("momentum theory did not converge for CT={ct}, mu={mu}, alpha_s={alpha_s}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn hover_and_forward_flight() {
        let l = momentum_inflow(0.003, 0.0, 0.0).unwrap();
        assert!((l - (0.0015f64).sqrt()).abs() < 1e-12);
        let (ct, mu) = (0.003, 0.3);
        let l = momentum_inflow(ct, mu, 0.0).unwrap();
        assert!((l - ct / (2.0 * (mu * mu + l * l).sqrt())).abs() < 1e-13);
    }
}
