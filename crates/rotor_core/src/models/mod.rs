//! The built-in models and their registry.

pub mod flap;
pub mod flap_lag_torsion;
pub mod ground_resonance;
pub mod inflow;
pub mod ring;

use crate::error::{Error, Result};
use crate::model::{Model, ParamSpec};

/// Builds a model from (name, value) pairs and a variant name.
pub type Builder = fn(&[(String, f64)], &str) -> Result<Box<dyn Model>>;

/// A built-in model's entry in the registry.
pub struct ModelInfo {
    /// Public name (`rotortrim trim NAME`).
    pub name: &'static str,
    /// One-line description.
    pub doc: &'static str,
    /// The parameter table.
    pub params: &'static [ParamSpec],
    /// Option sets the model offers (e.g. constraint sets); the first is the default.
    pub variants: &'static [&'static str],
    /// Build the model from (name, value) pairs and a variant ("" for the default).
    pub build: Builder,
}

/// All built-in models.
pub fn catalogue() -> Vec<&'static ModelInfo> {
    vec![&flap::INFO, &flap_lag_torsion::INFO, &ground_resonance::INFO, &ring::INFO]
}

/// Build the built-in model `name` with parameters `params` (unknown names are rejected).
pub fn builtin(name: &str, params: &[(String, f64)], variant: &str) -> Result<Box<dyn Model>> {
    let cat = catalogue();
    let info = cat.iter().find(|i| i.name == name).ok_or_else(|| Error::UnknownModel {
        name: name.to_string(),
        valid: cat.iter().map(|i| i.name.to_string()).collect(),
    })?;
    if !variant.is_empty() && !info.variants.contains(&variant) {
        return Err(Error::invalid(
            format!("variant of model '{name}'"),
            format!("'{variant}' is not one of: {}", info.variants.join(", ")),
        ));
    }
    (info.build)(params, variant)
}
