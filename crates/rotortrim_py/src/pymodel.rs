//! The Python face of a model: a handle on an `Arc<dyn Model>`.

use crate::error::to_pyerr;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use rotor_core::{Error, Model};
use std::sync::Arc;

/// A model of rotor_core (built in, or a user's), usable from any thread.
#[pyclass(name = "Model", module = "rotortrim._core", frozen)]
pub struct PyModel {
    pub inner: Arc<dyn Model>,
}

impl PyModel {
    pub fn new(inner: Arc<dyn Model>) -> Self {
        PyModel { inner }
    }
    fn check(&self, x: &[f64], th: &[f64]) -> PyResult<()> {
        if x.len() != self.inner.n_states() {
            return Err(to_pyerr(Error::length("x", self.inner.n_states(), x.len())));
        }
        if th.len() != self.inner.n_controls() {
            return Err(to_pyerr(Error::length("theta", self.inner.n_controls(), th.len())));
        }
        Ok(())
    }
}

#[pymethods]
impl PyModel {
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }
    #[getter]
    fn n_states(&self) -> usize {
        self.inner.n_states()
    }
    #[getter]
    fn n_controls(&self) -> usize {
        self.inner.n_controls()
    }
    #[getter]
    fn n_constraints(&self) -> usize {
        self.inner.n_constraints()
    }
    #[getter]
    fn period(&self) -> f64 {
        self.inner.period()
    }
    #[getter]
    fn passages_per_period(&self) -> usize {
        self.inner.passages_per_period()
    }
    #[getter]
    fn default_steps_per_period(&self) -> usize {
        self.inner.default_steps_per_period()
    }
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.inner.state_names()
    }
    #[getter]
    fn control_names(&self) -> Vec<String> {
        self.inner.control_names()
    }
    #[getter]
    fn constraint_names(&self) -> Vec<String> {
        self.inner.constraint_names()
    }
    #[getter]
    fn targets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.targets().into_pyarray(py)
    }
    /// Whether the model provides the exact Jacobian (`difference="exact"`).
    #[getter]
    fn has_exact_jacobian(&self) -> bool {
        self.inner.tangent().is_some()
    }
    #[getter]
    fn state_bound(&self) -> f64 {
        self.inner.state_bound()
    }
    /// The chosen constraint set ("" when the model offers none).
    #[getter]
    fn constraints(&self) -> String {
        self.inner.spec().constraints.clone()
    }
    /// Unit of t and of the period ("s", "rad" for the azimuth ψ, "" unknown).
    #[getter]
    fn time_unit(&self) -> String {
        self.inner.spec().time_unit.clone()
    }
    /// Unit of the Floquet exponents ("1/s", "per rev", "1/time" unknown).
    #[getter]
    fn rate_unit(&self) -> String {
        self.inner.spec().rate_unit.clone()
    }
    #[getter]
    fn state_units(&self) -> Vec<String> {
        self.inner.spec().state_units.clone()
    }
    #[getter]
    fn control_units(&self) -> Vec<String> {
        self.inner.spec().control_units.clone()
    }
    #[getter]
    fn constraint_units(&self) -> Vec<String> {
        self.inner.spec().constraint_units.clone()
    }
    /// Which states are angles (printed in degrees).
    #[getter]
    fn state_angles(&self) -> Vec<bool> {
        self.inner.spec().state_angles.clone()
    }
    #[getter]
    fn control_angles(&self) -> Vec<bool> {
        self.inner.spec().control_angles.clone()
    }
    #[getter]
    fn constraint_angles(&self) -> Vec<bool> {
        self.inner.spec().constraint_angles.clone()
    }
    /// The mode label of each state (e.g. "flap", "lag").
    #[getter]
    fn state_groups(&self) -> Vec<String> {
        self.inner.spec().state_groups.clone()
    }
    /// Reference magnitude of each state for the Riccati weights, or None (unscaled).
    #[getter]
    fn state_scales<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.spec().state_scales.clone().map(|v| v.into_pyarray(py))
    }
    /// Reference magnitude of each control, or None (unscaled).
    #[getter]
    fn control_scales<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.spec().control_scales.clone().map(|v| v.into_pyarray(py))
    }
    /// The observer's measurement reference as a fraction of the measured combination's, or None.
    #[getter]
    fn output_scale_factor(&self) -> Option<f64> {
        self.inner.spec().output_scale_factor
    }
    /// The initial state of a stabilization run when none is given.
    #[getter]
    fn default_disturbance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.spec().default_disturbance.clone().into_pyarray(py)
    }
    /// Periods of a stabilization run, (controlled, free).
    #[getter]
    fn default_periods(&self) -> (usize, usize) {
        self.inner.spec().default_periods
    }
    /// Parameter values after defaults and derivations, as (name, value) pairs.
    fn parameter_values(&self) -> Vec<(String, f64)> {
        self.inner.parameters()
    }
    /// f(x, t, Θ).
    fn rhs<'py>(&self, py: Python<'py>, t: f64, x: PyReadonlyArray1<'py, f64>, theta: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (x, th) = (x.as_slice()?.to_vec(), theta.as_slice()?.to_vec());
        self.check(&x, &th)?;
        let mut dx = vec![0.0; x.len()];
        self.inner
            .rhs(t, &x, &th, &mut dx)
            .map_err(|e| to_pyerr(Error::Model { model: self.inner.name().into(), period: 0, t, source: e }))?;
        Ok(dx.into_pyarray(py))
    }
    /// G(x, t, Θ), the constraint integrands.
    fn constraint_integrands<'py>(&self, py: Python<'py>, t: f64, x: PyReadonlyArray1<'py, f64>, theta: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (x, th) = (x.as_slice()?.to_vec(), theta.as_slice()?.to_vec());
        self.check(&x, &th)?;
        let mut g = vec![0.0; self.inner.n_constraints()];
        self.inner
            .constraints(t, &x, &th, &mut g)
            .map_err(|e| to_pyerr(Error::Model { model: self.inner.name().into(), period: 0, t, source: e }))?;
        Ok(g.into_pyarray(py))
    }
    fn __repr__(&self) -> String {
        format!(
            "<rotortrim model '{}': {} states, {} controls, {} constraints, T = {:.6}>",
            self.inner.name(),
            self.inner.n_states(),
            self.inner.n_controls(),
            self.inner.n_constraints(),
            self.inner.period()
        )
    }
}
