//! A user's model in Python (`Model.from_python`) or numba (`Model.from_numba`).
//!
//! A Python model holds the user's callables and calls them with the GIL (`Python::attach`);
//! its columns integrate in lockstep (`prefers_batch`), since threads would only queue for the
//! GIL: one call per RK4 stage for all columns when `vectorized`, else one per column. A raised
//! exception travels through the core as a [`PyCallbackError`] and is re-raised as itself; a
//! wrong-shaped return is a `DimensionError`, a non-finite one a `CallbackFailure` (→
//! `SimulationDiverged`). A numba model is `rotor_core::cmodel::CModel` on the cfunc's address,
//! called without the GIL, in parallel.

use crate::error::{raise, to_pyerr, PyCallbackError};
use crate::pymodel::PyModel;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;
use rotor_core::cmodel::{CFn, CModel, CallbackFailure, ModelSpec};
use rotor_core::{Model, ModelError};
use std::sync::Arc;

#[derive(Clone, Copy)]
enum Which {
    Rhs,
    Constraints,
}

impl Which {
    fn name(self) -> &'static str {
        match self {
            Which::Rhs => "rhs",
            Which::Constraints => "constraints",
        }
    }
}

/// A model whose f and G are Python callables `f(t, x, theta)`.
pub struct PyUserModel {
    spec: ModelSpec,
    rhs: Py<PyAny>,
    constraints: Option<Py<PyAny>>,
    vectorized: bool,
}

fn callback(e: PyErr) -> ModelError {
    Box::new(PyCallbackError(e))
}

fn shape_str(shape: &[usize]) -> String {
    match shape {
        [a] => format!("({a},)"),
        s => format!("({})", s.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

fn as_float_array<'py>(py: Python<'py>, ret: Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = ret.cast::<PyArrayDyn<f64>>() {
        return Ok(a.clone());
    }
    static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    let asarray = ASARRAY.get_or_try_init(py, || py.import("numpy")?.getattr("asarray").map(Bound::unbind))?;
    let kw = PyDict::new(py);
    kw.set_item("dtype", "float64")?;
    Ok(asarray.bind(py).call((ret,), Some(&kw))?.cast_into::<PyArrayDyn<f64>>()?)
}

impl PyUserModel {
    /// Call `which` on `k` cases (columns of `x` and `theta`) and write the `rows × k` result.
    fn call(&self, which: Which, t: f64, x: &[f64], theta: &[f64], k: usize, out: &mut [f64]) -> Result<(), ModelError> {
        let (n, m) = (self.spec.n_states, self.spec.n_controls);
        let rows = out.len() / k.max(1);
        Python::attach(|py| {
            let f = match which {
                Which::Rhs => &self.rhs,
                Which::Constraints => self.constraints.as_ref().expect("constraints checked at construction"),
            };
            let ret = if self.vectorized {
                let xa = Array2::from_shape_fn((n, k), |(i, j)| x[j * n + i]).into_pyarray(py);
                let ta = Array2::from_shape_fn((m, k), |(i, j)| theta[j * m + i]).into_pyarray(py);
                f.bind(py).call1((t, xa, ta)).map_err(callback)?
            } else {
                let xa = numpy::PyArray1::from_slice(py, x);
                let ta = numpy::PyArray1::from_slice(py, theta);
                f.bind(py).call1((t, xa, ta)).map_err(callback)?
            };
            let what = format!("the value returned by {} of model '{}'", which.name(), self.spec.name);
            let kind = ret.get_type().name().map(|s| s.to_string()).unwrap_or_default();
            let arr = as_float_array(py, ret).map_err(|e| {
                let err = raise(py, "InputError", format!("{what} is not an array of numbers (found {kind}): {e}"));
                err.set_cause(py, Some(e));
                callback(err)
            })?;
            let found = arr.shape().to_vec();
            let ok = if self.vectorized {
                found == [rows, k] || (k == 1 && found == [rows])
            } else {
                found == [rows] || (rows == 1 && found.is_empty())
            };
            if !ok {
                let expected = if self.vectorized { shape_str(&[rows, k]) } else { shape_str(&[rows]) };
                let msg = format!("incompatible dimensions of {what}; expected {expected} but found {}", shape_str(&found));
                return Err(callback(raise(py, "DimensionError", msg)));
            }
            let ro = arr.readonly();
            let v = ro.as_array();
            if found.len() == 2 {
                for j in 0..k {
                    for i in 0..rows {
                        out[j * rows + i] = v[[i, j]];
                    }
                }
            } else {
                for (o, val) in out.iter_mut().zip(v.iter()) {
                    *o = *val;
                }
            }
            Ok(())
        })?;
        CallbackFailure::check_finite(which.name(), out, rows, k)?;
        Ok(())
    }

    /// `which` on k cases: one vectorized call, or k calls under one acquisition of the GIL.
    fn call_batch(&self, which: Which, t: f64, x: &[f64], theta: &[f64], k: usize, out: &mut [f64]) -> Result<(), ModelError> {
        if self.vectorized || k == 1 {
            return self.call(which, t, x, theta, k, out);
        }
        let (n, m) = (self.spec.n_states, self.spec.n_controls);
        let rows = out.len() / k.max(1);
        Python::attach(|_| {
            for j in 0..k {
                self.call(which, t, &x[j * n..(j + 1) * n], &theta[j * m..(j + 1) * m], 1, &mut out[j * rows..(j + 1) * rows])?;
            }
            Ok(())
        })
    }
}

impl Model for PyUserModel {
    fn name(&self) -> &str {
        &self.spec.name
    }
    fn n_states(&self) -> usize {
        self.spec.n_states
    }
    fn n_controls(&self) -> usize {
        self.spec.n_controls
    }
    fn n_constraints(&self) -> usize {
        self.spec.n_constraints
    }
    fn period(&self) -> f64 {
        self.spec.period
    }
    fn default_steps_per_period(&self) -> usize {
        self.spec.steps_per_period
    }
    fn rhs(&self, t: f64, x: &[f64], theta: &[f64], dx: &mut [f64]) -> Result<(), ModelError> {
        self.call(Which::Rhs, t, x, theta, 1, dx)
    }
    fn constraints(&self, t: f64, x: &[f64], theta: &[f64], g: &mut [f64]) -> Result<(), ModelError> {
        if self.spec.n_constraints == 0 {
            return Ok(());
        }
        self.call(Which::Constraints, t, x, theta, 1, g)
    }
    fn rhs_batch(&self, t: f64, x: &[f64], theta: &[f64], k: usize, dx: &mut [f64]) -> Result<(), ModelError> {
        self.call_batch(Which::Rhs, t, x, theta, k, dx)
    }
    fn constraints_batch(&self, t: f64, x: &[f64], theta: &[f64], k: usize, g: &mut [f64]) -> Result<(), ModelError> {
        if self.spec.n_constraints == 0 {
            return Ok(());
        }
        self.call_batch(Which::Constraints, t, x, theta, k, g)
    }
    fn prefers_batch(&self) -> bool {
        true
    }
    fn targets(&self) -> Vec<f64> {
        self.spec.targets.clone()
    }
    fn state_names(&self) -> Vec<String> {
        self.spec.state_names.clone()
    }
    fn control_names(&self) -> Vec<String> {
        self.spec.control_names.clone()
    }
    fn constraint_names(&self) -> Vec<String> {
        self.spec.constraint_names.clone()
    }
    fn state_bound(&self) -> f64 {
        self.spec.state_bound
    }
}

#[allow(clippy::too_many_arguments)]
fn spec(
    name: String,
    n_states: usize,
    n_controls: usize,
    n_constraints: usize,
    period: f64,
    steps_per_period: Option<usize>,
    targets: Option<Vec<f64>>,
    state_names: Option<Vec<String>>,
    control_names: Option<Vec<String>>,
    constraint_names: Option<Vec<String>>,
    state_bound: Option<f64>,
) -> PyResult<ModelSpec> {
    let mut s = ModelSpec::new(name, n_states, n_controls, n_constraints, period);
    if let Some(v) = steps_per_period {
        s.steps_per_period = v;
    }
    if let Some(v) = state_bound {
        s.state_bound = v;
    }
    s.targets = targets.unwrap_or_default();
    s.state_names = state_names.unwrap_or_default();
    s.control_names = control_names.unwrap_or_default();
    s.constraint_names = constraint_names.unwrap_or_default();
    s.validated().map_err(to_pyerr)
}

/// A model on Python callables `rhs(t, x, theta)` and `constraints(t, x, theta)`.
#[pyfunction]
#[pyo3(signature = (rhs, constraints, vectorized, name, n_states, n_controls, n_constraints, period, steps_per_period=None, targets=None, state_names=None, control_names=None, constraint_names=None, state_bound=None))]
#[allow(clippy::too_many_arguments)]
pub fn python_model(
    rhs: Py<PyAny>,
    constraints: Option<Py<PyAny>>,
    vectorized: bool,
    name: String,
    n_states: usize,
    n_controls: usize,
    n_constraints: usize,
    period: f64,
    steps_per_period: Option<usize>,
    targets: Option<Vec<f64>>,
    state_names: Option<Vec<String>>,
    control_names: Option<Vec<String>>,
    constraint_names: Option<Vec<String>>,
    state_bound: Option<f64>,
) -> PyResult<PyModel> {
    let spec = spec(name, n_states, n_controls, n_constraints, period, steps_per_period, targets, state_names, control_names, constraint_names, state_bound)?;
    let constraints = if spec.n_constraints > 0 { constraints } else { None };
    Ok(PyModel::new(Arc::new(PyUserModel { spec, rhs, constraints, vectorized })))
}

/// A model on C functions at `rhs_address` (and `constraints_address`), e.g. numba cfuncs whose
/// signatures the caller has checked; `owner` (the cfunc objects) is kept alive with the model.
#[pyfunction]
#[pyo3(signature = (rhs_address, constraints_address, owner, name, n_states, n_controls, n_constraints, period, steps_per_period=None, targets=None, state_names=None, control_names=None, constraint_names=None, state_bound=None))]
#[allow(clippy::too_many_arguments)]
pub fn cfunc_model(
    rhs_address: usize,
    constraints_address: Option<usize>,
    owner: Py<PyAny>,
    name: String,
    n_states: usize,
    n_controls: usize,
    n_constraints: usize,
    period: f64,
    steps_per_period: Option<usize>,
    targets: Option<Vec<f64>>,
    state_names: Option<Vec<String>>,
    control_names: Option<Vec<String>>,
    constraint_names: Option<Vec<String>>,
    state_bound: Option<f64>,
) -> PyResult<PyModel> {
    let spec = spec(name, n_states, n_controls, n_constraints, period, steps_per_period, targets, state_names, control_names, constraint_names, state_bound)?;
    let as_fn = |addr: usize, what: &str| -> PyResult<CFn> {
        if addr == 0 {
            return Err(to_pyerr(rotor_core::Error::invalid(what, "is a null function pointer")));
        }
        // SAFETY: a non-null address of a function with the C signature `CFn`, as the Python
        // layer checked from the cfunc's numba signature.
        Ok(unsafe { std::mem::transmute::<usize, CFn>(addr) })
    };
    let rhs = as_fn(rhs_address, "rhs address")?;
    let constraints = constraints_address.map(|a| as_fn(a, "constraints address")).transpose()?;
    // SAFETY: `owner` keeps the compiled code alive; numba cfuncs in nopython mode are reentrant
    // and touch only the lengths of their arguments that the caller declared.
    let model = unsafe { CModel::new(spec, rhs, constraints, Some(Box::new(owner))) }.map_err(to_pyerr)?;
    Ok(PyModel::new(Arc::new(model)))
}
