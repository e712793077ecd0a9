//! The FMU layer of the harness: the [`fmu_runtime`] crate (archive checks, model description,
//! mapping, the [`VehicleModel`] trait, the `native` and `fmpy` backends, the Model Exchange
//! integrator), re-exported under the harness's old paths, plus what is the harness's own: the
//! bundled FMU's mapping and location ([`locate`]), the pedal driver for pedal-input FMUs, and
//! the `--backend` command-line parser.
//!
//! ```no_run
//! use multicruise::fmu::{self, Backend, ModelStart, Signal, VehicleModel};
//! let path = fmu::locate::bundled_fmu()?;
//! let mut m = fmu::open(&path, &fmu::bundled_mapping(), Backend::Native, &ModelStart::default())?;
//! m.set_input(Signal::AccelDemand, 1.0)?;
//! m.do_step(0.0, 0.01)?;
//! println!("{} m/s", m.output(Signal::VehicleSpeed)?);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod locate;
pub mod pedal_driver;

pub use fmu_runtime::fmpy::venv;
pub use fmu_runtime::{Backend, MappingError};
pub use fmu_runtime::{
    FmiStatus, FmuArchive, FmuError, FmuIdentity, FmuModel, InterfaceKind, InterfaceType, Mapping,
    ModelStart, ResolvedMapping, RuntimeOptions, Signal, VehicleModel, open, open_with,
};
pub use fmu_runtime::{
    archive, description, error, fmpy, integrator, mapping, model, native, signal, slave, units,
};

/// The built-in mapping of the bundled VD&PT FMU (`harness/data/vdpt.map.toml`, compiled in).
pub const BUNDLED_MAPPING_TOML: &str = include_str!("../../data/vdpt.map.toml");

/// The bundled FMU's mapping.
pub fn bundled_mapping() -> Mapping {
    Mapping::parse(
        BUNDLED_MAPPING_TOML,
        "harness/data/vdpt.map.toml (built in)",
    )
    .expect("the built-in mapping is valid (unit-tested)")
}

/// The clap value parser of `--backend`: the runtime's [`Backend::ALL`] names, with help.
pub fn backend_value_parser() -> impl clap::builder::TypedValueParser<Value = Backend> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new(Backend::ALL.map(|b| PossibleValue::new(b.as_str()).help(b.help())))
        .map(|s| s.parse::<Backend>().expect("only the listed names pass"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_mapping_parses() {
        let m = bundled_mapping();
        assert_eq!(m.interface, InterfaceKind::Acceleration);
        assert!(m.signals.contains_key(&Signal::FuelRate));
    }
}
