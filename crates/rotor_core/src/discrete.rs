//! The discrete model of the paper's Eq. (11), from the partitioned Jacobian of the period map.
//!
//! With F(x0, Θ) = [x(τ) − x0; g − d] and J = ∂F/∂[x0; Θ] partitioned as
//! [[J_xx, J_xΘ], [J_Θx, J_ΘΘ]] (n states, c constraints, m controls), the errors in
//! periodicity and trim Z_n = [x_n − x_{n−1}; g_n − d] obey Z_{n+1} = A Z_n + B ΔΘ_n with
//!
//! ```text
//! A = [[J_xx + I, 0], [J_Θx, I]],   B = [[J_xΘ], [J_ΘΘ]].
//! ```
//!
//! The paper prints J_xx in the top-left block; its Eqs. (8)–(9) show it is J_xx + I, the
//! monodromy (Floquet transition) matrix Φ = ∂x(τ)/∂x0.

use crate::error::{Error, Result};
use faer::{Mat, MatRef};

/// (A, B) of Eq. (11) from the Jacobian `j` ((n + c) × (n + m)) of a model with `n` states.
pub fn discrete_model(j: MatRef<'_, f64>, n: usize) -> Result<(Mat<f64>, Mat<f64>)> {
    let (rows, cols) = (j.nrows(), j.ncols());
    if rows < n || cols < n {
        return Err(Error::Dimension {
            what: "Jacobian".into(),
            expected: format!("at least ({n}, {n})"),
            found: format!("({rows}, {cols})"),
        });
    }
    let (c, m) = (rows - n, cols - n);
    let nz = n + c;
    let a = Mat::from_fn(nz, nz, |i, k| {
        if k < n {
            j[(i, k)] + if i == k { 1.0 } else { 0.0 }
        } else if i >= n && i == k {
            1.0
        } else {
            0.0
        }
    });
    let b = Mat::from_fn(nz, m, |i, k| j[(i, n + k)]);
    Ok((a, b))
}

/// The monodromy matrix Φ = J_xx + I (the top-left block of A).
pub fn monodromy(j: MatRef<'_, f64>, n: usize) -> Mat<f64> {
    Mat::from_fn(n, n, |i, k| j[(i, k)] + if i == k { 1.0 } else { 0.0 })
}
