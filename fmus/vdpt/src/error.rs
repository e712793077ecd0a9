//! Error types of the vehicle data loader and the model.

use std::path::PathBuf;

/// Errors raised while loading or checking a vehicle folder (the FMU's `resources/`).
#[derive(Debug, thiserror::Error)]
pub enum VehicleDataError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// `vehicle.toml` is not valid TOML or misses/mistypes a key.
    #[error("{path}: {message}")]
    Toml { path: PathBuf, message: String },
    /// A CSV table could not be parsed.
    #[error("{path}: {message}")]
    Csv { path: PathBuf, message: String },
    /// A value is outside what the model accepts.
    #[error("{place}: {what} (allowed: {allowed})")]
    Invalid {
        place: String,
        what: String,
        allowed: String,
    },
}

impl VehicleDataError {
    pub(crate) fn invalid(
        place: impl Into<String>,
        what: impl Into<String>,
        allowed: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            place: place.into(),
            what: what.into(),
            allowed: allowed.into(),
        }
    }
}

/// Errors raised by the model for bad parameters or inputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A parameter is outside its allowed range.
    #[error("parameter {name} = {value} is invalid (allowed: {allowed})")]
    Parameter {
        name: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// A step size is not positive and finite.
    #[error("step size {0} s is invalid (allowed: finite and > 0)")]
    StepSize(f64),
}
