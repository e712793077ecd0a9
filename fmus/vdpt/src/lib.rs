//! VD&PT: a longitudinal vehicle-dynamics and powertrain model of a midsize sedan (2.5 L gasoline,
//! 8-speed automatic), usable as a plain Rust struct ([`VehicleModel`]) and exported as an
//! FMI 2.0 Co-Simulation FMU (the `fmi2` module, C symbols `fmi2…`).
//!
//! The vehicle is described by a folder (`vehicle.toml` + CSV tables) that becomes the FMU's
//! `resources/`; see fmus/vdpt/README.md for equations, data sources and calibration.

pub mod csv_table;
pub mod cycle;
pub mod driveline;
pub mod engine;
pub mod engine_map_construction;
pub mod error;
pub mod fmi2;
pub mod model;
pub mod model_description;
pub mod parameters;
pub mod road_load;
pub mod shift_schedule;
pub mod spec;
pub mod table;
pub mod torque_converter;
pub mod variables;
pub mod vehicle_data;

pub use error::{ModelError, VehicleDataError};
pub use model::{INTERNAL_STEP_S, Inputs, Outputs, VehicleModel};
pub use parameters::Parameters;
pub use vehicle_data::VehicleData;

/// The FMU's model identifier (name of the shared library and of the `.fmu`).
pub const MODEL_IDENTIFIER: &str = "vdpt";

/// The bundled vehicle folder in the source tree (`fmus/vdpt/vehicles/sedan`).
pub fn bundled_vehicle_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/sedan")
}
