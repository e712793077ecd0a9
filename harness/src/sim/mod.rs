//! The co-simulation: the master loop over the vehicle FMU, the planner and the traffic world,
//! with the ego's lateral kinematics, the safety monitor and the MCAP channels.

pub mod actuator;
pub mod by_kind;
pub mod ego_json;
pub mod events;
pub mod invariants;
pub mod lateral;
pub mod master;
pub mod messages;
pub mod observe;
pub mod odometer;
pub mod oriented_box;
pub mod params;
pub mod pose;
pub mod safety;
pub mod scene_json;
pub mod traffic_snapshot;

pub use master::{CoSimulation, RunError, RunFigures};
pub use params::CoSimParams;
