//! Traffic vehicles.

use serde::Serialize;

use super::IdmParams;
use crate::map::VehicleKind;

/// Stable vehicle id (creation order; ids are never reused within a world).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub struct VehicleId(pub u32);

/// A lane change in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneChange {
    /// Lane left.
    pub from: u8,
    /// Lane entered (the vehicle's `lane` during the change).
    pub to: u8,
    /// Time since the change began \[s\].
    pub elapsed_s: f64,
}

/// A traffic vehicle. Position `s_m` is its front bumper.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    /// Id.
    pub id: VehicleId,
    /// Car or truck.
    pub kind: VehicleKind,
    /// Index of the scripted vehicle in the map, if scripted.
    pub scripted: Option<usize>,
    /// Front-bumper position \[m\].
    pub s_m: f64,
    /// Position at the start of the last step \[m\].
    pub prev_s_m: f64,
    /// Speed [m/s].
    pub v_mps: f64,
    /// Acceleration applied over the last step [m/s²].
    pub a_mps2: f64,
    /// Lane (during a change: the target lane).
    pub lane: u8,
    /// The lane change in progress, if any.
    pub lane_change: Option<LaneChange>,
    /// Length \[m\].
    pub length_m: f64,
    /// Width \[m\].
    pub width_m: f64,
    /// Driver's IDM parameters (`desired_speed_mps` unused: see `desired_speed_factor`).
    pub idm: IdmParams,
    /// `idm::braking_scale_mps2(&idm)` [m/s²], kept with the driver (set with `idm`, which
    /// never changes after the vehicle is made).
    pub idm_braking_scale_mps2: f64,
    /// Desired speed as a multiple of the speed limit.
    pub desired_speed_factor: f64,
    /// Top desired speed [m/s] whatever the limit (trucks), else infinite.
    pub max_speed_mps: f64,
    /// Time left before the next lane-change decision \[s\].
    pub cooldown_s: f64,
    /// Driver-noise acceleration perturbation [m/s²] (0 unless the preset has driver noise).
    pub noise_mps2: f64,
}

impl Vehicle {
    /// Rear-bumper position \[m\].
    pub fn rear_m(&self) -> f64 {
        self.s_m - self.length_m
    }
}

/// One vehicle as seen from outside (logging, collision checks).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VehicleView {
    /// Id.
    pub id: VehicleId,
    /// Car, truck.
    pub kind: VehicleKind,
    /// Whether it is a scripted vehicle from the map.
    pub scripted: bool,
    /// Lane (during a change: the target lane).
    pub lane: u8,
    /// Lane being left during a change.
    pub from_lane: Option<u8>,
    /// Front-bumper position \[m\].
    pub s_m: f64,
    /// Lateral position of the centre line from the right edge of lane 0 \[m\].
    pub lateral_m: f64,
    /// Speed [m/s].
    pub v_mps: f64,
    /// Acceleration [m/s²].
    pub a_mps2: f64,
    /// Length \[m\].
    pub length_m: f64,
    /// Width \[m\].
    pub width_m: f64,
}

impl VehicleView {
    /// Axis-aligned box in the route frame (s along the route, y from the right edge of lane 0).
    pub fn bounding_box(&self) -> crate::BoundingBox {
        crate::BoundingBox {
            s_min_m: self.s_m - self.length_m,
            s_max_m: self.s_m,
            y_min_m: self.lateral_m - 0.5 * self.width_m,
            y_max_m: self.lateral_m + 0.5 * self.width_m,
        }
    }
}

/// A neighbour of a query position in one lane.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Neighbour {
    /// Id.
    pub id: VehicleId,
    /// Car, truck.
    pub kind: VehicleKind,
    /// Bumper-to-bumper gap \[m\]; negative if it overlaps the query body longitudinally.
    pub gap_m: f64,
    /// Its front-bumper position \[m\].
    pub s_m: f64,
    /// Speed [m/s].
    pub v_mps: f64,
    /// Acceleration [m/s²].
    pub a_mps2: f64,
    /// Length \[m\].
    pub length_m: f64,
    /// Whether it is changing lanes (it then occupies both lanes).
    pub changing_lanes: bool,
}
