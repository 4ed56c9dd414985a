//! Core errors → the Python exceptions of `rotortrim.errors`; panics and Ctrl-C.

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use rotor_core::Error;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

/// A Python exception raised inside a user's model, carried through the core as its error.
#[derive(Debug)]
pub struct PyCallbackError(pub PyErr);

impl std::fmt::Display for PyCallbackError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}
impl std::error::Error for PyCallbackError {}

/// The exception classes of `rotortrim.errors` that the core's errors become.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Class {
    Rotortrim,
    Input,
    Dimension,
    Parameter,
    LinearAlgebra,
    Riccati,
    SimulationDiverged,
}

impl Class {
    const ALL: [Class; 7] = [Class::Rotortrim, Class::Input, Class::Dimension, Class::Parameter, Class::LinearAlgebra, Class::Riccati, Class::SimulationDiverged];
    fn name(self) -> &'static str {
        match self {
            Class::Rotortrim => "RotortrimError",
            Class::Input => "InputError",
            Class::Dimension => "DimensionError",
            Class::Parameter => "ParameterError",
            Class::LinearAlgebra => "LinearAlgebraError",
            Class::Riccati => "RiccatiError",
            Class::SimulationDiverged => "SimulationDiverged",
        }
    }
}

/// The classes, imported from `rotortrim.errors` once per interpreter (in the order of
/// [`Class::ALL`]).
static CLASSES: PyOnceLock<Vec<Py<PyAny>>> = PyOnceLock::new();

/// An instance of `class` of `rotortrim.errors` with message `msg` (a `RuntimeError` if that
/// module cannot be imported, which only happens in a broken installation).
pub(crate) fn raise(py: Python<'_>, class: Class, msg: String) -> PyErr {
    let classes = CLASSES.get_or_try_init(py, || -> PyResult<Vec<Py<PyAny>>> {
        let m = py.import("rotortrim.errors")?;
        Class::ALL.iter().map(|c| m.getattr(c.name()).map(Bound::unbind)).collect()
    });
    let made = classes.and_then(|cls| {
        let i = Class::ALL.iter().position(|c| *c == class).expect("every class is listed");
        cls[i].bind(py).call1((msg.clone(),))
    });
    match made {
        Ok(obj) => PyErr::from_value(obj),
        Err(_) => PyRuntimeError::new_err(msg),
    }
}

/// Convert a core error into the matching exception of `rotortrim.errors`.
///
/// This is the one conversion of the bindings (`rotor_core::Error` and `PyErr` are both foreign
/// to this crate, so the orphan rule forbids `impl From<rotor_core::Error> for PyErr`; use
/// `.py()` ([`CoreResult`]) on a core result, or this function). A user's own Python exception raised
/// inside their model comes back as itself, with a note naming the model, the period and the
/// time.
pub fn to_pyerr(e: Error) -> PyErr {
    Python::attach(|py| {
        let msg = e.to_string();
        match e {
            Error::Dimension { .. } => raise(py, Class::Dimension, msg),
            Error::UnknownParameter { .. } | Error::UnknownModel { .. } => raise(py, Class::Parameter, msg),
            Error::InvalidValue { .. } => raise(py, Class::Input, msg),
            Error::Diverged { .. } => raise(py, Class::SimulationDiverged, msg),
            Error::Riccati(_) => raise(py, Class::Riccati, msg),
            Error::Linalg(_) => raise(py, Class::LinearAlgebra, msg),
            Error::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
            Error::Model { source, model, t, period } => match source.downcast::<PyCallbackError>() {
                Ok(cb) => {
                    let err = cb.0;
                    let note = format!("raised by model '{model}' in period {period} at t = {t} into the sampling interval");
                    let _ = err.value(py).call_method1("add_note", (note,));
                    err
                }
                Err(other) => raise(py, Class::SimulationDiverged, format!("model '{model}' failed in period {period} at t = {t} into the sampling interval: {other}")),
            },
            _ => raise(py, Class::Rotortrim, msg),
        }
    })
}

/// `.py()` on a core result: the error converted by [`to_pyerr`].
pub trait CoreResult<T> {
    /// The result with its error as the matching Python exception.
    fn py(self) -> PyResult<T>;
}

impl<T> CoreResult<T> for rotor_core::Result<T> {
    fn py(self) -> PyResult<T> {
        self.map_err(to_pyerr)
    }
}

fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// Run `f` without the GIL on a worker thread; poll for Ctrl-C meanwhile (setting the cancel flag
/// that the core checks every RK4 step), and turn a panic into a `RotortrimError`.
pub fn run<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(Option<Arc<AtomicBool>>) -> rotor_core::Result<T> + Send,
{
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    let outcome = py.detach(move || {
        std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel();
            s.spawn(move || {
                // The worker keeps one Python thread state for its lifetime (the GIL released at
                // once), so that a user's Python model reacquires the GIL cheaply on each call
                // instead of creating and destroying a thread state every time.
                let r = Python::attach(|py| py.detach(|| catch_unwind(AssertUnwindSafe(|| f(Some(flag))))));
                let _ = tx.send(r);
            });
            let mut interrupted = None;
            loop {
                match rx.recv_timeout(Duration::from_millis(100)) {
                    Ok(r) => return (r, interrupted),
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if interrupted.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                cancel.store(true, Ordering::Relaxed);
                                interrupted = Some(e);
                            }
                        }
                    }
                    Err(mpsc::RecvTimeoutError::Disconnected) => {
                        return (Ok(Err(Error::Linalg("worker thread vanished".into()))), interrupted);
                    }
                }
            }
        })
    });
    match outcome {
        (_, Some(signal)) => Err(signal),
        (Ok(Ok(v)), None) => Ok(v),
        (Ok(Err(e)), None) => Err(to_pyerr(e)),
        (Err(p), None) => Err(Python::attach(|py| raise(py, Class::Rotortrim, format!("internal error (a bug in rotortrim, please report it): {}", panic_message(p))))),
    }
}

/// [`run`] for short native work (a period of a built-in model, a small DARE): on the calling
/// thread with the GIL released, without the watcher thread (spawning it costs ~50 µs, more than
/// the work); Ctrl-C is then seen when the call returns. Panics still become exceptions.
pub fn run_inline<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(Option<Arc<AtomicBool>>) -> rotor_core::Result<T> + Send,
{
    match py.detach(move || catch_unwind(AssertUnwindSafe(|| f(None)))) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(to_pyerr(e)),
        Err(p) => Err(raise(py, Class::Rotortrim, format!("internal error (a bug in rotortrim, please report it): {}", panic_message(p)))),
    }
}
