//! A user's model in Python (`Model.from_python`) or numba (`Model.from_numba`).
//!
//! A Python model holds the user's callables and calls them with the GIL (`Python::attach`);
//! its columns integrate in lockstep (it implements `Batch`), since threads would only queue for the
//! GIL: one call per RK4 stage for all columns when `vectorized`, else one per column. A raised
//! exception travels through the core as a [`PyCallbackError`] and is re-raised as itself; a
//! wrong-shaped return is a `DimensionError`, a non-finite one a `CallbackFailure` (→
//! `SimulationDiverged`). A numba model is `rotor_core::cmodel::CModel` on the cfunc's address,
//! called without the GIL, in parallel.

use crate::error::{raise, to_pyerr, Class, CoreResult, PyCallbackError};
use crate::pymodel::PyModel;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;
use rotor_core::cmodel::{CFn, CModel, CallbackFailure, ModelSpec};
use rotor_core::model::Batch;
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
    // refuse what a cast to float would take by dropping information (the imaginary parts) or by
    // parsing (strings), before casting
    let plain = asarray.bind(py).call1((ret,))?;
    let kind: String = plain.getattr("dtype")?.getattr("kind")?.extract()?;
    match kind.as_str() {
        "b" | "i" | "u" | "f" => {}
        "c" => return Err(pyo3::exceptions::PyTypeError::new_err("complex values (the imaginary parts would be lost)")),
        "U" | "S" => return Err(pyo3::exceptions::PyTypeError::new_err("strings")),
        _ => {}
    }
    let kw = PyDict::new(py);
    kw.set_item("dtype", "float64")?;
    Ok(asarray.bind(py).call((plain,), Some(&kw))?.cast_into::<PyArrayDyn<f64>>()?)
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
                let err = raise(py, Class::Input, format!("{what} is not an array of numbers (found {kind}): {e}"));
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
                return Err(callback(raise(py, Class::Dimension, msg)));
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
    fn spec(&self) -> &ModelSpec {
        &self.spec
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
    /// Columns integrate in lockstep through [`Batch`]: threads would only queue for the GIL.
    fn batch(&self) -> Option<&dyn Batch> {
        Some(self)
    }
}

impl Batch for PyUserModel {
    fn rhs_batch(&self, t: f64, x: &[f64], theta: &[f64], k: usize, dx: &mut [f64]) -> Result<(), ModelError> {
        self.call_batch(Which::Rhs, t, x, theta, k, dx)
    }
    fn constraints_batch(&self, t: f64, x: &[f64], theta: &[f64], k: usize, g: &mut [f64]) -> Result<(), ModelError> {
        if self.spec.n_constraints == 0 {
            return Ok(());
        }
        self.call_batch(Which::Constraints, t, x, theta, k, g)
    }
}

/// The optional metadata of a user's model (keyword arguments of `python_model` / `cfunc_model`);
/// `None` keeps the default of [`ModelSpec::new`].
#[derive(Default)]
pub struct Meta {
    time_unit: Option<String>,
    rate_unit: Option<String>,
    state_units: Option<Vec<String>>,
    control_units: Option<Vec<String>>,
    constraint_units: Option<Vec<String>>,
    state_angles: Option<Vec<bool>>,
    control_angles: Option<Vec<bool>>,
    constraint_angles: Option<Vec<bool>>,
    state_groups: Option<Vec<String>>,
    state_scales: Option<Vec<f64>>,
    control_scales: Option<Vec<f64>>,
    output_scale_factor: Option<f64>,
    default_disturbance: Option<Vec<f64>>,
    default_periods: Option<Vec<i64>>,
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
    meta: Meta,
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
    if let Some(v) = meta.time_unit {
        s.time_unit = v;
    }
    if let Some(v) = meta.rate_unit {
        s.rate_unit = v;
    }
    s.state_units = meta.state_units.unwrap_or_default();
    s.control_units = meta.control_units.unwrap_or_default();
    s.constraint_units = meta.constraint_units.unwrap_or_default();
    s.state_angles = meta.state_angles.unwrap_or_default();
    s.control_angles = meta.control_angles.unwrap_or_default();
    s.constraint_angles = meta.constraint_angles.unwrap_or_default();
    s.state_groups = meta.state_groups.unwrap_or_default();
    s.state_scales = meta.state_scales;
    s.control_scales = meta.control_scales;
    s.output_scale_factor = meta.output_scale_factor;
    s.default_disturbance = meta.default_disturbance.unwrap_or_default();
    if let Some(v) = meta.default_periods {
        let what = format!("default_periods of model '{}'", s.name);
        if v.len() != 2 {
            return Err(to_pyerr(rotor_core::Error::length(&what, 2, v.len())));
        }
        if let Some(p) = v.iter().find(|p| **p < 1) {
            return Err(to_pyerr(rotor_core::Error::invalid(what, format!("{p} periods: each of (controlled, free) must be at least 1"))));
        }
        s.default_periods = (v[0] as usize, v[1] as usize);
    }
    s.validated().py()
}

/// A model on Python callables `rhs(t, x, theta)` and `constraints(t, x, theta)`.
#[pyfunction]
#[pyo3(signature = (rhs, constraints, vectorized, name, n_states, n_controls, n_constraints, period, steps_per_period=None, targets=None, state_names=None, control_names=None, constraint_names=None, state_bound=None, *, time_unit=None, rate_unit=None, state_units=None, control_units=None, constraint_units=None, state_angles=None, control_angles=None, constraint_angles=None, state_groups=None, state_scales=None, control_scales=None, output_scale_factor=None, default_disturbance=None, default_periods=None))]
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
    time_unit: Option<String>,
    rate_unit: Option<String>,
    state_units: Option<Vec<String>>,
    control_units: Option<Vec<String>>,
    constraint_units: Option<Vec<String>>,
    state_angles: Option<Vec<bool>>,
    control_angles: Option<Vec<bool>>,
    constraint_angles: Option<Vec<bool>>,
    state_groups: Option<Vec<String>>,
    state_scales: Option<Vec<f64>>,
    control_scales: Option<Vec<f64>>,
    output_scale_factor: Option<f64>,
    default_disturbance: Option<Vec<f64>>,
    default_periods: Option<Vec<i64>>,
) -> PyResult<PyModel> {
    let meta = Meta { time_unit, rate_unit, state_units, control_units, constraint_units, state_angles, control_angles, constraint_angles, state_groups, state_scales, control_scales, output_scale_factor, default_disturbance, default_periods };
    let spec = spec(name, n_states, n_controls, n_constraints, period, steps_per_period, targets, state_names, control_names, constraint_names, state_bound, meta)?;
    let constraints = if spec.n_constraints > 0 { constraints } else { None };
    Ok(PyModel::new(Arc::new(PyUserModel { spec, rhs, constraints, vectorized })))
}

/// A model on C functions at `rhs_address` (and `constraints_address`), e.g. numba cfuncs whose
/// signatures the caller has checked; `owner` (the cfunc objects) is kept alive with the model.
#[pyfunction]
#[pyo3(signature = (rhs_address, constraints_address, owner, name, n_states, n_controls, n_constraints, period, steps_per_period=None, targets=None, state_names=None, control_names=None, constraint_names=None, state_bound=None, *, time_unit=None, rate_unit=None, state_units=None, control_units=None, constraint_units=None, state_angles=None, control_angles=None, constraint_angles=None, state_groups=None, state_scales=None, control_scales=None, output_scale_factor=None, default_disturbance=None, default_periods=None))]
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
    time_unit: Option<String>,
    rate_unit: Option<String>,
    state_units: Option<Vec<String>>,
    control_units: Option<Vec<String>>,
    constraint_units: Option<Vec<String>>,
    state_angles: Option<Vec<bool>>,
    control_angles: Option<Vec<bool>>,
    constraint_angles: Option<Vec<bool>>,
    state_groups: Option<Vec<String>>,
    state_scales: Option<Vec<f64>>,
    control_scales: Option<Vec<f64>>,
    output_scale_factor: Option<f64>,
    default_disturbance: Option<Vec<f64>>,
    default_periods: Option<Vec<i64>>,
) -> PyResult<PyModel> {
    let meta = Meta { time_unit, rate_unit, state_units, control_units, constraint_units, state_angles, control_angles, constraint_angles, state_groups, state_scales, control_scales, output_scale_factor, default_disturbance, default_periods };
    let spec = spec(name, n_states, n_controls, n_constraints, period, steps_per_period, targets, state_names, control_names, constraint_names, state_bound, meta)?;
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
    let model = unsafe { CModel::new(spec, rhs, constraints, Some(Box::new(owner))) }.py()?;
    Ok(PyModel::new(Arc::new(model)))
}
