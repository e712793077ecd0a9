//! `multicruise cycle`: a speed trace driven through a vehicle FMU by a speed-following driver,
//! with fuel economy and EPA trace-tolerance figures.

pub mod driver;
pub mod error;
pub mod run;
pub mod trace;

pub use driver::SpeedFollowerParams;
pub use error::CycleError;
pub use run::{CycleParams, CycleRun, CycleSummary, run_cycle, run_cycle_streaming};
pub use trace::SpeedTrace;
