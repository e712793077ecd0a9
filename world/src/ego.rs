//! The ego vehicle as the master hands it to the world each step.

use serde::Serialize;

/// The ego's state. Traffic follows it and yields to it, but never moves it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ego {
    /// Front-bumper position along the route \[m\].
    pub s_m: f64,
    /// Speed [m/s].
    pub v_mps: f64,
    /// Acceleration [m/s²].
    pub a_mps2: f64,
    /// Lane it is in (during a lane change: the lane it is leaving).
    pub lane: u8,
    /// During a lane change, the lane it is entering: it then occupies both.
    pub target_lane: Option<u8>,
    /// Length \[m\].
    pub length_m: f64,
    /// Width \[m\].
    pub width_m: f64,
}

impl Ego {
    /// Rear-bumper position \[m\].
    pub fn rear_m(&self) -> f64 {
        self.s_m - self.length_m
    }

    /// Whether the ego occupies `lane` (its lane, or the target lane during a change).
    pub fn occupies(&self, lane: u8) -> bool {
        self.lane == lane || self.target_lane == Some(lane)
    }
}
