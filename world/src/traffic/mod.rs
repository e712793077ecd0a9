//! Traffic models: IDM car-following, MOBIL lane changes, vehicles, presets, parameters.

pub mod idm;
pub mod mobil;
mod params;
mod preset;
mod vehicle;

pub use idm::IdmParams;
pub use mobil::MobilParams;
pub use params::TrafficParams;
pub use preset::{Spacing, TrafficPreset, TrafficPresets, UnknownPreset};
pub use vehicle::{LaneChange, Neighbour, Vehicle, VehicleId, VehicleView};
