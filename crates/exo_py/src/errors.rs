//! The exception tree of `exorl` and the mapping of core errors onto it.
//!
//! ```text
//! ExorlError
//! ├── UrdfError         a URDF file is missing (caused by a FileNotFoundError), malformed or incomplete
//! ├── ConfigError       an unknown configuration key or a bad value
//! ├── SimulationError   a simulation used out of order (closed) or failing
//! ├── ShapeError        an input array of the wrong shape, dtype or values; also a ValueError
//! └── WriteError        a file (a recording) that could not be written; also an OSError
//! ```
//!
//! The Python package adds `CheckpointError` and `EvaluationError`, both under `ExorlError`.

use exo_core::ExoError;
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyFileNotFoundError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};
use pyo3::PyErr;

create_exception!(exorl._core, ExorlError, PyException, "Base class of every exorl error.");
create_exception!(exorl._core, UrdfError, ExorlError, "A URDF file is missing, malformed or incomplete.");
create_exception!(exorl._core, ConfigError, ExorlError, "An unknown configuration key or a bad value.");
create_exception!(exorl._core, SimulationError, ExorlError, "A simulation was used wrongly or failed.");

/// `ShapeError(ExorlError, ValueError)`, made once (`create_exception!` takes a single base).
static SHAPE_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
/// `WriteError(ExorlError, OSError)`, likewise.
static WRITE_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// The class `name(ExorlError, base)` with docstring `doc`, made once in `cell`.
fn two_base_type<'py>(py: Python<'py>, cell: &'static PyOnceLock<Py<PyType>>, name: &str, base: Bound<'py, PyType>, doc: &str) -> PyResult<&'py Bound<'py, PyType>> {
    let ty = cell.get_or_try_init(py, || -> PyResult<Py<PyType>> {
        let bases = PyTuple::new(py, [py.get_type::<ExorlError>(), base])?;
        let body = PyDict::new(py);
        body.set_item("__module__", "exorl._core")?;
        body.set_item("__doc__", doc)?;
        Ok(py.get_type::<PyType>().call1((name, bases, body))?.cast_into::<PyType>()?.unbind())
    })?;
    Ok(ty.bind(py))
}

/// The class `ShapeError`.
fn shape_error_type(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    let doc = "An input array of the wrong shape, dtype or memory layout, or holding NaN or infinity.";
    two_base_type(py, &SHAPE_ERROR, "ShapeError", py.get_type::<PyValueError>(), doc)
}

/// The class `WriteError`.
fn write_error_type(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    two_base_type(py, &WRITE_ERROR, "WriteError", py.get_type::<PyOSError>(), "A file (a recording) could not be written.")
}

/// An error of the class that `make` gives, with message `msg`.
fn new_error(make: fn(Python<'_>) -> PyResult<&Bound<'_, PyType>>, msg: String) -> PyErr {
    Python::attach(|py| match make(py) {
        Ok(ty) => PyErr::from_type(ty.clone(), msg),
        Err(e) => e,
    })
}

/// A `ShapeError` with message `msg`.
pub fn shape_error(msg: String) -> PyErr {
    new_error(shape_error_type, msg)
}

/// `value` as a whole number >= 0, else the message "`name` must be ..., got `value`".
pub fn whole_number(value: &Bound<'_, PyAny>, name: &str) -> Result<u64, String> {
    value.extract::<u64>().map_err(|_| {
        let got = value.repr().map_or_else(|_| "?".to_string(), |r| r.to_string());
        format!("{name} must be a whole number in [0, 2**64), got {got}")
    })
}

/// Adds every exception class of the tree to module `m`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ExorlError", py.get_type::<ExorlError>())?;
    m.add("UrdfError", py.get_type::<UrdfError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("ShapeError", shape_error_type(py)?)?;
    m.add("WriteError", write_error_type(py)?)
}

/// Maps a core error to its Python exception: a missing file is a `UrdfError` caused by a
/// `FileNotFoundError`, bad shapes and non-finite inputs a `ShapeError`, a failed write a `WriteError`.
pub fn to_pyerr(e: ExoError) -> PyErr {
    let msg = e.to_string();
    match e {
        ExoError::UrdfNotFound { .. } => {
            let err = UrdfError::new_err(msg.clone());
            err.set_cause_from(PyFileNotFoundError::new_err(msg));
            err
        }
        ExoError::UrdfMalformed { .. } | ExoError::UrdfModel { .. } => UrdfError::new_err(msg),
        ExoError::Config(_) => ConfigError::new_err(msg),
        ExoError::Shape { .. } | ExoError::NonFinite { .. } => shape_error(msg),
        ExoError::State(_) => SimulationError::new_err(msg),
        ExoError::Write { .. } => new_error(write_error_type, msg),
    }
}

trait SetCause {
    fn set_cause_from(&self, cause: PyErr);
}

impl SetCause for PyErr {
    fn set_cause_from(&self, cause: PyErr) {
        pyo3::Python::attach(|py| self.set_cause(py, Some(cause)));
    }
}
