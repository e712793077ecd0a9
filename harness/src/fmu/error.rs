//! The FMU layer's error type: archive, model description, mapping and runtime faults.
//!
//! Every message names the file (or the FMU call and the simulation time) and the problem, so
//! that the one-line cause chain printed by the binary is enough to act on.

use std::path::PathBuf;

/// Where an FMU status came from (the FMI function) and what it was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiStatus {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
    /// A return code outside the FMI 2.0 enumeration.
    Illegal(i32),
}

impl FmiStatus {
    /// From an `fmi2Status` code.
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

    /// `true` for the statuses after which the harness stops (FMI 2.0: Discard, Error, Fatal;
    /// Pending is not supported: the harness never asks for asynchronous steps).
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

/// Errors of the FMU layer.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    #[error("cannot read FMU {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    #[error("{path} is not an FMU: not a zip archive ({source})")]
    NotAZip {
        path: PathBuf,
        #[source]
        source: zip::result::ZipError,
    },

    #[error("{path} is not an FMU: corrupt zip entry {entry:?} ({detail})")]
    CorruptEntry {
        path: PathBuf,
        entry: String,
        detail: String,
    },

    #[error("{path} is not an FMU: it has no modelDescription.xml at the top level of the archive")]
    MissingModelDescription { path: PathBuf },

    #[error(
        "{path}: zip entry {entry:?} would be extracted outside the extraction folder \
         (absolute path or `..`); refusing the FMU"
    )]
    ZipSlip { path: PathBuf, entry: String },

    #[error("{path}: zip entry {entry:?} is a symbolic link; FMUs may not contain links")]
    SymlinkEntry { path: PathBuf, entry: String },

    #[error(
        "{path}: uncompressed size {bytes} bytes exceeds the limit of {limit} bytes \
         (zip bomb or absurd FMU); refusing the FMU"
    )]
    TooLarge {
        path: PathBuf,
        bytes: u64,
        limit: u64,
    },

    #[error("{path}: {entries} zip entries exceed the limit of {limit}; refusing the FMU")]
    TooManyEntries {
        path: PathBuf,
        entries: usize,
        limit: usize,
    },

    #[error("{path}: cannot extract to {dir}: {source}")]
    Extract {
        path: PathBuf,
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },

    #[error(
        "{path}: modelDescription.xml is malformed XML at line {line}, column {column}: {message}"
    )]
    MalformedXml {
        path: PathBuf,
        line: u32,
        column: u32,
        message: String,
    },

    #[error("{path}: invalid modelDescription.xml: {message}")]
    InvalidModelDescription { path: PathBuf, message: String },

    #[error("{path}: FMI version {version:?} is not supported (supported: FMI 2.0 Co-Simulation)")]
    UnsupportedFmiVersion { path: PathBuf, version: String },

    #[error(
        "{path}: the FMU has no Co-Simulation interface (it offers {offered}); \
         the harness runs FMI 2.0 Co-Simulation FMUs"
    )]
    NoCoSimulation { path: PathBuf, offered: String },

    #[error(
        "{path}: no binary for this platform: expected {expected} in the archive; \
         the FMU has binaries for: {available}"
    )]
    NoBinary {
        path: PathBuf,
        expected: String,
        available: String,
    },

    #[error("{path}: cannot load the FMU binary: {message}")]
    Load { path: PathBuf, message: String },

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
         the harness requires finite outputs"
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

    /// Initialising the embedded interpreter failed (message complete, remembered per process).
    #[error("{0}")]
    PythonInit(String),

    #[error("fmpy backend: {context}: {message}")]
    Python { context: String, message: String },

    #[error(
        "fmpy backend: no Python virtual environment with FMPy found (searched: {searched}); \
         run scripts/setup, or set MULTICRUISE_VENV to the venv folder"
    )]
    VenvNotFound { searched: String },

    #[error(transparent)]
    Mapping(Box<super::mapping::MappingError>),
}

impl From<super::mapping::MappingError> for FmuError {
    fn from(e: super::mapping::MappingError) -> Self {
        FmuError::Mapping(Box::new(e))
    }
}
