//! The exception tree of `exorl` and the mapping of core errors onto it.

use exo_core::ExoError;
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyFileNotFoundError, PyValueError};
use pyo3::PyErr;

create_exception!(exorl._core, ExorlError, PyException, "Base class of every exorl error.");
create_exception!(exorl._core, UrdfError, ExorlError, "A URDF file is missing, malformed or incomplete.");
create_exception!(exorl._core, ConfigError, ExorlError, "An unknown configuration key or a bad value.");
create_exception!(exorl._core, SimulationError, ExorlError, "A simulation was used wrongly or failed.");

/// Maps a core error to its Python exception: missing files also raise `FileNotFoundError`'s
/// message through `UrdfError`, bad shapes and non-finite inputs `ValueError`.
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
        ExoError::Shape { .. } | ExoError::NonFinite { .. } => PyValueError::new_err(msg),
        ExoError::State(_) => SimulationError::new_err(msg),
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
