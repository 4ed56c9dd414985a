//! The model interface x' = f(x, t, Θ) with constraint integrands G(x, t, Θ), and parameter tables.

use crate::error::{Error, ModelError, Result};

/// A periodic-coefficient system with trim settings and trim constraints.
///
/// The system is x' = f(x, t, Θ), periodic in t with period [`Model::period`]; the trim
/// constraints are the time averages g_k = (1/τ)∫ G_k(x, t, Θ) dt over one sampling interval
/// τ, to be brought to the targets d_k. A model with no constraints (`n_constraints() == 0`) is
/// a stabilization problem: its controls are inputs held constant over each sampling interval.
///
/// Built-in models evaluate without allocating. Implementations must be `Send + Sync`: the
/// finite-difference Jacobian evaluates the model from several threads at once.
pub trait Model: Send + Sync {
    /// Short name, e.g. `"flap"`.
    fn name(&self) -> &str;
    /// Number of states n.
    fn n_states(&self) -> usize;
    /// Number of controls (trim settings or stabilizing inputs) m.
    fn n_controls(&self) -> usize;
    /// Number of trim constraints (0 for stabilization problems).
    fn n_constraints(&self) -> usize;
    /// Fundamental period T of the coefficients (one revolution), in the model's time unit.
    fn period(&self) -> f64;
    /// Default number of RK4 steps per period T.
    fn default_steps_per_period(&self) -> usize;
    /// Largest q such that the system may be sampled q times per period (blade passages).
    ///
    /// Sampling at τ = T/q requires that the dynamics over [τ, 2τ] equal those over [0, τ]
    /// after [`Model::relabel_passage`]. The default, 1, allows once-per-period sampling only.
    fn passages_per_period(&self) -> usize {
        1
    }
    /// Map a state at t = τ = T/q onto the equivalent state at t = 0 (e.g. a cyclic shift of
    /// the blades' coordinates). Called only when sampling per blade passage. Default: identity.
    fn relabel_passage(&self, _x: &mut [f64]) {}
    /// Right-hand side: writes f(x, t, Θ) into `dx`.
    fn rhs(&self, t: f64, x: &[f64], theta: &[f64], dx: &mut [f64]) -> std::result::Result<(), ModelError>;
    /// Constraint integrands: writes G(x, t, Θ) into `g` (length `n_constraints()`).
    fn constraints(&self, _t: f64, _x: &[f64], _theta: &[f64], _g: &mut [f64]) -> std::result::Result<(), ModelError> {
        Ok(())
    }
    /// [`Model::rhs`] and [`Model::constraints`] at the same point in one call (`g` empty when
    /// there are no constraints), which the RK4 stages use; a model may fuse them to share work
    /// (e.g. sin ψ and cos ψ). The default calls the two.
    fn rhs_and_constraints(&self, t: f64, x: &[f64], theta: &[f64], dx: &mut [f64], g: &mut [f64]) -> std::result::Result<(), ModelError> {
        self.rhs(t, x, theta, dx)?;
        if !g.is_empty() {
            self.constraints(t, x, theta, g)?;
        }
        Ok(())
    }
    /// The desired constraint values d.
    fn targets(&self) -> Vec<f64> {
        vec![0.0; self.n_constraints()]
    }
    /// Evaluate k states at once: `x` holds k columns of length n one after another (column-major
    /// n × k), `theta` k columns of length m, `dx` likewise. Models that gain from batching (e.g. a
    /// vectorized Python function) override this and [`Model::prefers_batch`].
    fn rhs_batch(&self, t: f64, x: &[f64], theta: &[f64], k: usize, dx: &mut [f64]) -> std::result::Result<(), ModelError> {
        let (n, m) = (self.n_states(), self.n_controls());
        for j in 0..k {
            self.rhs(t, &x[j * n..(j + 1) * n], &theta[j * m..(j + 1) * m], &mut dx[j * n..(j + 1) * n])?;
        }
        Ok(())
    }
    /// Batched constraint integrands, laid out like [`Model::rhs_batch`].
    fn constraints_batch(&self, t: f64, x: &[f64], theta: &[f64], k: usize, g: &mut [f64]) -> std::result::Result<(), ModelError> {
        let (n, m, c) = (self.n_states(), self.n_controls(), self.n_constraints());
        for j in 0..k {
            self.constraints(t, &x[j * n..(j + 1) * n], &theta[j * m..(j + 1) * m], &mut g[j * c..(j + 1) * c])?;
        }
        Ok(())
    }
    /// Whether integrating many initial conditions in lockstep through [`Model::rhs_batch`] is
    /// faster than integrating them one by one in parallel.
    fn prefers_batch(&self) -> bool {
        false
    }
    /// Whether [`Model::rhs_tangent`] and [`Model::constraints_tangent`] are implemented, so that
    /// the exact Jacobian of the period map (the RK4 scheme's discrete variational equations) is
    /// available. Default `false`: the Jacobian is then computed by finite differences.
    fn has_tangent(&self) -> bool {
        false
    }
    /// f(t, x, Θ) and its directional derivatives. `xt` holds k tangent directions of x (n × k,
    /// column-major), `tht` the matching directions of Θ (m × k); writes f into `dx` (n) and
    /// ∂f/∂x·xt + ∂f/∂Θ·tht into `dxt` (n × k). Only called when [`Model::has_tangent`].
    #[allow(clippy::too_many_arguments)]
    fn rhs_tangent(
        &self,
        _t: f64,
        _x: &[f64],
        _theta: &[f64],
        _k: usize,
        _xt: &[f64],
        _tht: &[f64],
        _dx: &mut [f64],
        _dxt: &mut [f64],
    ) -> std::result::Result<(), ModelError> {
        Err(format!("model '{}' has no exact (tangent) right-hand side", self.name()).into())
    }
    /// G(t, x, Θ) and its directional derivatives, laid out like [`Model::rhs_tangent`]: writes
    /// G into `g` (c) and ∂G/∂x·xt + ∂G/∂Θ·tht into `gt` (c × k).
    #[allow(clippy::too_many_arguments)]
    fn constraints_tangent(
        &self,
        _t: f64,
        _x: &[f64],
        _theta: &[f64],
        _k: usize,
        _xt: &[f64],
        _tht: &[f64],
        _g: &mut [f64],
        _gt: &mut [f64],
    ) -> std::result::Result<(), ModelError> {
        if self.n_constraints() == 0 {
            return Ok(());
        }
        Err(format!("model '{}' has no exact (tangent) constraint integrands", self.name()).into())
    }
    /// Names of the states (for results and plots).
    fn state_names(&self) -> Vec<String> {
        (0..self.n_states()).map(|i| format!("x{i}")).collect()
    }
    /// Names of the controls.
    fn control_names(&self) -> Vec<String> {
        (0..self.n_controls()).map(|i| format!("u{i}")).collect()
    }
    /// Names of the constraints.
    fn constraint_names(&self) -> Vec<String> {
        (0..self.n_constraints()).map(|i| format!("g{i}")).collect()
    }
    /// Divergence bound: a state whose magnitude exceeds it stops the run.
    fn state_bound(&self) -> f64 {
        1e6
    }
    /// The values of the model's parameters, as (name, value), after defaults and derived values.
    fn parameters(&self) -> Vec<(String, f64)> {
        Vec::new()
    }
}

/// One entry of a built-in model's parameter table.
#[derive(Debug, Clone)]
pub struct ParamSpec {
    /// Public name (CLI `--set name=value`, Python keyword).
    pub name: &'static str,
    /// Default value; `None` when derived from the other parameters.
    pub default: Option<f64>,
    /// Smallest allowed value (inclusive).
    pub min: f64,
    /// Largest allowed value (inclusive).
    pub max: f64,
    /// One-line meaning, with units.
    pub doc: &'static str,
}

impl ParamSpec {
    /// A parameter with a fixed default and a range.
    pub const fn new(name: &'static str, default: f64, min: f64, max: f64, doc: &'static str) -> Self {
        ParamSpec { name, default: Some(default), min, max, doc }
    }
    /// A parameter whose default is derived from the others.
    pub const fn derived(name: &'static str, min: f64, max: f64, doc: &'static str) -> Self {
        ParamSpec { name, default: None, min, max, doc }
    }
}

/// Parameter values of a built-in model after validation: each is either set or left to derive.
#[derive(Debug, Clone)]
pub struct Params {
    specs: &'static [ParamSpec],
    values: Vec<Option<f64>>,
}

impl Params {
    /// Validate `given` against `specs`: unknown names, non-finite values and values out of range
    /// are errors naming the parameter.
    pub fn new(model: &str, specs: &'static [ParamSpec], given: &[(String, f64)]) -> Result<Self> {
        let mut values: Vec<Option<f64>> = specs.iter().map(|s| s.default).collect();
        for (name, v) in given {
            let Some(i) = specs.iter().position(|s| s.name == name) else {
                return Err(Error::UnknownParameter {
                    model: model.to_string(),
                    name: name.clone(),
                    valid: specs.iter().map(|s| s.name.to_string()).collect(),
                });
            };
            let s = &specs[i];
            if !v.is_finite() {
                return Err(Error::invalid(format!("parameter '{name}' of model '{model}'"), format!("{v} is not finite")));
            }
            if *v < s.min || *v > s.max {
                return Err(Error::invalid(
                    format!("parameter '{name}' of model '{model}'"),
                    format!("{v} is outside its physical range [{}, {}] ({})", s.min, s.max, s.doc),
                ));
            }
            values[i] = Some(*v);
        }
        Ok(Params { specs, values })
    }
    /// The value of `name`, or `None` if it is derived and was not given.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.specs.iter().position(|s| s.name == name).and_then(|i| self.values[i])
    }
    /// The value of `name`, which must have a default.
    pub fn value(&self, name: &str) -> f64 {
        self.get(name).unwrap_or_else(|| panic!("parameter table: '{name}' has no value"))
    }
}
