//! volray errors as Python exceptions, with the CLI's messages: a missing file raises
//! `FileNotFoundError`, a bad scene key or argument `ValueError`, anything else (a damaged file, a
//! format not read) `volray.VolrayError`; the first two are also `VolrayError`s. The classes
//! live in `volray/_errors.py` so that they can have two bases.

use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use volray::Error;

/// The exception class `name` of `volray._errors`, raised with `message`.
fn raise(py: Python<'_>, name: &str, message: String) -> PyErr {
    match py
        .import("volray._errors")
        .and_then(|m| m.getattr(name))
        .and_then(|class| class.call1((message,)))
    {
        Ok(exception) => PyErr::from_value(exception),
        Err(e) => e,
    }
}

/// The Python exception for a library error.
pub fn to_py(py: Python<'_>, e: Error) -> PyErr {
    let message = e.to_string();
    match &e {
        Error::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            raise(py, "VolrayFileNotFoundError", message)
        }
        Error::Cancelled => PyKeyboardInterrupt::new_err(message),
        Error::Scene { .. } | Error::Parse { .. } | Error::Invalid(_) => {
            raise(py, "VolrayValueError", message)
        }
        _ => raise(py, "VolrayError", message),
    }
}

/// A `ValueError` (a `VolrayError` too) naming the argument `name`.
pub fn bad_argument(py: Python<'_>, name: &str, message: impl std::fmt::Display) -> PyErr {
    raise(py, "VolrayValueError", format!("{name}: {message}"))
}
