//! The value-reference-level interface each backend implements: one FMI 2.0 Co-Simulation
//! slave, called with the same doubles whatever the backend, so that results are bit-identical.

use super::error::{FmiStatus, FmuError};

/// A failed backend call.
#[derive(Debug)]
pub enum SlaveError {
    /// The FMI function `call` returned a failure status.
    Status {
        call: &'static str,
        status: FmiStatus,
    },
    /// Anything else (Python exception, loading error), already described.
    Other(FmuError),
}

impl From<FmuError> for SlaveError {
    fn from(e: FmuError) -> Self {
        SlaveError::Other(e)
    }
}

pub type SlaveResult<T = ()> = Result<T, SlaveError>;

/// One instantiated FMI 2.0 Co-Simulation slave.
pub trait FmuSlave {
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult;
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> SlaveResult;
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult;
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> SlaveResult;
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> SlaveResult;
    /// `fmi2SetupExperiment` (no tolerance, no stop time) + `fmi2EnterInitializationMode`.
    fn enter_initialization(&mut self, start_time_s: f64) -> SlaveResult;
    fn exit_initialization(&mut self) -> SlaveResult;
    fn do_step(&mut self, time_s: f64, step_s: f64) -> SlaveResult;
    fn terminate(&mut self) -> SlaveResult;
    /// The FMU's logger lines captured so far (most recent last).
    fn log_lines(&self) -> Vec<String>;
}
