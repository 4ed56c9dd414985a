//! # rotor_core
//!
//! The numerical core of rotortrim: trim and stabilization of nonlinear periodic-coefficient
//! systems x' = f(x, t, Θ) by a discrete auto-pilot (Peters & co., "The use of discrete observer
//! theory to trim and stabilize periodic coefficient dynamic systems").
//!
//! The data's path through the crate:
//! [`model`] (a [`ModelSpec`]: what the model is — sizes, period, names, units, angles, mode
//! groups, reference scales, stabilization defaults, targets — and x' = f, constraint
//! integrands G; the capabilities [`Tangent`] (exact Jacobian) and [`Batch`] (lockstep batches)
//! as separate traits; the built-in models in [`models`], each declaring its own spec) →
//! [`integrate`] (RK4 over one period: x(T), g; one stage kernel for a single case, a lockstep
//! batch and the tangent) → [`jacobian`] (finite differences of F(x0, Θ) = [x(T) − x0; g − d],
//! columns in parallel, or exact through the RK4 stages) →
//! [`discrete`] (the paper's Eq. (11): A, B) → [`riccati`] (DARE, LQR gain G, observer gain L) and
//! [`place`] (pole placement, for comparison) → [`floquet`] (multipliers of the periodic orbit).
//!
//! Linear algebra is faer's throughout (dense LU, eigen-decomposition with eigenvectors, and its
//! BLAS-3 matrix products, which matter for the thousand-state models); states are plain
//! `&[f64]` slices so that the RK4 step allocates nothing.
#![warn(missing_docs)]

pub mod cmodel;
pub mod discrete;
pub mod error;
pub mod dual;
pub mod floquet;
pub mod hold;
pub mod identify;
pub mod integrate;
pub mod jacobian;
pub mod linalg;
pub mod model;
pub mod models;
pub mod place;
pub mod riccati;
#[cfg(test)]
mod test_rng;

pub use error::{Error, ModelError, Result};
pub use model::{Batch, Model, ModelSpec, ParamSpec, Params, Tangent};
