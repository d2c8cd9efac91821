//! The one error type of `exo_core`: every failure a user can cause, named.

use std::path::PathBuf;

/// Everything that can go wrong building or stepping an exoskeleton simulation.
#[derive(Debug, thiserror::Error)]
pub enum ExoError {
    /// The URDF file does not exist or cannot be read.
    #[error("URDF file not found or unreadable: {path}: {reason}")]
    UrdfNotFound {
        /// The path that was tried.
        path: PathBuf,
        /// The operating system's reason.
        reason: String,
    },
    /// The URDF is not valid XML or not a valid robot description.
    #[error("malformed URDF {path}: {reason}")]
    UrdfMalformed {
        /// The file (or `<string>`).
        path: PathBuf,
        /// What the parser said.
        reason: String,
    },
    /// The URDF lacks a link, joint or sensor the simulation needs, or has one of the wrong kind.
    #[error("URDF {path} does not describe the exoskeleton: {reason}")]
    UrdfModel {
        /// The file (or `<string>`).
        path: PathBuf,
        /// What is missing or wrong.
        reason: String,
    },
    /// A configuration key is unknown or a value is out of range.
    #[error("config error: {0}")]
    Config(String),
    /// An input array has the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    Shape {
        /// Which input.
        what: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// An input contains NaN or infinity.
    #[error("{what}: value {index} is not finite ({value})")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Index of the first offending value.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// The environment was used after being closed, or otherwise out of order.
    #[error("{0}")]
    State(String),
    /// A file (a recording) could not be written.
    #[error("cannot write {path}: {reason}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The operating system's or the writer's reason.
        reason: String,
    },
}

/// Result alias for `exo_core`.
pub type Result<T> = std::result::Result<T, ExoError>;

/// Checks that `values` has `expected` entries, all finite.
pub fn check_finite(what: &'static str, values: &[f32], expected: usize) -> Result<()> {
    if values.len() != expected {
        return Err(ExoError::Shape { what, expected, got: values.len() });
    }
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(ExoError::NonFinite { what, index, value: values[index] as f64 }),
        None => Ok(()),
    }
}
