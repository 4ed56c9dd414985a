//! The built-in models and their registry.
//!
//! Each model is one file that declares everything about itself: its parameter table and
//! [`ModelInfo`] (the registry entry), and, built from the parameters, its [`crate::ModelSpec`]
//! (names, units, angles, mode groups, reference scales, stabilization defaults, targets).

pub mod flap;
pub mod flap_lag_torsion;
pub mod ground_resonance;
pub mod inflow;
pub mod ring;

use crate::error::{Error, Result};
use crate::model::{Model, ParamSpec};

/// Builds a model from (name, value) pairs and a constraint set's name (`""`: the default).
pub type Builder = fn(&[(String, f64)], &str) -> Result<Box<dyn Model>>;

/// A built-in model's entry in the registry.
pub struct ModelInfo {
    /// Public name (`rotortrim trim NAME`).
    pub name: &'static str,
    /// One-line description.
    pub doc: &'static str,
    /// The parameter table.
    pub params: &'static [ParamSpec],
    /// The constraint sets the model offers; the first is the default (empty: no choice).
    pub constraint_sets: &'static [&'static str],
    /// Build the model from (name, value) pairs and a constraint set ("" for the default).
    pub build: Builder,
}

/// All built-in models.
pub fn catalogue() -> Vec<&'static ModelInfo> {
    vec![&flap::INFO, &flap_lag_torsion::INFO, &ground_resonance::INFO, &ring::INFO]
}

/// Build the built-in model `name` with parameters `params` (unknown names are rejected) and the
/// constraint set `constraints` (`""`: the model's default; a name the model does not offer is
/// rejected).
pub fn builtin(name: &str, params: &[(String, f64)], constraints: &str) -> Result<Box<dyn Model>> {
    let cat = catalogue();
    let info = cat.iter().find(|i| i.name == name).ok_or_else(|| Error::UnknownModel {
        name: name.to_string(),
        valid: cat.iter().map(|i| i.name.to_string()).collect(),
    })?;
    if !constraints.is_empty() && !info.constraint_sets.contains(&constraints) {
        let offered = if info.constraint_sets.is_empty() { "(none: the model has no choice of constraints)".to_string() } else { info.constraint_sets.join(", ") };
        return Err(Error::invalid(format!("constraints of model '{name}'"), format!("'{constraints}' is not one of: {offered}")));
    }
    (info.build)(params, constraints)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::stem;

    /// The metadata of every built-in model (with each of its constraint sets): the spec is
    /// valid, and its mode groups and angles are those the Python layer derived from the names
    /// before the models declared them (groups: the stem through the table below; angles: the
    /// coning, tilts, collective and cyclic pitch, body pitch and roll).
    #[test]
    fn every_builtin_declares_consistent_metadata() {
        let labels = [("beta", "flap"), ("zeta", "lag"), ("theta", "pitch"), ("xi", "lag")];
        let angles = ["beta0", "beta1c", "beta1s", "theta0", "theta_s", "theta_c", "pitch", "roll"];
        for info in catalogue() {
            let sets: Vec<&str> = if info.constraint_sets.is_empty() { vec![""] } else { info.constraint_sets.to_vec() };
            for set in sets {
                let m = builtin(info.name, &[], set).unwrap();
                let s = m.spec();
                assert_eq!(s.clone().validated().unwrap(), *s, "{}", info.name);
                assert_eq!(s.constraints, set);
                assert_eq!(s.name, info.name);
                for (name, group) in s.state_names.iter().zip(&s.state_groups) {
                    let st = stem(name);
                    let want = labels.iter().find(|(k, _)| *k == st).map_or(st, |(_, v)| v);
                    assert_eq!(group, want, "{}: {name}", info.name);
                }
                for (names, flags) in [(&s.state_names, &s.state_angles), (&s.control_names, &s.control_angles), (&s.constraint_names, &s.constraint_angles)] {
                    for (name, a) in names.iter().zip(flags) {
                        assert_eq!(*a, angles.contains(&name.as_str()), "{}: {name}", info.name);
                    }
                }
                // every angle is in radians
                for (units, flags) in [(&s.state_units, &s.state_angles), (&s.control_units, &s.control_angles), (&s.constraint_units, &s.constraint_angles)] {
                    for (u, a) in units.iter().zip(flags) {
                        assert!(!*a || u == "rad", "{}: an angle in {u}", info.name);
                    }
                }
                let per_rev = s.time_unit == "rad";
                assert_eq!(s.rate_unit, if per_rev { "per rev" } else { "1/s" }, "{}", info.name);
                assert!(!per_rev || (s.period - 2.0 * std::f64::consts::PI).abs() < 1e-15, "{}: one revolution is 2π of azimuth", info.name);
            }
        }
        let e = builtin("ring", &[], "coning").err().expect("ring offers no constraint sets").to_string();
        assert!(e.contains("constraints of model 'ring'"), "{e}");
    }
}
