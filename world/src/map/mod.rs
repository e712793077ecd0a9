//! Maps: the route the ego drives, as ordered segments along one longitudinal coordinate `s` \[m\].
//!
//! Files are TOML with units in the field names (see `maps/README.md`); [`Map`] holds the checked
//! contents in SI units. Lane 0 is the rightmost lane. Lanes of consecutive segments are aligned at
//! the right edge: lane `i` of one segment continues as lane `i` of the next if that has it.

mod cell_index;
pub(crate) use cell_index::CellIndex;
mod error;
pub(crate) mod file;
mod lanes;
mod load;
pub use error::read_limited;
pub use load::{
    CAR_LENGTH_M, CAR_WIDTH_M, MAX_MAP_FILE_BYTES, MAX_SCRIPTED, MAX_SEGMENTS, MAX_SLOWDOWNS,
    TRUCK_LENGTH_M, TRUCK_WIDTH_M,
};
mod profile;
mod road;
mod script;
mod signal;
mod slowdown;

pub use error::MapError;
pub use file::{SegmentKind, VehicleKind};
pub use lanes::{LaneEnd, LaneInterval, NavDeadline};
pub use profile::Profile;
pub use road::{RoadPoint, RoadSample, SignalAhead};
pub use script::{
    BrakingEvent, BrakingTrigger, MAX_AMPLITUDE_MPS, MapOverrideError, OscillationShape,
    SpeedOscillation, random_offset_mps, sine_offset_mps,
};
pub use signal::{Signal, SignalPlan, SignalState};
pub use slowdown::{LaneSlowdown, anticipated_cap_mps};

use serde::Serialize;

/// Default lane width \[m\] when the file gives none.
pub const DEFAULT_LANE_WIDTH_M: f64 = 3.5;

/// One segment of the route.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Position in the route (0 = first).
    pub index: usize,
    /// Kind of road.
    pub kind: SegmentKind,
    /// Name from the file, or `segment\[i\]`.
    pub name: String,
    /// Start along the route \[m\].
    pub start_m: f64,
    /// End along the route \[m\] (start of the next segment).
    pub end_m: f64,
    /// Number of lanes (lane 0 rightmost).
    pub lanes: u8,
    /// Speed limit [m/s].
    pub speed_limit_mps: f64,
    /// Grade \[rad\] over segment-relative distance \[m\] (positive uphill).
    pub grade_rad: Profile,
    /// Signed curvature [1/m] over segment-relative distance \[m\] (positive turning left).
    pub curvature_1pm: Profile,
    /// Highway exits the route does not take (traffic in lane 0 may leave there).
    pub exits: Vec<Exit>,
}

impl Segment {
    /// Length \[m\].
    pub fn length_m(&self) -> f64 {
        self.end_m - self.start_m
    }
}

/// An exit from a highway segment that the route passes by.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Exit {
    /// Name from the file, or `segment\[i\].exit\[j\]`.
    pub name: String,
    /// Position of the diverge along the route \[m\].
    pub at_m: f64,
    /// Share of the traffic in lane 0 that leaves here (0–1).
    pub exit_share: f64,
}

/// A scripted vehicle: drives a fixed or time-scheduled speed in one lane (never changes lanes),
/// but still keeps its distance from a leader and stops at red signals.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptedVehicle {
    /// Name from the file, or `scripted\[i\]`.
    pub name: String,
    /// Car or truck.
    pub kind: VehicleKind,
    /// Lane (0 = rightmost).
    pub lane: u8,
    /// Front-bumper position at t = 0 \[m\].
    pub start_s_m: f64,
    /// Speed schedule: (t \[s\], v [m/s]) breakpoints, piecewise linear, held after the last.
    pub schedule: Profile,
    /// Length \[m\].
    pub length_m: f64,
    /// Width \[m\].
    pub width_m: f64,
    /// Speed oscillation around the schedule (opt-in; `None` = the schedule alone).
    pub oscillation: Option<SpeedOscillation>,
    /// Braking events, in file order (each starts after the previous one is over).
    pub braking: Vec<BrakingEvent>,
}

/// Where and how the ego starts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EgoStart {
    /// Front-bumper position \[m\].
    pub s_m: f64,
    /// Lane.
    pub lane: u8,
    /// Speed [m/s].
    pub speed_mps: f64,
}

/// A checked map in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Map {
    /// Short name (`simple`, `map_a`, …).
    pub name: String,
    /// Free text from the file.
    pub description: String,
    /// Whether the file declares itself synthetic.
    pub synthetic: bool,
    /// Lane width \[m\].
    pub lane_width_m: f64,
    /// Whether the traffic preset's background traffic is generated on this map (the simple
    /// scenario has only its scripted vehicle).
    pub background_traffic: bool,
    /// Ego start.
    pub ego_start: EgoStart,
    /// Segments in route order; contiguous, starting at s = 0.
    pub segments: Vec<Segment>,
    /// All signals, ordered by stop-line position.
    pub signals: Vec<Signal>,
    /// Scripted vehicles.
    pub scripted: Vec<ScriptedVehicle>,
    /// Lane-specific slowdowns (opt-in; empty = none).
    pub lane_slowdowns: Vec<LaneSlowdown>,
    /// Per lane, the stretches of the route where it exists, ordered by position.
    pub(crate) lane_intervals: Vec<Vec<LaneInterval>>,
}

impl Map {
    /// Total route length \[m\]: the ego's destination.
    pub fn length_m(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.end_m)
    }

    /// Largest lane count over the route.
    pub fn max_lanes(&self) -> u8 {
        self.segments.iter().map(|s| s.lanes).max().unwrap_or(0)
    }

    /// Index of the segment containing `s` (clamped to the route).
    pub fn segment_index_at(&self, s: f64) -> usize {
        let i = self.segments.partition_point(|seg| seg.end_m <= s);
        i.min(self.segments.len() - 1)
    }

    /// The segment containing `s` (clamped to the route).
    pub fn segment_at(&self, s: f64) -> &Segment {
        &self.segments[self.segment_index_at(s)]
    }

    /// Total length of segments of `kind` \[m\].
    pub fn length_of_kind_m(&self, kind: SegmentKind) -> f64 {
        self.segments
            .iter()
            .filter(|s| s.kind == kind)
            .map(Segment::length_m)
            .sum()
    }
}

/// A semantic checker for another file format of this crate (traffic presets).
pub(crate) fn error_checker(file: &std::path::Path) -> error::Checker<'_> {
    error::Checker { file }
}
