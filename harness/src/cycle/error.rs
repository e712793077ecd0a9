//! The drive-cycle layer's error type.

use std::path::PathBuf;

use crate::fmu::FmuError;

#[derive(Debug, thiserror::Error)]
pub enum CycleError {
    #[error("cannot read speed trace {path}: {source}")]
    TraceIo {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("speed trace {path}, line {line}: {message}")]
    Trace {
        path: PathBuf,
        line: u64,
        message: String,
    },
    #[error("cannot write {path}: {message}")]
    Write { path: PathBuf, message: String },
    #[error(transparent)]
    Fmu(#[from] FmuError),
    /// An FMU output broke a plausibility check (the same as in a run).
    #[error(transparent)]
    Implausible(#[from] crate::sim::invariants::Violation),
    #[error("interrupted by {signal} at t = {time_s:.2} s")]
    Interrupted { signal: String, time_s: f64 },
}
