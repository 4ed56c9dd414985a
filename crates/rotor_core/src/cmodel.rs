//! Models whose equations live outside the crate: a [`ModelSpec`] (sizes, period, targets,
//! names, units, scales: defined in [`crate::model`], re-exported here) and, for native code,
//! C function pointers ([`CModel`]).
//!
//! A C model supplies f and G as functions with the C signature
//!
//! ```text
//! int32_t f(double t, const double *x, const double *theta, double *out);
//! ```
//!
//! that read `n_states` values at `x` and `n_controls` at `theta`, write `n_states` (for G:
//! `n_constraints`) values at `out` and return 0 on success. This is the signature of a numba
//! `@cfunc("int32(float64, CPointer(float64), CPointer(float64), CPointer(float64))")`, of a
//! function in a shared library, or of an `extern "C" fn` in Rust. The functions are called from
//! several threads at once (the Jacobian's columns in parallel) and must be reentrant.
//!
//! Every call is guarded: `x` and `theta` are copies (a function that writes to its inputs
//! cannot corrupt the integration), `out` is filled with NaN before the call (an entry the
//! function forgets to write is caught), a non-zero status and a non-finite entry of `out` are
//! [`CallbackFailure`]s, which the integrators report as [`crate::Error::Model`] with the time.

use crate::error::{Error, ModelError, Result};
use crate::model::Model;
pub use crate::model::{ModelSpec, DEFAULT_STEPS_PER_PERIOD};
use std::any::Any;
use std::cell::RefCell;

/// `int32_t (*)(double t, const double *x, const double *theta, double *out)`; 0 is success.
pub type CFn = unsafe extern "C" fn(t: f64, x: *const f64, theta: *const f64, out: *mut f64) -> i32;

/// What went wrong inside a user-supplied function (carried as the source of
/// [`crate::Error::Model`]).
#[derive(Debug, Clone, PartialEq)]
pub enum CallbackFailure {
    /// The function returned a non-zero status.
    Status {
        /// "rhs" or "constraints".
        function: &'static str,
        /// The status it returned.
        status: i32,
    },
    /// The function returned a NaN or an infinity (an entry a C function did not write reads
    /// as NaN).
    NonFinite {
        /// "rhs" or "constraints".
        function: &'static str,
        /// The offending entry.
        index: usize,
        /// The column (case) of a batched call.
        column: Option<usize>,
        /// The value found.
        value: f64,
    },
}

impl std::fmt::Display for CallbackFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CallbackFailure::Status { function, status } => {
                write!(f, "{function} returned status {status} (0 is success)")
            }
            CallbackFailure::NonFinite { function, index, column, value } => {
                let out = if *function == "rhs" { "dx/dt" } else { "G" };
                match column {
                    Some(j) => write!(f, "{function} returned the non-finite value {out}[{index}, {j}] = {value}"),
                    None => write!(f, "{function} returned the non-finite value {out}[{index}] = {value}"),
                }
            }
        }
    }
}

impl std::error::Error for CallbackFailure {}

impl CallbackFailure {
    /// The first non-finite entry of `out` (laid out as `k` columns of `rows`), if any.
    pub fn check_finite(function: &'static str, out: &[f64], rows: usize, k: usize) -> std::result::Result<(), Self> {
        match out.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(p) => Err(CallbackFailure::NonFinite {
                function,
                index: if k > 1 { p % rows.max(1) } else { p },
                column: (k > 1).then(|| p / rows.max(1)),
                value: out[p],
            }),
        }
    }
}

/// A model given by C function pointers; see the module documentation.
pub struct CModel {
    spec: ModelSpec,
    rhs: CFn,
    constraints: Option<CFn>,
    /// Whatever owns the functions' code (a compiled numba function, a loaded library): kept
    /// alive as long as the model.
    _owner: Option<Box<dyn Any + Send + Sync>>,
}

impl std::fmt::Debug for CModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CModel").field("spec", &self.spec).finish_non_exhaustive()
    }
}

thread_local! {
    /// Copies of x and Θ handed to the C function, reused between calls.
    static INPUTS: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

impl CModel {
    /// A model from its spec and functions; `constraints` is required when `n_constraints > 0`.
    ///
    /// # Safety
    /// For as long as the model lives, `rhs` and `constraints` must be callable from any thread,
    /// several at once; a call may read `n_states` values at `x` and `n_controls` at `theta`,
    /// and write `n_states` (`n_constraints`) values at `out`, and nothing else. `owner`, if
    /// given, is whatever must stay alive for the functions' code to remain valid.
    pub unsafe fn new(spec: ModelSpec, rhs: CFn, constraints: Option<CFn>, owner: Option<Box<dyn Any + Send + Sync>>) -> Result<Self> {
        let spec = spec.validated()?;
        match (spec.n_constraints, constraints.is_some()) {
            (0, true) => return Err(Error::invalid(format!("constraints of model '{}'", spec.name), "given, but n_constraints is 0")),
            (c, false) if c > 0 => {
                return Err(Error::invalid(format!("constraints of model '{}'", spec.name), format!("n_constraints is {c} but no constraint function was given")))
            }
            _ => {}
        }
        Ok(CModel { spec, rhs, constraints, _owner: owner })
    }

    fn call(&self, f: CFn, function: &'static str, t: f64, x: &[f64], theta: &[f64], out: &mut [f64]) -> std::result::Result<(), ModelError> {
        out.fill(f64::NAN);
        let status = INPUTS.with_borrow_mut(|buf| {
            buf.clear();
            buf.extend_from_slice(x);
            buf.extend_from_slice(theta);
            let (xs, ths) = buf.split_at(x.len());
            // SAFETY: the buffers have the lengths promised to the function in `CModel::new`.
            unsafe { f(t, xs.as_ptr(), ths.as_ptr(), out.as_mut_ptr()) }
        });
        if status != 0 {
            return Err(Box::new(CallbackFailure::Status { function, status }));
        }
        CallbackFailure::check_finite(function, out, out.len(), 1)?;
        Ok(())
    }
}

impl Model for CModel {
    fn spec(&self) -> &ModelSpec {
        &self.spec
    }
    fn rhs(&self, t: f64, x: &[f64], theta: &[f64], dx: &mut [f64]) -> std::result::Result<(), ModelError> {
        self.call(self.rhs, "rhs", t, x, theta, dx)
    }
    fn constraints(&self, t: f64, x: &[f64], theta: &[f64], g: &mut [f64]) -> std::result::Result<(), ModelError> {
        match self.constraints {
            Some(f) => self.call(f, "constraints", t, x, theta, g),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{period_map, MapOptions};
    use crate::jacobian::{jacobian, JacobianOptions};
    use crate::models::flap::Flap;

    /// The flap model's right-hand side at its default parameters, as a C function.
    unsafe extern "C" fn flap_rhs(psi: f64, x: *const f64, th: *const f64, out: *mut f64) -> i32 {
        static FLAP: std::sync::OnceLock<Flap> = std::sync::OnceLock::new();
        let f = FLAP.get_or_init(|| Flap::new(&[]).unwrap());
        let x = std::slice::from_raw_parts(x, 2);
        let th = std::slice::from_raw_parts(th, 3);
        let out = std::slice::from_raw_parts_mut(out, 2);
        f.rhs(psi, x, th, out).map(|_| 0).unwrap_or(1)
    }
    unsafe extern "C" fn flap_g(psi: f64, x: *const f64, _th: *const f64, out: *mut f64) -> i32 {
        let (s, c) = psi.sin_cos();
        let b = *x;
        *out = b;
        *out.add(1) = 2.0 * b * c;
        *out.add(2) = 2.0 * b * s;
        0
    }
    unsafe extern "C" fn fails_late(t: f64, _x: *const f64, _th: *const f64, out: *mut f64) -> i32 {
        *out = 0.0;
        if t > 1.0 {
            7
        } else {
            0
        }
    }
    unsafe extern "C" fn forgets(_t: f64, _x: *const f64, _th: *const f64, out: *mut f64) -> i32 {
        *out = 0.0; // leaves out[1] unwritten
        0
    }
    unsafe extern "C" fn scribbles(_t: f64, x: *const f64, _th: *const f64, out: *mut f64) -> i32 {
        let x = x as *mut f64; // a badly behaved function writing to its input
        *out = *x.add(1);
        *out.add(1) = -*x;
        *x = 1e3;
        0
    }

    fn flap_spec() -> ModelSpec {
        let f = Flap::new(&[]).unwrap();
        ModelSpec { targets: f.targets(), ..ModelSpec::new("flap-c", 2, 3, 3, 2.0 * std::f64::consts::PI) }
    }

    #[test]
    fn matches_the_builtin_model() {
        let c = unsafe { CModel::new(flap_spec(), flap_rhs, Some(flap_g), None) }.unwrap();
        let f = Flap::new(&[]).unwrap();
        let (x0, th) = ([0.01, -0.02], [0.1, 0.01, -0.02]);
        let jc = jacobian(&c, &x0, &th, &MapOptions::new(), &JacobianOptions::default()).unwrap();
        let jf = jacobian(&f, &x0, &th, &MapOptions::new(), &JacobianOptions::default()).unwrap();
        assert!((&jc.j - &jf.j).norm_max() < 1e-12);
    }

    #[test]
    fn failures_name_function_status_and_time() {
        let spec = ModelSpec::new("bad", 1, 0, 0, 2.0);
        let m = unsafe { CModel::new(spec, fails_late, None, None) }.unwrap();
        match period_map(&m, &[0.0], &[], &MapOptions::new()) {
            Err(Error::Model { model, t, source, .. }) => {
                assert_eq!(model, "bad");
                assert!(t > 1.0 && t < 1.1, "{t}");
                assert_eq!(source.downcast_ref::<CallbackFailure>(), Some(&CallbackFailure::Status { function: "rhs", status: 7 }));
            }
            other => panic!("{other:?}"),
        }
        let m = unsafe { CModel::new(ModelSpec::new("forgets", 2, 0, 0, 1.0), forgets, None, None) }.unwrap();
        let e = period_map(&m, &[0.0, 0.0], &[], &MapOptions::new()).unwrap_err();
        assert!(e.to_string().contains("rhs returned the non-finite value dx/dt[1] = NaN"), "{e}");
    }

    #[test]
    fn inputs_are_copies() {
        let m = unsafe { CModel::new(ModelSpec::new("scribbles", 2, 0, 0, 1.0), scribbles, None, None) }.unwrap();
        let s = period_map(&m, &[1.0, 0.0], &[], &MapOptions::new()).unwrap();
        // x'' = -x over one time unit: the writes to x were discarded.
        assert!((s.x[0] - 1f64.cos()).abs() < 1e-8 && (s.x[1] + 1f64.sin()).abs() < 1e-8, "{:?}", s.x);
    }

    #[test]
    fn spec_is_validated() {
        let bad = |s: ModelSpec| unsafe { CModel::new(s, forgets, None, None) }.unwrap_err().to_string();
        assert!(bad(ModelSpec::new("m", 2, 0, 0, 0.0)).contains("period of model 'm'"));
        assert!(bad(ModelSpec::new("m", 0, 0, 0, 1.0)).contains("n_states"));
        assert!(bad(ModelSpec { steps_per_period: 0, ..ModelSpec::new("m", 2, 0, 0, 1.0) }).contains("steps_per_period"));
        assert!(bad(ModelSpec::new("m", 2, 0, 1, 1.0)).contains("no constraint function"));
        let e = bad(ModelSpec { state_names: vec!["a".into()], ..ModelSpec::new("m", 2, 0, 0, 1.0) });
        assert!(e.contains("state_names") && e.contains("expected (2,) but found (1,)"), "{e}");
        let e = bad(ModelSpec { state_names: vec!["a".into(), "a".into()], ..ModelSpec::new("m", 2, 0, 0, 1.0) });
        assert!(e.contains("twice"), "{e}");
        let base = || ModelSpec::new("m", 2, 1, 0, 1.0);
        let e = bad(ModelSpec { state_units: vec!["rad".into()], ..base() });
        assert!(e.contains("state_units of model 'm'") && e.contains("expected (2,)"), "{e}");
        let e = bad(ModelSpec { control_angles: vec![true, false], ..base() });
        assert!(e.contains("control_angles of model 'm'") && e.contains("expected (1,)"), "{e}");
        let e = bad(ModelSpec { state_groups: vec!["a".into()], ..base() });
        assert!(e.contains("state_groups"), "{e}");
        let e = bad(ModelSpec { state_scales: Some(vec![1.0, 0.0]), ..base() });
        assert!(e.contains("state_scales[1] of model 'm'") && e.contains("positive"), "{e}");
        let e = bad(ModelSpec { control_scales: Some(vec![f64::NAN]), ..base() });
        assert!(e.contains("control_scales[0]"), "{e}");
        let e = bad(ModelSpec { output_scale_factor: Some(-1.0), ..base() });
        assert!(e.contains("output_scale_factor"), "{e}");
        let e = bad(ModelSpec { default_disturbance: vec![0.0, f64::INFINITY], ..base() });
        assert!(e.contains("default_disturbance[1]"), "{e}");
        let e = bad(ModelSpec { default_disturbance: vec![0.0], ..base() });
        assert!(e.contains("default_disturbance") && e.contains("expected (2,)"), "{e}");
        let e = bad(ModelSpec { default_periods: (0, 5), ..base() });
        assert!(e.contains("default_periods"), "{e}");
    }

    #[test]
    fn spec_defaults() {
        let s = ModelSpec { state_names: vec!["xi12_dot".into(), "7".into()], ..ModelSpec::new("m", 2, 1, 0, 1.0) }.validated().unwrap();
        assert_eq!(s.state_groups, ["xi", "7"]);
        assert_eq!((s.time_unit.as_str(), s.rate_unit.as_str()), ("", "1/time"));
        assert_eq!((s.state_units.len(), s.control_units.len(), s.constraint_units.len()), (2, 1, 0));
        assert_eq!((s.state_angles, s.control_angles), (vec![false; 2], vec![false]));
        assert_eq!((s.state_scales, s.control_scales, s.output_scale_factor), (None, None, None));
        assert_eq!((s.default_disturbance, s.default_periods), (vec![0.0; 2], (50, 50)));
    }
}
