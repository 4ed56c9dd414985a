//! Binding of `rotor_core::identify` (OKID + ERA). Arrays and errors only.

use crate::convert::{mat_to_py, to_mat};
use crate::error::run_inline;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use rotor_core::identify::{identify, IdentifyOptions};

type Arr2<'py> = Bound<'py, PyArray2<f64>>;

/// OKID then ERA on inputs `u` (l × m) and outputs `w` (l × q), one row per sample:
/// returns (A, B, C, D, Hankel singular values, observer Markov parameters, fit residual).
#[pyfunction]
#[pyo3(signature = (u, w, observer_order, hankel_rows=None, hankel_cols=None, order=None, floor=1e-10, noise_factor=10.0))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub fn okid_era<'py>(
    py: Python<'py>,
    u: PyReadonlyArray2<'py, f64>,
    w: PyReadonlyArray2<'py, f64>,
    observer_order: usize,
    hankel_rows: Option<usize>,
    hankel_cols: Option<usize>,
    order: Option<usize>,
    floor: f64,
    noise_factor: f64,
) -> PyResult<(Arr2<'py>, Arr2<'py>, Arr2<'py>, Arr2<'py>, Bound<'py, PyArray1<f64>>, Arr2<'py>, f64)> {
    let (u, w) = (to_mat(&u), to_mat(&w));
    let opts = IdentifyOptions { observer_order, hankel_rows, hankel_cols, order, floor, noise_factor };
    let r = run_inline(py, move |_| identify(u.as_ref(), w.as_ref(), &opts))?;
    Ok((
        mat_to_py(py, r.a.as_ref()),
        mat_to_py(py, r.b.as_ref()),
        mat_to_py(py, r.c.as_ref()),
        mat_to_py(py, r.d.as_ref()),
        r.singular_values.into_pyarray(py),
        mat_to_py(py, r.observer_markov.as_ref()),
        r.fit_residual,
    ))
}

/// ERA alone on system Markov parameters `markov` = [Y_0 = D, Y_1, …] (each q × m), e.g. measured
/// by pulse experiments from one saved state: returns (A, B, C, D, Hankel singular values).
#[pyfunction]
#[pyo3(signature = (markov, alpha, beta, order=None, threshold=1e-10))]
#[allow(clippy::type_complexity)]
pub fn era_markov<'py>(
    py: Python<'py>,
    markov: Vec<PyReadonlyArray2<'py, f64>>,
    alpha: usize,
    beta: usize,
    order: Option<usize>,
    threshold: f64,
) -> PyResult<(Arr2<'py>, Arr2<'py>, Arr2<'py>, Arr2<'py>, Bound<'py, PyArray1<f64>>)> {
    let ys: Vec<faer::Mat<f64>> = markov.iter().map(to_mat).collect();
    if let Some(first) = ys.first() {
        let shape = (first.nrows(), first.ncols());
        if let Some((k, y)) = ys.iter().enumerate().find(|(_, y)| (y.nrows(), y.ncols()) != shape) {
            return Err(crate::error::to_pyerr(rotor_core::Error::shape(&format!("Markov parameter {k}"), shape, (y.nrows(), y.ncols()))));
        }
    }
    let (a, b, c, d, sv) = run_inline(py, move |_| rotor_core::identify::era(&ys, alpha, beta, order, threshold))?;
    Ok((mat_to_py(py, a.as_ref()), mat_to_py(py, b.as_ref()), mat_to_py(py, c.as_ref()), mat_to_py(py, d.as_ref()), sv.into_pyarray(py)))
}
