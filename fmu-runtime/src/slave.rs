//! The value-reference-level interfaces each backend implements, called with the same doubles
//! whatever the backend, so that results are bit-identical:
//! - [`Common`]: get/set, initialisation, termination, the FMU's log (FMI 2.0 and 3.0, CS and ME);
//! - [`FmuSlave`]: a Co-Simulation slave (`doStep`); a Model Exchange FMU becomes one through
//!   the runtime's integrator ([`crate::integrator::MeSlave`]);
//! - [`MeInstance`]: what a Model Exchange FMU supplies to that integrator (states, derivatives,
//!   event indicators and the event-mode calls).

use super::error::{FmiStatus, FmuError};

/// A failed backend call.
#[derive(Debug)]
pub enum SlaveError {
    /// The FMI function `call` returned a failure status.
    Status {
        call: &'static str,
        status: FmiStatus,
    },
    /// Anything else (Python exception, loading error, integrator fault), already described.
    Other(FmuError),
}

impl From<FmuError> for SlaveError {
    fn from(e: FmuError) -> Self {
        SlaveError::Other(e)
    }
}

pub type SlaveResult<T = ()> = Result<T, SlaveError>;

/// The calls common to every interface. FMI 3.0 names map onto these: `Real` is `Float64`,
/// `Integer` is `Int32`.
pub trait Common {
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult;
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> SlaveResult;
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult;
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> SlaveResult;
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> SlaveResult;
    /// FMI 2.0: `fmi2SetupExperiment` (no tolerance, no stop time) +
    /// `fmi2EnterInitializationMode`; FMI 3.0: `fmi3EnterInitializationMode` (the same).
    fn enter_initialization(&mut self, start_time_s: f64) -> SlaveResult;
    /// `ExitInitializationMode`.
    fn exit_initialization(&mut self) -> SlaveResult;
    fn terminate(&mut self) -> SlaveResult;
    /// The FMU's logger lines captured so far (most recent last).
    fn log_lines(&self) -> Vec<String>;
}

/// One instantiated Co-Simulation slave (or a Model Exchange FMU with the runtime's integrator).
pub trait FmuSlave: Common {
    fn do_step(&mut self, time_s: f64, step_s: f64) -> SlaveResult;
}

/// The result of an event update (`fmi2NewDiscreteStates` / `fmi3UpdateDiscreteStates`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventUpdate {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub values_of_continuous_states_changed: bool,
    pub next_event_time_s: Option<f64>,
}

/// The result of `CompletedIntegratorStep`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepEnd {
    pub enter_event_mode: bool,
    pub terminate_simulation: bool,
}

/// One instantiated Model Exchange FMU (FMI 2.0 or 3.0).
pub trait MeInstance: Common {
    fn set_time(&mut self, time_s: f64) -> SlaveResult;
    fn set_continuous_states(&mut self, x: &[f64]) -> SlaveResult;
    fn get_continuous_states(&mut self, x: &mut [f64]) -> SlaveResult;
    /// FMI 2.0 `fmi2GetDerivatives`, FMI 3.0 `fmi3GetContinuousStateDerivatives`.
    fn get_derivatives(&mut self, dx: &mut [f64]) -> SlaveResult;
    fn get_event_indicators(&mut self, z: &mut [f64]) -> SlaveResult;
    fn enter_event_mode(&mut self) -> SlaveResult;
    fn update_discrete_states(&mut self) -> SlaveResult<EventUpdate>;
    fn enter_continuous_time_mode(&mut self) -> SlaveResult;
    /// `CompletedIntegratorStep(noSetFMUStatePriorToCurrentPoint = true)`.
    fn completed_integrator_step(&mut self) -> SlaveResult<StepEnd>;
}
