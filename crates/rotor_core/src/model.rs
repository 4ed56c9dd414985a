//! The model interface x' = f(x, t, Θ) with constraint integrands G(x, t, Θ), and parameter tables.

use crate::error::{Error, ModelError, Result};

/// What a model is, apart from its equations: sizes, period, names, units, which quantities
/// are angles, mode groups, reference scales for the Riccati weights, the defaults of a
/// stabilization run and the constraint targets.
///
/// Every model holds one (built-in models build theirs from their parameters; a user's model
/// gets its own from the binding's keyword arguments) and hands it out through [`Model::spec`].
/// [`ModelSpec::new`] gives the defaults of a model defined outside the crate; fill in what is
/// known and call [`ModelSpec::validated`], which checks every field and fills in the empty ones.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSpec {
    /// Short name, used in messages (e.g. `"flap"`).
    pub name: String,
    /// Number of states n (≥ 1).
    pub n_states: usize,
    /// Number of controls (trim settings or stabilizing inputs) m.
    pub n_controls: usize,
    /// Number of trim constraints c (0 for a stabilization problem).
    pub n_constraints: usize,
    /// The fundamental period T of the coefficients (one revolution), in [`ModelSpec::time_unit`]
    /// (finite, > 0).
    pub period: f64,
    /// Default RK4 steps per period (≥ 1).
    pub steps_per_period: usize,
    /// The constraint targets d (length c; empty means zeros).
    pub targets: Vec<f64>,
    /// State names (empty means x0, x1, …).
    pub state_names: Vec<String>,
    /// Control names (empty means u0, u1, …).
    pub control_names: Vec<String>,
    /// Constraint names (empty means g0, g1, …).
    pub constraint_names: Vec<String>,
    /// Divergence bound on |x_i| (finite, > 0): a state beyond it stops the run.
    pub state_bound: f64,
    /// The chosen constraint set (`""` when the model offers no choice).
    pub constraints: String,
    /// Unit of the time t and of the period: `"s"`, `"rad"` (azimuth ψ = Ωt), or `""` (unknown).
    pub time_unit: String,
    /// Unit of the Floquet exponents ln Λ / τ: `"1/s"`, `"per rev"`, …; `"1/time"` when unknown.
    pub rate_unit: String,
    /// Unit of each state (e.g. `"rad"`, `"rad/s"`; empty means `""` for all).
    pub state_units: Vec<String>,
    /// Unit of each control (e.g. `"rad"`, `"N·m"`; empty means `""` for all).
    pub control_units: Vec<String>,
    /// Unit of each constraint (empty means `""` for all).
    pub constraint_units: Vec<String>,
    /// Which states are angles, printed in degrees (empty means none).
    pub state_angles: Vec<bool>,
    /// Which controls are angles (empty means none).
    pub control_angles: Vec<bool>,
    /// Which constraints are angles (empty means none).
    pub constraint_angles: Vec<bool>,
    /// The mode label of each state, for the Floquet report (empty means [`stem`] of each name).
    pub state_groups: Vec<String>,
    /// Reference magnitude of each state for the Riccati weights, Q = diag(1/s_x²) (finite,
    /// > 0); `None`: unscaled (unit weights).
    pub state_scales: Option<Vec<f64>>,
    /// Reference magnitude of each control, R = diag(1/s_u²); `None`: unscaled.
    pub control_scales: Option<Vec<f64>>,
    /// The observer's measurement reference as a fraction of the reference of the measured
    /// combination, s_y = factor·√(Σ_j C_ij² s_x,j²) (finite, > 0); `None`: the plain reference.
    pub output_scale_factor: Option<f64>,
    /// The initial state of a stabilization run when its caller gives none (empty means zeros).
    pub default_disturbance: Vec<f64>,
    /// Periods of a stabilization run, (controlled, free); each ≥ 1.
    pub default_periods: (usize, usize),
    /// The values of the model's parameters after defaults and derivations, as (name, value).
    pub parameters: Vec<(String, f64)>,
}

/// Default RK4 steps per period of a model defined outside the crate (that of `flap`).
pub const DEFAULT_STEPS_PER_PERIOD: usize = 128;

/// Periods of a stabilization run (controlled, free) of a model that sets none.
pub const DEFAULT_PERIODS: (usize, usize) = (50, 50);

/// The mode-group stem of a state name: the name without a trailing `_dot` and then without
/// trailing digits (`"xi3_dot"` → `"xi"`, `"q12"` → `"q"`); a name of digits only keeps them.
pub fn stem(name: &str) -> &str {
    let base = name.strip_suffix("_dot").unwrap_or(name);
    let s = base.trim_end_matches(|c: char| c.is_ascii_digit());
    if s.is_empty() {
        base
    } else {
        s
    }
}

/// Owned strings from string slices (for building a spec's name and unit lists).
pub fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

impl ModelSpec {
    /// A spec with default steps, zero targets, default names, a bound of 1e6, no units
    /// (`rate_unit` `"1/time"`), no angles, stem groups, no scales, a zero default disturbance
    /// and [`DEFAULT_PERIODS`].
    pub fn new(name: impl Into<String>, n_states: usize, n_controls: usize, n_constraints: usize, period: f64) -> Self {
        ModelSpec {
            name: name.into(),
            n_states,
            n_controls,
            n_constraints,
            period,
            steps_per_period: DEFAULT_STEPS_PER_PERIOD,
            targets: Vec::new(),
            state_names: Vec::new(),
            control_names: Vec::new(),
            constraint_names: Vec::new(),
            state_bound: 1e6,
            constraints: String::new(),
            time_unit: String::new(),
            rate_unit: "1/time".into(),
            state_units: Vec::new(),
            control_units: Vec::new(),
            constraint_units: Vec::new(),
            state_angles: Vec::new(),
            control_angles: Vec::new(),
            constraint_angles: Vec::new(),
            state_groups: Vec::new(),
            state_scales: None,
            control_scales: None,
            output_scale_factor: None,
            default_disturbance: Vec::new(),
            default_periods: DEFAULT_PERIODS,
            parameters: Vec::new(),
        }
    }

    /// Check every field and fill in the empty ones (zero targets, numbered names, empty units,
    /// no angles, stem groups, a zero disturbance). Wrong lengths are [`Error::Dimension`],
    /// non-finite or non-positive values [`Error::InvalidValue`], each naming the field.
    pub fn validated(mut self) -> Result<Self> {
        let model = self.name.clone();
        let what = |f: &str| format!("{f} of model '{model}'");
        let (n, m, c) = (self.n_states, self.n_controls, self.n_constraints);
        if n == 0 {
            return Err(Error::invalid(what("n_states"), "must be at least 1"));
        }
        if !(self.period.is_finite() && self.period > 0.0) {
            return Err(Error::invalid(what("period"), format!("{} must be finite and positive", self.period)));
        }
        if self.steps_per_period == 0 {
            return Err(Error::invalid(what("steps_per_period"), "must be at least 1"));
        }
        if !(self.state_bound.is_finite() && self.state_bound > 0.0) {
            return Err(Error::invalid(what("state_bound"), format!("{} must be finite and positive", self.state_bound)));
        }
        if self.targets.is_empty() {
            self.targets = vec![0.0; c];
        }
        finite(&self.targets, c, "targets", &what, false)?;
        let fill = |names: &mut Vec<String>, len: usize, stem: &str, field: &str| -> Result<()> {
            if names.is_empty() {
                *names = (0..len).map(|i| format!("{stem}{i}")).collect();
            }
            if names.len() != len {
                return Err(Error::length(&what(field), len, names.len()));
            }
            let mut seen = std::collections::HashSet::with_capacity(len);
            for a in names.iter() {
                if !seen.insert(a.as_str()) {
                    return Err(Error::invalid(what(field), format!("the name '{a}' appears twice")));
                }
            }
            Ok(())
        };
        fill(&mut self.state_names, n, "x", "state_names")?;
        fill(&mut self.control_names, m, "u", "control_names")?;
        fill(&mut self.constraint_names, c, "g", "constraint_names")?;
        for (v, len, field) in [(&mut self.state_units, n, "state_units"), (&mut self.control_units, m, "control_units"), (&mut self.constraint_units, c, "constraint_units")] {
            if v.is_empty() {
                *v = vec![String::new(); len];
            }
            if v.len() != len {
                return Err(Error::length(&what(field), len, v.len()));
            }
        }
        for (v, len, field) in [(&mut self.state_angles, n, "state_angles"), (&mut self.control_angles, m, "control_angles"), (&mut self.constraint_angles, c, "constraint_angles")] {
            if v.is_empty() {
                *v = vec![false; len];
            }
            if v.len() != len {
                return Err(Error::length(&what(field), len, v.len()));
            }
        }
        if self.state_groups.is_empty() {
            self.state_groups = self.state_names.iter().map(|s| stem(s).to_string()).collect();
        }
        if self.state_groups.len() != n {
            return Err(Error::length(&what("state_groups"), n, self.state_groups.len()));
        }
        if let Some(s) = &self.state_scales {
            finite(s, n, "state_scales", &what, true)?;
        }
        if let Some(s) = &self.control_scales {
            finite(s, m, "control_scales", &what, true)?;
        }
        if let Some(f) = self.output_scale_factor {
            if !(f.is_finite() && f > 0.0) {
                return Err(Error::invalid(what("output_scale_factor"), format!("{f} must be finite and positive")));
            }
        }
        if self.default_disturbance.is_empty() {
            self.default_disturbance = vec![0.0; n];
        }
        finite(&self.default_disturbance, n, "default_disturbance", &what, false)?;
        if self.default_periods.0 == 0 || self.default_periods.1 == 0 {
            let (a, b) = self.default_periods;
            return Err(Error::invalid(what("default_periods"), format!("({a}, {b}): each must be at least 1")));
        }
        Ok(self)
    }
}

/// `v` has length `len` and finite (and, if `positive`, positive) entries.
fn finite(v: &[f64], len: usize, field: &str, what: &dyn Fn(&str) -> String, positive: bool) -> Result<()> {
    if v.len() != len {
        return Err(Error::length(&what(field), len, v.len()));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite() || (positive && *x <= 0.0)) {
        let need = if positive { "finite and positive" } else { "finite" };
        return Err(Error::invalid(what(&format!("{field}[{i}]")), format!("{} must be {need}", v[i])));
    }
    Ok(())
}

/// A periodic-coefficient system with trim settings and trim constraints.
///
/// The system is x' = f(x, t, Θ), periodic in t with period T (`spec().period`); the trim
/// constraints are the time averages g_k = (1/τ)∫ G_k(x, t, Θ) dt over one sampling interval
/// τ, to be brought to the targets d_k. A model with no constraints (`n_constraints() == 0`) is
/// a stabilization problem: its controls are inputs held constant over each sampling interval.
///
/// A model implements [`Model::spec`] (what it is) and [`Model::rhs`] (and, with constraints,
/// [`Model::constraints`]); the accessors `name()`, `n_states()`, … read the spec and are not
/// meant to be overridden. Capabilities are separate traits, reached through
/// [`Model::tangent`] (the exact Jacobian) and [`Model::batch`] (lockstep batches).
///
/// Built-in models evaluate without allocating. Implementations must be `Send + Sync`: the
/// finite-difference Jacobian evaluates the model from several threads at once.
pub trait Model: Send + Sync {
    /// The model's metadata (validated: see [`ModelSpec::validated`]).
    fn spec(&self) -> &ModelSpec;
    /// Short name, e.g. `"flap"`.
    fn name(&self) -> &str {
        &self.spec().name
    }
    /// Number of states n.
    fn n_states(&self) -> usize {
        self.spec().n_states
    }
    /// Number of controls (trim settings or stabilizing inputs) m.
    fn n_controls(&self) -> usize {
        self.spec().n_controls
    }
    /// Number of trim constraints (0 for stabilization problems).
    fn n_constraints(&self) -> usize {
        self.spec().n_constraints
    }
    /// Fundamental period T of the coefficients (one revolution), in the model's time unit.
    fn period(&self) -> f64 {
        self.spec().period
    }
    /// Default number of RK4 steps per period T.
    fn default_steps_per_period(&self) -> usize {
        self.spec().steps_per_period
    }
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
        self.spec().targets.clone()
    }
    /// The exact tangent (directional derivatives) of f and G, if the model provides it: the
    /// exact Jacobian of the period map is then available. Default `None`: finite differences.
    /// A model implementing [`Tangent`] returns `Some(self)`.
    fn tangent(&self) -> Option<&dyn Tangent> {
        None
    }
    /// Batched evaluation of many cases at once, if the model gains from it (e.g. a vectorized
    /// Python function): the Jacobian's columns are then integrated in lockstep through it
    /// instead of one by one in parallel. Default `None`. A model implementing [`Batch`]
    /// returns `Some(self)`.
    fn batch(&self) -> Option<&dyn Batch> {
        None
    }
    /// Names of the states (for results and plots).
    fn state_names(&self) -> Vec<String> {
        self.spec().state_names.clone()
    }
    /// Names of the controls.
    fn control_names(&self) -> Vec<String> {
        self.spec().control_names.clone()
    }
    /// Names of the constraints.
    fn constraint_names(&self) -> Vec<String> {
        self.spec().constraint_names.clone()
    }
    /// Divergence bound: a state whose magnitude exceeds it stops the run.
    fn state_bound(&self) -> f64 {
        self.spec().state_bound
    }
    /// The values of the model's parameters, as (name, value), after defaults and derived values.
    fn parameters(&self) -> Vec<(String, f64)> {
        self.spec().parameters.clone()
    }
}

/// The exact tangent of a model's f and G: the capability behind `Difference::Exact`, the
/// discrete variational equations of the RK4 scheme (see [`crate::integrate::period_map_tangent`]).
///
/// Directions come in k columns: `xt` holds k tangent directions of x (n × k, column-major),
/// `tht` the matching directions of Θ (m × k).
pub trait Tangent: Send + Sync {
    /// f(t, x, Θ) and its directional derivatives: writes f into `dx` (n) and
    /// ∂f/∂x·xt + ∂f/∂Θ·tht into `dxt` (n × k).
    #[allow(clippy::too_many_arguments)]
    fn rhs_tangent(&self, t: f64, x: &[f64], theta: &[f64], k: usize, xt: &[f64], tht: &[f64], dx: &mut [f64], dxt: &mut [f64]) -> std::result::Result<(), ModelError>;
    /// G(t, x, Θ) and its directional derivatives, laid out like [`Tangent::rhs_tangent`]:
    /// writes G into `g` (c) and ∂G/∂x·xt + ∂G/∂Θ·tht into `gt` (c × k). Called only when the
    /// model has constraints.
    #[allow(clippy::too_many_arguments)]
    fn constraints_tangent(&self, t: f64, x: &[f64], theta: &[f64], k: usize, xt: &[f64], tht: &[f64], g: &mut [f64], gt: &mut [f64]) -> std::result::Result<(), ModelError>;
}

/// Batched evaluation: k cases at once. `x` holds k columns of length n one after another
/// (column-major n × k), `theta` k columns of length m, the outputs likewise.
pub trait Batch: Send + Sync {
    /// f at k cases into `dx` (n × k).
    fn rhs_batch(&self, t: f64, x: &[f64], theta: &[f64], k: usize, dx: &mut [f64]) -> std::result::Result<(), ModelError>;
    /// G at k cases into `g` (c × k). Called only when the model has constraints.
    fn constraints_batch(&self, t: f64, x: &[f64], theta: &[f64], k: usize, g: &mut [f64]) -> std::result::Result<(), ModelError>;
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
