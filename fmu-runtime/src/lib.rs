//! `fmu-runtime`: running FMUs as stepped models, the way rust-fmi splits schema / import /
//! simulation:
//! - [`archive`]: safe opening of `.fmu` files (zip-slip, links, sizes) and the choice of the
//!   interface to run; [`description`]: the model description, read the same way for every
//!   backend;
//! - [`mapping`], [`signal`], [`units`]: binding named signals (SI) to FMU variables;
//! - [`model`]: the [`VehicleModel`] trait and [`FmuModel`], over two interchangeable backends,
//!   [`native`] (the `fmi` crate) and, with the `fmpy` feature, `fmpy` (FMPy 0.3.32 through
//!   pyo3);
//! - [`integrator`]: the fixed-step RK4 integrator with event handling that runs Model Exchange
//!   FMUs, the same Rust code for both backends.
//!
//! Supported: FMI 2.0 and 3.0, Co-Simulation and Model Exchange. Refused with a message naming
//! the FMU: FMI 1.0, Scheduled Execution, FMI 3.0 clocks.
//!
//! ```no_run
//! use fmu_runtime::{Backend, Mapping, ModelStart, Signal, VehicleModel};
//! let mapping = Mapping::load("vehicle.map.toml".as_ref())?;
//! let mut m = fmu_runtime::open("vehicle.fmu".as_ref(), &mapping, Backend::Native, &ModelStart::default())?;
//! m.set_input(Signal::AccelDemand, 1.0)?;
//! m.do_step(0.0, 0.01)?;
//! println!("{} m/s", m.output(Signal::VehicleSpeed)?);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod archive;
pub mod description;
pub mod error;
#[cfg(feature = "fmpy")]
pub mod fmpy;
pub mod integrator;
pub mod mapping;
pub mod model;
pub mod native;
mod native_log;
pub mod native_symbols;
pub mod signal;
pub mod slave;
pub mod units;

use std::path::Path;

pub use archive::{FmuArchive, InterfaceType, RunnableInterface};
pub use error::{FmiStatus, FmuError, RuntimeError, error_chain};
pub use integrator::IntegratorParams;
pub use mapping::{InterfaceKind, Mapping, MappingError, ResolvedMapping};
pub use model::{Backend, FmuIdentity, FmuModel, ModelStart, RuntimeOptions, VehicleModel};
pub use signal::Signal;

/// Opens, checks, maps and instantiates the FMU at `path`.
pub fn open(
    path: &Path,
    mapping: &Mapping,
    backend: Backend,
    start: &ModelStart,
) -> Result<FmuModel, FmuError> {
    open_with(path, mapping, backend, start, &RuntimeOptions::default())
}

/// As [`open`], with explicit [`RuntimeOptions`] (interface choice, integrator settings).
pub fn open_with(
    path: &Path,
    mapping: &Mapping,
    backend: Backend,
    start: &ModelStart,
    options: &RuntimeOptions,
) -> Result<FmuModel, FmuError> {
    let archive = FmuArchive::open(path)?;
    archive.interface_of(options.interface)?;
    let resolved = mapping.resolve(&archive.description, path)?;
    FmuModel::instantiate_with(&archive, resolved, backend, start, options)
}
