//! The crate's one error type.

use thiserror::Error;

/// An error raised by a model's own code (a user's right-hand side, a C callback).
///
/// The core never looks inside: it carries the error to the caller together with the
/// time and period at which it happened, so that a binding can hand the original
/// exception back to its user.
pub type ModelError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Everything that can go wrong in `rotor_core`.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Error {
    /// An array has the wrong shape.
    #[error("incompatible dimensions of {what}; expected {expected} but found {found}")]
    Dimension {
        /// What the array is (e.g. "Q matrix").
        what: String,
        /// The expected shape.
        expected: String,
        /// The shape found.
        found: String,
    },
    /// A value is not finite or out of its range.
    #[error("invalid value for {what}: {reason}")]
    InvalidValue {
        /// The offending quantity.
        what: String,
        /// Why it is rejected.
        reason: String,
    },
    /// A model parameter name that the model does not have.
    #[error("unknown parameter '{name}' for model '{model}'; valid parameters: {}", valid.join(", "))]
    UnknownParameter {
        /// The model.
        model: String,
        /// The unknown name.
        name: String,
        /// The names the model knows.
        valid: Vec<String>,
    },
    /// A model name that is not built in.
    #[error("unknown model '{name}'; built-in models: {}", valid.join(", "))]
    UnknownModel {
        /// The unknown name.
        name: String,
        /// The built-in model names.
        valid: Vec<String>,
    },
    /// The simulation produced a non-finite state or left its bound.
    #[error("simulation diverged in period {period} at t = {t:.6} into the sampling interval: {reason}")]
    Diverged {
        /// The caller's number of the sampling interval ([`crate::integrate::MapOptions::period`];
        /// 0 when it gave none).
        period: usize,
        /// Time at which it was detected.
        t: f64,
        /// What was seen.
        reason: String,
    },
    /// The model's own code failed.
    #[error("model '{model}' failed in period {period} at t = {t:.6} into the sampling interval: {source}")]
    Model {
        /// The model's name.
        model: String,
        /// The caller's number of the sampling interval (as for [`Error::Diverged`]).
        period: usize,
        /// Time of the failing call.
        t: f64,
        /// The model's error.
        #[source]
        source: ModelError,
    },
    /// The Riccati equation has no stabilizing solution or its iteration failed.
    #[error("Riccati: {0}")]
    Riccati(String),
    /// A linear-algebra kernel failed (singular matrix, eigen-solver did not converge).
    #[error("linear algebra: {0}")]
    Linalg(String),
    /// The computation was cancelled by its caller (e.g. Ctrl-C).
    #[error("interrupted")]
    Interrupted,
}

/// `Result` with the crate's [`Error`](enum@Error).
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// A [`Error::Dimension`] for a matrix.
    pub fn shape(what: &str, expected: (usize, usize), found: (usize, usize)) -> Self {
        Error::Dimension {
            what: what.to_string(),
            expected: format!("({}, {})", expected.0, expected.1),
            found: format!("({}, {})", found.0, found.1),
        }
    }
    /// A [`Error::Dimension`] for a vector.
    pub fn length(what: &str, expected: usize, found: usize) -> Self {
        Error::Dimension {
            what: what.to_string(),
            expected: format!("({expected},)"),
            found: format!("({found},)"),
        }
    }
    /// A [`Error::InvalidValue`].
    pub fn invalid(what: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidValue { what: what.into(), reason: reason.into() }
    }
}
