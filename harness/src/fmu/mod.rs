//! The FMU runtime: safe opening of `.fmu` files, their model description, the signal mapping,
//! two interchangeable backends (`native` through the `fmi` crate, `fmpy` through pyo3) behind
//! one [`VehicleModel`] trait, the pedal driver for pedal-input FMUs, and locating the bundled
//! FMU.
//!
//! ```no_run
//! use multicruise::fmu::{self, Backend, Mapping, ModelStart, Signal, VehicleModel};
//! let path = fmu::locate::bundled_fmu()?;
//! let mut m = fmu::open(&path, &Mapping::bundled(), Backend::Native, &ModelStart::default())?;
//! m.set_input(Signal::AccelDemand, 1.0)?;
//! m.do_step(0.0, 0.01)?;
//! println!("{} m/s", m.output(Signal::VehicleSpeed)?);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod archive;
pub mod description;
pub mod error;
pub mod fmpy;
pub mod locate;
pub mod mapping;
pub mod model;
pub mod native;
mod native_log;
pub mod pedal_driver;
pub mod signal;
pub mod slave;
pub mod units;
pub mod venv;

use std::path::Path;

pub use archive::FmuArchive;
pub use error::{FmiStatus, FmuError};
pub use mapping::{InterfaceKind, Mapping, ResolvedMapping};
pub use model::{Backend, FmuIdentity, FmuModel, ModelStart, VehicleModel};
pub use signal::Signal;

/// Opens, checks, maps and instantiates the FMU at `path`.
pub fn open(
    path: &Path,
    mapping: &Mapping,
    backend: Backend,
    start: &ModelStart,
) -> Result<FmuModel, FmuError> {
    let archive = FmuArchive::open(path)?;
    archive.require_cosimulation_binary()?;
    let resolved = mapping.resolve(&archive.description, path)?;
    FmuModel::instantiate(&archive, resolved, backend, start)
}
