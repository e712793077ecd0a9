//! `multicruise`: the MultiCruise vehicle-in-the-loop co-simulation harness.
//!
//! This crate holds the FMU runtime ([`fmu`]), the drive-cycle runner ([`cycle`]), the
//! co-simulation master ([`sim`]) and one scenario run ([`scenario`]), the MCAP recorder
//! ([`recorder`]), the fuel-table calibration ([`calibrate`]) and the command line ([`cli`]);
//! the binary `multicruise` is a thin wrapper over [`cli::run`].

pub mod calibrate;
pub mod check;
pub mod cli;
pub mod cycle;
pub mod fmu;
pub mod info;
pub mod recorder;
pub mod regress;
pub mod report;
pub mod scenario;
pub mod sim;
pub mod suite;
pub mod supervise;
