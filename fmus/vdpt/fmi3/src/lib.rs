//! The VD&PT model ([`vdpt::VehicleModel`]) exported as an FMI 3.0 Co-Simulation FMU: the C types
//! ([`types`]), one instance with its state machine and logging ([`instance`]), the 3.0
//! `modelDescription.xml` generated from vdpt's one variable table ([`model_description`]), and
//! the exported `fmi3…` C functions (`export`).
//!
//! A separate cdylib from `vdpt` (whose binary exports the `fmi2…` API): the 2.0 FMU's binary is
//! then not touched by the 3.0 export and stays byte-identical. Nothing here knows physics.

mod export;
pub mod instance;
pub mod model_description;
pub mod types;

pub use export::*;
