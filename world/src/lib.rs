//! # multicruise-world
//!
//! The world the MultiCruise ego drives in: a route map (ordered arterial, ramp and highway
//! segments with lanes, speed limits, grade and curvature profiles, fixed-time signals, exits and
//! scripted vehicles) loaded from TOML, and microscopic traffic on it (IDM car-following, MOBIL
//! lane changes, inflow at the preset density, outflow at exits and the end), stepped at a fixed
//! step and deterministic for a seed. The co-simulation master inserts the ego each step; traffic
//! follows and yields to it but never moves it.
//!
//! Conventions: SI units inside (m, s, m/s, m/s², rad, 1/m); one longitudinal coordinate `s` \[m\]
//! along the route; lane 0 is the rightmost; a vehicle's `s` is its front bumper.
//!
//! ```no_run
//! use multicruise_world::{Ego, Map, TrafficPresets, World};
//! let map = Map::load("maps/map_a.toml")?;
//! let preset = TrafficPresets::load("maps/traffic.toml")?.get("moderate")?;
//! let mut world = World::new(&map, &preset, 42);
//! let ego = Ego { s_m: 0.0, v_mps: 20.0, a_mps2: 0.0, lane: 0, target_lane: None, length_m: 4.9, width_m: 1.84 };
//! world.step(0.1, Some(&ego))?;
//! let lead = world.ahead(ego.lane, ego.s_m, 250.0).first().copied();
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod ego;
mod geometry;
pub mod map;
mod rng;
pub mod traffic;
pub mod units;
mod world;

pub use ego::Ego;
pub use geometry::BoundingBox;
pub use map::{Map, MapError, MapOverrideError, SegmentKind, VehicleKind};
pub use rng::Rng;
pub use traffic::{TrafficParams, TrafficPreset, TrafficPresets};
pub use world::{
    DEFAULT_STEP_S, MAX_WINDOW_M, Sink, Source, SourceKind, SpawnSpec, TrafficExtremes,
    TrafficWindow, World, WorldError, WorldStats,
};
