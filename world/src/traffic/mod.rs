//! Traffic models: IDM car-following, MOBIL lane changes, vehicles, presets, parameters.

pub mod idm;
pub mod merge;
pub mod mobil;
pub mod noise;
mod params;
pub mod power;
mod preset;
mod vehicle;

pub use idm::IdmParams;
pub use merge::RampMergeParams;
pub use mobil::MobilParams;
pub use noise::DriverNoiseParams;
pub use params::TrafficParams;
pub use power::TruckPowerParams;
pub use preset::{
    CarIdmOverride, MAX_PRESETS_FILE_BYTES, Spacing, TrafficPreset, TrafficPresets, UnknownPreset,
};
pub use vehicle::{LaneChange, Neighbour, Vehicle, VehicleId, VehicleView};
