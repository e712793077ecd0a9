//! The runtime's errors, composed from leaf types: [`ArchiveError`] (the zip, the model
//! description, the interface and binary), [`MappingError`] (the signal mapping),
//! [`RuntimeError`] (loading and calling the FMU) and, with the `fmpy` feature,
//! [`PythonError`](crate::fmpy::PythonError) (the embedded interpreter).
//!
//! Every message names the file (or the FMU call and the simulation time) and the problem, so
//! that the one-line cause chain printed by a binary is enough to act on.

use std::path::PathBuf;

pub use crate::archive::ArchiveError;
pub use crate::description::DescriptionError;
pub use crate::mapping::MappingError;

/// Where an FMU status came from (the FMI function) and what it was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiStatus {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
    /// A return code outside the FMI enumeration.
    Illegal(i32),
}

impl FmiStatus {
    /// From an `fmi2Status` / `fmi3Status` code (the same numbers up to Fatal).
    pub fn from_code(code: i32) -> Self {
        match code {
            0 => Self::Ok,
            1 => Self::Warning,
            2 => Self::Discard,
            3 => Self::Error,
            4 => Self::Fatal,
            5 => Self::Pending,
            other => Self::Illegal(other),
        }
    }

    /// `true` for the statuses after which the runtime stops (Discard, Error, Fatal; Pending is
    /// not supported: the runtime never asks for asynchronous steps).
    pub fn is_failure(self) -> bool {
        !matches!(self, Self::Ok | Self::Warning)
    }
}

impl std::fmt::Display for FmiStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Ok => f.write_str("OK"),
            Self::Warning => f.write_str("Warning"),
            Self::Discard => f.write_str("Discard"),
            Self::Error => f.write_str("Error"),
            Self::Fatal => f.write_str("Fatal"),
            Self::Pending => f.write_str("Pending"),
            Self::Illegal(c) => write!(f, "illegal status code {c}"),
        }
    }
}

/// Formats the FMU's captured log lines for an error message.
pub(crate) fn format_log(lines: &[String]) -> String {
    if lines.is_empty() {
        "the FMU logged nothing".to_owned()
    } else {
        format!("FMU log: {}", lines.join(" | "))
    }
}

/// Loading or running an FMU failed.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    #[error("{path}: cannot load the FMU binary: {message}")]
    Load { path: PathBuf, message: String },

    #[error(
        "FMU {path}: the binary {binary} lacks the FMI function {function} (required for \
         {interface})"
    )]
    MissingFunction {
        path: PathBuf,
        binary: String,
        function: &'static str,
        interface: String,
    },

    #[error("{path}: {call} failed with status {status} at t = {time_s} s; {log}", log = format_log(.log))]
    CallFailed {
        path: PathBuf,
        call: String,
        time_s: f64,
        status: FmiStatus,
        log: Vec<String>,
    },

    #[error(
        "{path}: output {signal} (FMU variable {variable:?}) is {value} at t = {time_s} s; \
         the runtime requires finite outputs"
    )]
    NonFinite {
        path: PathBuf,
        signal: String,
        variable: String,
        value: f64,
        time_s: f64,
    },

    #[error("signal {signal} is not mapped for {path}; add it to the --fmu-map file")]
    Unmapped { path: PathBuf, signal: String },

    #[error("{path}: the FMU requested the end of the simulation ({call}) at t = {time_s} s")]
    TerminateRequested {
        path: PathBuf,
        call: &'static str,
        time_s: f64,
    },

    #[error(
        "{path}: event iteration at t = {time_s} s did not converge in {limit} \
         {call} calls (the FMU keeps asking for new discrete states)"
    )]
    EventIterationLimit {
        path: PathBuf,
        call: &'static str,
        time_s: f64,
        limit: usize,
    },

    #[error("{path}: Model Exchange: {message}")]
    ModelExchange { path: PathBuf, message: String },
}

/// Errors of the FMU runtime.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    #[error(transparent)]
    Archive(#[from] ArchiveError),

    #[error(transparent)]
    Mapping(Box<MappingError>),

    #[error(transparent)]
    Runtime(#[from] RuntimeError),

    #[cfg(feature = "fmpy")]
    #[error(transparent)]
    Python(#[from] crate::fmpy::PythonError),

    /// The `fmpy` backend was asked for but the crate was built without the `fmpy` feature.
    #[error("the fmpy backend is not available: this build has no `fmpy` feature")]
    BackendUnavailable,
}

impl From<MappingError> for FmuError {
    fn from(e: MappingError) -> Self {
        FmuError::Mapping(Box::new(e))
    }
}

impl From<DescriptionError> for FmuError {
    fn from(e: DescriptionError) -> Self {
        FmuError::Archive(ArchiveError::Description(e))
    }
}

/// The error and its `source()` chain on one line, `: `-separated, causes already contained
/// in the text dropped (the same as the harness's CLI prints).
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        let m = c.to_string();
        if !s.contains(&m) {
            s.push_str(": ");
            s.push_str(&m);
        }
        cur = c.source();
    }
    s.replace('\n', " ")
}
