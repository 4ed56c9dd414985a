//! Core errors → the Python exceptions of `rotortrim.errors`; panics and Ctrl-C.

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError};
use pyo3::prelude::*;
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

/// An instance of the exception class `class` of `rotortrim.errors`.
pub(crate) fn raise(py: Python<'_>, class: &str, msg: String) -> PyErr {
    let made = py
        .import("rotortrim.errors")
        .and_then(|m| m.getattr(class))
        .and_then(|cls| cls.call1((msg.clone(),)));
    match made {
        Ok(obj) => PyErr::from_value(obj),
        Err(_) => PyRuntimeError::new_err(msg),
    }
}

/// Convert a core error into the matching exception of `rotortrim.errors`.
pub fn to_pyerr(e: Error) -> PyErr {
    Python::attach(|py| {
        let msg = e.to_string();
        match e {
            Error::Dimension { .. } => raise(py, "DimensionError", msg),
            Error::UnknownParameter { .. } | Error::UnknownModel { .. } => raise(py, "ParameterError", msg),
            Error::InvalidValue { .. } => raise(py, "InputError", msg),
            Error::Diverged { .. } => raise(py, "SimulationDiverged", msg),
            Error::Riccati(_) => raise(py, "RiccatiError", msg),
            Error::Linalg(_) => raise(py, "LinearAlgebraError", msg),
            Error::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
            Error::Model { source, model, t, period } => match source.downcast::<PyCallbackError>() {
                Ok(cb) => {
                    let err = cb.0;
                    let note = format!("raised by model '{model}' in period {period} of the call at t = {t}");
                    let _ = err.value(py).call_method1("add_note", (note,));
                    err
                }
                Err(other) => raise(py, "SimulationDiverged", format!("model '{model}' failed in period {period} of the call at t = {t}: {other}")),
            },
            _ => raise(py, "RotortrimError", msg),
        }
    })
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
        (Err(p), None) => Err(Python::attach(|py| raise(py, "RotortrimError", format!("internal error (a bug in rotortrim, please report it): {}", panic_message(p))))),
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
        Err(p) => Err(raise(py, "RotortrimError", format!("internal error (a bug in rotortrim, please report it): {}", panic_message(p)))),
    }
}
