//! FMI 2.0 Co-Simulation export of the model: the C types ([`types`]), one FMU instance with its
//! state machine and logging ([`instance`]), and the exported `fmi2…` C functions (`export`).
//!
//! Nothing here knows physics: it maps value references (from [`crate::variables`]) onto the
//! [`crate::VehicleModel`] and guards the C boundary (null pointers, state machine, panics).

mod export;
pub mod instance;
pub mod resource_uri;
pub mod types;

pub use export::*;
