//! PyO3 bindings of `rotor_core`: array and error conversions, the GIL, panics and Ctrl-C.
//! No numerics live here.

mod convert;
mod error;
mod identify;
mod pymodel;
mod user_model;

use convert::{c_array, from_array1, mat_to_py, to_mat};
use error::{run, run_inline, to_pyerr, CoreResult};
use numpy::{Complex64, IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pymodel::PyModel;
use rotor_core::floquet::Floquet;
use rotor_core::integrate::{self, MapOptions};
use rotor_core::jacobian::{Difference, JacobianOptions};
use rotor_core::{discrete, place, riccati};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

type Arr1<'py> = Bound<'py, PyArray1<f64>>;
type Arr2<'py> = Bound<'py, PyArray2<f64>>;
type CArr1<'py> = Bound<'py, PyArray1<Complex64>>;

fn map_options(steps_per_period: Option<usize>, samples_per_period: usize, period: usize, cancel: Option<Arc<AtomicBool>>) -> MapOptions {
    MapOptions { steps_per_period, samples_per_period, cancel, period }
}

/// Build a built-in model: `builtin_model(name, [(param, value), ...], constraints="")`
/// (`constraints`: the constraint set, "" for the model's default).
#[pyfunction]
#[pyo3(signature = (name, params, constraints=""))]
fn builtin_model(name: &str, params: Vec<(String, f64)>, constraints: &str) -> PyResult<PyModel> {
    let m = rotor_core::models::builtin(name, &params, constraints).py()?;
    Ok(PyModel::new(Arc::from(m)))
}

/// `model` with the period means of the named states held at the given values (trim constraints).
#[pyfunction]
fn with_hold(model: PyRef<'_, PyModel>, held: Vec<(String, f64)>) -> PyResult<PyModel> {
    let h = rotor_core::hold::Held::new(model.inner.clone(), &held).map_err(to_pyerr)?;
    Ok(PyModel::new(Arc::new(h)))
}

/// The built-in models: [(name, doc, constraint sets, [(param, default|None, min, max, doc)])].
#[pyfunction]
#[allow(clippy::type_complexity)]
fn catalogue() -> Vec<(String, String, Vec<String>, Vec<(String, Option<f64>, f64, f64, String)>)> {
    rotor_core::models::catalogue()
        .into_iter()
        .map(|i| {
            (
                i.name.to_string(),
                i.doc.to_string(),
                i.constraint_sets.iter().map(|v| v.to_string()).collect(),
                i.params.iter().map(|p| (p.name.to_string(), p.default, p.min, p.max, p.doc.to_string())).collect(),
            )
        })
        .collect()
}

/// One sampling interval: returns (x(τ), g) with g the time averages of the constraint integrands.
/// `period` is the caller's number of the interval, carried into the error messages.
#[pyfunction]
#[pyo3(signature = (model, x0, theta, steps_per_period=None, samples_per_period=1, period=0))]
fn period_map<'py>(
    py: Python<'py>,
    model: PyRef<'py, PyModel>,
    x0: PyReadonlyArray1<'py, f64>,
    theta: PyReadonlyArray1<'py, f64>,
    steps_per_period: Option<usize>,
    samples_per_period: usize,
    period: usize,
) -> PyResult<(Arr1<'py>, Arr1<'py>)> {
    let (x0, th) = (from_array1(&x0), from_array1(&theta));
    let m = model.inner.clone();
    let work = move |cancel| {
        let o = map_options(steps_per_period, samples_per_period, period, cancel);
        integrate::period_map(m.as_ref(), &x0, &th, &o)
    };
    // a built-in (native, tangent-providing) model's period of < ~1e5 state-steps takes < ~10 ms
    let inner = &model.inner;
    let s = if inner.tangent().is_some() && steps_per_period.unwrap_or(inner.default_steps_per_period()) * inner.n_states() <= 100_000 {
        run_inline(py, work)?
    } else {
        run(py, work)?
    };
    Ok((s.x.into_pyarray(py), s.g.into_pyarray(py)))
}

/// One sampling interval with dense output: (t, X (len × n), x(τ), g).
#[pyfunction]
#[pyo3(signature = (model, x0, theta, steps_per_period=None, samples_per_period=1, period=0))]
fn trajectory<'py>(
    py: Python<'py>,
    model: PyRef<'py, PyModel>,
    x0: PyReadonlyArray1<'py, f64>,
    theta: PyReadonlyArray1<'py, f64>,
    steps_per_period: Option<usize>,
    samples_per_period: usize,
    period: usize,
) -> PyResult<(Arr1<'py>, Arr2<'py>, Arr1<'py>, Arr1<'py>)> {
    let (x0, th) = (from_array1(&x0), from_array1(&theta));
    let n = x0.len();
    let m = model.inner.clone();
    let tr = run(py, move |cancel| {
        let o = map_options(steps_per_period, samples_per_period, period, cancel);
        integrate::trajectory(m.as_ref(), &x0, &th, &o)
    })?;
    let rows = tr.t.len();
    let xs = numpy::ndarray::Array2::from_shape_vec((rows, n), tr.x).map_err(|e| to_pyerr(rotor_core::Error::invalid("trajectory", e.to_string())))?;
    Ok((tr.t.into_pyarray(py), xs.into_pyarray(py), tr.end.x.into_pyarray(py), tr.end.g.into_pyarray(py)))
}

/// Jacobian of F = [x(τ) − x0; g − d] (finite differences, or `exact` through the RK4 stages):
/// returns (J, F, x(τ), g).
#[pyfunction]
#[pyo3(signature = (model, x0, theta, steps_per_period=None, samples_per_period=1, central=true, rel_step=None, serial=false, threads=None, exact=false, period=0))]
#[allow(clippy::too_many_arguments)]
fn jacobian<'py>(
    py: Python<'py>,
    model: PyRef<'py, PyModel>,
    x0: PyReadonlyArray1<'py, f64>,
    theta: PyReadonlyArray1<'py, f64>,
    steps_per_period: Option<usize>,
    samples_per_period: usize,
    central: bool,
    rel_step: Option<f64>,
    serial: bool,
    threads: Option<usize>,
    exact: bool,
    period: usize,
) -> PyResult<(Arr2<'py>, Arr1<'py>, Arr1<'py>, Arr1<'py>)> {
    let (x0, th) = (from_array1(&x0), from_array1(&theta));
    let m = model.inner.clone();
    let jac = run(py, move |cancel| {
        let o = map_options(steps_per_period, samples_per_period, period, cancel);
        let difference = match (exact, central) {
            (true, _) => Difference::Exact,
            (false, true) => Difference::Central,
            (false, false) => Difference::Forward,
        };
        let fd = JacobianOptions { difference, rel_step, serial, threads };
        rotor_core::jacobian::jacobian(m.as_ref(), &x0, &th, &o, &fd)
    })?;
    Ok((mat_to_py(py, jac.j.as_ref()), jac.f.into_pyarray(py), jac.base.x.into_pyarray(py), jac.base.g.into_pyarray(py)))
}

/// (A, B) of the paper's Eq. (11) from a Jacobian and the number of states.
#[pyfunction]
fn discrete_model<'py>(py: Python<'py>, j: PyReadonlyArray2<'py, f64>, n_states: usize) -> PyResult<(Arr2<'py>, Arr2<'py>)> {
    let (a, b) = discrete::discrete_model(to_mat(&j).as_ref(), n_states).py()?;
    Ok((mat_to_py(py, a.as_ref()), mat_to_py(py, b.as_ref())))
}

/// The monodromy matrix Φ = J_xx + I (n × n) of a Jacobian J ((n + c) × (n + m)) of the period map.
#[pyfunction]
fn monodromy<'py>(py: Python<'py>, j: PyReadonlyArray2<'py, f64>, n_states: usize) -> PyResult<Arr2<'py>> {
    let j = to_mat(&j);
    if j.nrows() < n_states || j.ncols() < n_states {
        return Err(to_pyerr(rotor_core::Error::Dimension {
            what: "Jacobian".into(),
            expected: format!("at least ({n_states}, {n_states})"),
            found: format!("({}, {})", j.nrows(), j.ncols()),
        }));
    }
    Ok(mat_to_py(py, discrete::monodromy(j.as_ref(), n_states).as_ref()))
}

/// DARE: returns (P, G, closed-loop eigenvalues, relative residual, iterations).
#[pyfunction]
fn dare<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
    r: PyReadonlyArray2<'py, f64>,
) -> PyResult<(Arr2<'py>, Arr2<'py>, CArr1<'py>, f64, usize)> {
    let (a, b, q, r) = (to_mat(&a), to_mat(&b), to_mat(&q), to_mat(&r));
    let small = a.nrows() <= 100;
    let work = move |_| riccati::dlqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref());
    let l = if small { run_inline(py, work)? } else { run(py, work)? };
    Ok((mat_to_py(py, l.p.as_ref()), mat_to_py(py, l.g.as_ref()), c_array(py, &l.closed_loop), l.residual, l.iterations))
}

/// Observer gain for E_k = (A − LCA)E_{k−1}: returns (L, P, error eigenvalues, residual).
#[pyfunction]
fn observer_gain<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    c: PyReadonlyArray2<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
    r: PyReadonlyArray2<'py, f64>,
) -> PyResult<(Arr2<'py>, Arr2<'py>, CArr1<'py>, f64)> {
    let (a, c, q, r) = (to_mat(&a), to_mat(&c), to_mat(&q), to_mat(&r));
    // as in `dare`: a small design is shorter than the watcher thread's start
    let small = a.nrows() <= 100;
    let work = move |_| riccati::observer_gain(a.as_ref(), c.as_ref(), q.as_ref(), r.as_ref());
    let o = if small { run_inline(py, work)? } else { run(py, work)? };
    Ok((mat_to_py(py, o.l.as_ref()), mat_to_py(py, o.p.as_ref()), c_array(py, &o.error_dynamics), o.residual))
}

/// Pole placement (Ackermann on B·v): returns G with eig(A − BG) = poles.
#[pyfunction]
fn place_poles<'py>(py: Python<'py>, a: PyReadonlyArray2<'py, f64>, b: PyReadonlyArray2<'py, f64>, poles: PyReadonlyArray1<'py, Complex64>) -> PyResult<Arr2<'py>> {
    let poles: Vec<Complex64> = poles.as_array().iter().copied().collect();
    let g = place::place(to_mat(&a).as_ref(), to_mat(&b).as_ref(), &poles).py()?;
    Ok(mat_to_py(py, g.as_ref()))
}

/// Floquet decomposition of a monodromy matrix: (multipliers, eigenvectors, exponents).
#[pyfunction]
fn floquet<'py>(py: Python<'py>, phi: PyReadonlyArray2<'py, f64>, interval: f64) -> PyResult<(CArr1<'py>, Bound<'py, PyArray2<Complex64>>, CArr1<'py>)> {
    let f = Floquet::new(to_mat(&phi).as_ref(), interval).py()?;
    let n = f.multipliers.len();
    let v = numpy::ndarray::Array2::from_shape_fn((n, n), |(i, j)| f.eigenvectors[(i, j)]);
    Ok((c_array(py, &f.multipliers), v.into_pyarray(py), c_array(py, &f.exponents)))
}

/// A function that panics, so that tests can check a panic becomes an exception. Built only with
/// the cargo feature `test-hooks` (`maturin develop -F test-hooks`).
#[cfg(feature = "test-hooks")]
#[pyfunction]
fn _panic_for_test(py: Python<'_>) -> PyResult<()> {
    run(py, |_| -> rotor_core::Result<()> { panic!("deliberate panic for the test suite") })
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()?;
    m.add_function(wrap_pyfunction!(builtin_model, m)?)?;
    m.add_function(wrap_pyfunction!(catalogue, m)?)?;
    m.add_function(wrap_pyfunction!(with_hold, m)?)?;
    m.add_function(wrap_pyfunction!(period_map, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(jacobian, m)?)?;
    m.add_function(wrap_pyfunction!(discrete_model, m)?)?;
    m.add_function(wrap_pyfunction!(monodromy, m)?)?;
    m.add_function(wrap_pyfunction!(dare, m)?)?;
    m.add_function(wrap_pyfunction!(observer_gain, m)?)?;
    m.add_function(wrap_pyfunction!(place_poles, m)?)?;
    m.add_function(wrap_pyfunction!(floquet, m)?)?;
    #[cfg(feature = "test-hooks")]
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    m.add_function(wrap_pyfunction!(user_model::python_model, m)?)?;
    m.add_function(wrap_pyfunction!(user_model::cfunc_model, m)?)?;
    m.add_function(wrap_pyfunction!(identify::okid_era, m)?)?;
    m.add_function(wrap_pyfunction!(identify::era_markov, m)?)?;
    Ok(())
}
