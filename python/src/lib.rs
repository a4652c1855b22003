//! The `tyrefit._native` extension module: the tyrefit library for Python
//! (numpy arrays in and out). The package `tyrefit` (python/tyrefit/)
//! re-exports it; the stub `_native.pyi` documents every signature.
//!
//! Every call into the library runs through [`detached`]: without the GIL
//! (other Python threads run meanwhile), inside `catch_unwind` (no Rust
//! panic reaches Python: it becomes a [`TyrefitError`] saying
//! `internal error: …`), and with the library's error turned into a
//! [`TyrefitError`] carrying the library's message, which names options by
//! the keyword arguments of these functions (`band`, `free`, `orders`, …).

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

mod convert;
mod fe;
mod fit;
mod frf;
mod poles;
mod tools;

create_exception!(
    tyrefit,
    TyrefitError,
    PyValueError,
    "An error of tyrefit: unreadable or invalid data, an invalid option or \
     parameter, an identification that failed. The message is the command \
     line's, naming the file, line, parameter or option."
);

/// A library error as a Python exception.
pub(crate) fn error(e: tyrefit::Error) -> PyErr {
    TyrefitError::new_err(e.to_string())
}

/// A message as a Python exception.
pub(crate) fn error_msg(message: impl Into<String>) -> PyErr {
    TyrefitError::new_err(message.into())
}

/// The text of a panic payload.
pub(crate) fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// Run `f` without the GIL and without letting a panic unwind into Python.
pub(crate) fn detached<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> tyrefit::Result<T> + Send,
{
    py.detach(|| catch_unwind(AssertUnwindSafe(f)))
        .map_err(|p| error_msg(format!("internal error: {}", panic_message(p))))?
        .map_err(error)
}

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("TyrefitError", py.get_type::<TyrefitError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<frf::Frf>()?;
    m.add_class::<fit::FitResult>()?;
    m.add_class::<fit::FitCollection>()?;
    m.add_class::<poles::Poles>()?;
    m.add_function(wrap_pyfunction!(frf::load, m)?)?;
    m.add_function(wrap_pyfunction!(frf::write, m)?)?;
    m.add_function(wrap_pyfunction!(fit::fit, m)?)?;
    m.add_function(wrap_pyfunction!(tools::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(tools::modes, m)?)?;
    m.add_function(wrap_pyfunction!(tools::resonances, m)?)?;
    m.add_function(wrap_pyfunction!(tools::batch, m)?)?;
    m.add_function(wrap_pyfunction!(tools::summarize, m)?)?;
    m.add_function(wrap_pyfunction!(fe::fe, m)?)?;
    m.add_function(wrap_pyfunction!(poles::poles, m)?)?;
    m.add_function(wrap_pyfunction!(tools::pressure_from_name, m)?)?;
    Ok(())
}
