//! What the planner sees every tick (the harness builds it every 100 ms).
//!
//! # Conventions
//! - Distances along the route `s` [m] share one coordinate: the ego's `s_m` is its **front
//!   bumper**; road-preview points, stop lines and the navigation deadline are in the same `s`.
//! - Lanes are indexed from the right: 0 is the rightmost lane.
//! - Neighbours are described per lane relative to the ego: `current_lane`, `left_lane`
//!   (index + 1), `right_lane` (index − 1). A lane that does not exist beside the ego is `None`.
//! - Gaps are bumper to bumper: a lead's gap is from the ego's front bumper to the lead's rear
//!   bumper, a rear vehicle's gap from its front bumper to the ego's rear bumper. A vehicle
//!   that overlaps the ego longitudinally (alongside, in an adjacent lane) is reported as `lead`
//!   if its centre is ahead of the ego's centre, otherwise as `rear`, with a **negative** gap.
//! - During a lane change the harness keeps `ego.lane` at the origin lane until the planner's
//!   decision reports the change completed (the planner accepts either convention: it looks
//!   lanes up by absolute index).

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// One planner input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Simulation time [s].
    pub time_s: f64,
    /// The ego vehicle.
    pub ego: EgoState,
    /// Number of lanes at the ego's position [-].
    pub lane_count: usize,
    /// The ego's lane (`ego.lane`).
    pub current_lane: LaneObservation,
    /// The lane to the left (`ego.lane + 1`), `None` if there is none.
    pub left_lane: Option<LaneObservation>,
    /// The lane to the right (`ego.lane − 1`), `None` if there is none.
    pub right_lane: Option<LaneObservation>,
    /// Road ahead: at least one point; ascending `s_m`, starting at or before the ego.
    pub road_preview: Vec<PreviewPoint>,
    /// Traffic signals ahead (stop lines), any order.
    pub signals: Vec<SignalObservation>,
    /// The next navigation deadline, `None` when the route needs no particular lane.
    pub navigation: Option<NavigationGoal>,
    /// The kind of road the ego is on (discretionary changes only on highways unless
    /// `lane_selection.discretionary_on_arterials`); absent in serialised input = highway.
    #[serde(default)]
    pub road_kind: RoadKind,
}

/// The kind of road segment at the ego.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoadKind {
    /// Controlled-access highway (the paper's setting for discretionary changes).
    #[default]
    Highway,
    /// Urban or suburban road with intersections.
    Arterial,
    /// On- or off-ramp.
    Ramp,
}

impl RoadKind {
    /// The name used in serialised observations.
    pub fn as_str(self) -> &'static str {
        match self {
            RoadKind::Highway => "highway",
            RoadKind::Arterial => "arterial",
            RoadKind::Ramp => "ramp",
        }
    }
}

/// The ego vehicle's state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EgoState {
    /// Front-bumper position along the route [m].
    pub s_m: f64,
    /// Speed [m/s], ≥ 0.
    pub v_mps: f64,
    /// Longitudinal acceleration [m/s²] (measured, as achieved by the vehicle).
    pub a_mps2: f64,
    /// Lane index (0 = rightmost).
    pub lane: usize,
    /// Vehicle length [m].
    pub length_m: f64,
}

/// Traffic in one lane near the ego.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LaneObservation {
    /// Whether the ego may enter this lane for the next stretch (it exists and continues, no
    /// barrier or solid line). Meaningless for the current lane.
    pub enterable: bool,
    /// Nearest vehicle ahead within sensor range, if any.
    pub lead: Option<VehicleObservation>,
    /// Nearest vehicle behind within sensor range, if any.
    pub rear: Option<VehicleObservation>,
}

impl LaneObservation {
    /// An enterable lane with no vehicles in sensor range.
    pub const EMPTY: LaneObservation = LaneObservation {
        enterable: true,
        lead: None,
        rear: None,
    };
}

/// Another vehicle relative to the ego.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VehicleObservation {
    /// Bumper-to-bumper gap [m] (negative when overlapping the ego longitudinally).
    pub gap_m: f64,
    /// Speed [m/s].
    pub v_mps: f64,
    /// Acceleration [m/s²].
    pub a_mps2: f64,
    /// Length [m].
    pub length_m: f64,
}

/// The road at one point ahead. Between points, curvature and grade are interpolated linearly
/// and the speed limit is the lower of the two neighbouring points' limits (a limit change
/// takes effect at the earlier point); beyond the last point its values hold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PreviewPoint {
    /// Position along the route [m].
    pub s_m: f64,
    /// Speed limit [m/s], > 0.
    pub speed_limit_mps: f64,
    /// Path curvature κ [1/m] (sign = direction; only |κ| matters here).
    pub curvature_per_m: f64,
    /// Road grade θ [rad], positive uphill.
    pub grade_rad: f64,
}

/// Signal state at a stop line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SignalState {
    /// Stop.
    Red,
    /// Stop if able to stop comfortably.
    Yellow,
    /// Go.
    Green,
}

/// A signalised stop line ahead.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SignalObservation {
    /// Stop-line position along the route [m].
    pub stop_line_s_m: f64,
    /// Current state.
    pub state: SignalState,
    /// Time until the state next changes [s].
    pub time_to_change_s: f64,
}

/// Where the route needs the ego to be.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NavigationGoal {
    /// `D_NAV`: distance from the ego to the navigation deadline (exit, lane end) [m].
    pub distance_m: f64,
    /// The lane the route needs at the deadline (0 = rightmost).
    pub lane: usize,
}

/// Which way a lane lies from the ego.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LaneRole {
    /// `ego.lane − 1`.
    Right,
    /// `ego.lane`.
    Current,
    /// `ego.lane + 1`.
    Left,
}

/// An observation that cannot be planned on.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid observation: {field} = {value}: {allowed}")]
pub struct ObservationError {
    /// The offending field.
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// What is allowed.
    pub allowed: &'static str,
}

impl Observation {
    /// The observation of the lane with absolute index `lane`, if it is the current lane or
    /// beside it.
    pub fn lane(&self, lane: usize) -> Option<&LaneObservation> {
        let e = self.ego.lane;
        if lane == e {
            Some(&self.current_lane)
        } else if lane == e + 1 {
            self.left_lane.as_ref()
        } else if lane + 1 == e {
            self.right_lane.as_ref()
        } else {
            None
        }
    }

    /// Absolute lane index of a role, if that lane exists.
    pub fn lane_index(&self, role: LaneRole) -> Option<usize> {
        match role {
            LaneRole::Current => Some(self.ego.lane),
            LaneRole::Left => self.left_lane.map(|_| self.ego.lane + 1),
            LaneRole::Right => self.right_lane.and(self.ego.lane.checked_sub(1)),
        }
    }

    /// Checks finiteness and ranges; the planner refuses (falls back on) anything else.
    pub fn validate(&self) -> Result<(), ObservationError> {
        fn check(
            field: &'static str,
            value: f64,
            ok: bool,
            allowed: &'static str,
        ) -> Result<(), ObservationError> {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(ObservationError {
                    field,
                    value,
                    allowed,
                })
            }
        }
        check("time_s", self.time_s, true, "must be finite")?;
        let e = &self.ego;
        check("ego.s_m", e.s_m, true, "must be finite")?;
        check("ego.v_mps", e.v_mps, e.v_mps >= 0.0, "must be ≥ 0 m/s")?;
        check("ego.a_mps2", e.a_mps2, true, "must be finite")?;
        check(
            "ego.length_m",
            e.length_m,
            e.length_m > 0.0,
            "must be > 0 m",
        )?;
        check(
            "lane_count",
            self.lane_count as f64,
            self.lane_count >= 1 && e.lane < self.lane_count,
            "must be ≥ 1 and > ego.lane",
        )?;
        check(
            "left_lane",
            self.left_lane.is_some() as u8 as f64,
            self.left_lane.is_none() || e.lane + 1 < self.lane_count,
            "a left lane needs ego.lane + 1 < lane_count",
        )?;
        check(
            "right_lane",
            self.right_lane.is_some() as u8 as f64,
            self.right_lane.is_none() || e.lane >= 1,
            "a right lane needs ego.lane ≥ 1",
        )?;
        for lane in [
            Some(&self.current_lane),
            self.left_lane.as_ref(),
            self.right_lane.as_ref(),
        ]
        .into_iter()
        .flatten()
        {
            for v in [lane.lead, lane.rear].into_iter().flatten() {
                check("vehicle.gap_m", v.gap_m, true, "must be finite")?;
                check("vehicle.v_mps", v.v_mps, v.v_mps >= 0.0, "must be ≥ 0 m/s")?;
                check("vehicle.a_mps2", v.a_mps2, true, "must be finite")?;
                check(
                    "vehicle.length_m",
                    v.length_m,
                    v.length_m > 0.0,
                    "must be > 0 m",
                )?;
            }
        }
        check(
            "road_preview.len",
            self.road_preview.len() as f64,
            !self.road_preview.is_empty(),
            "needs at least one point",
        )?;
        let mut last = f64::NEG_INFINITY;
        for p in &self.road_preview {
            check(
                "road_preview.s_m",
                p.s_m,
                p.s_m >= last,
                "must be finite and ascending",
            )?;
            last = p.s_m;
            check(
                "road_preview.speed_limit_mps",
                p.speed_limit_mps,
                p.speed_limit_mps > 0.0,
                "must be > 0 m/s",
            )?;
            check(
                "road_preview.curvature_per_m",
                p.curvature_per_m,
                true,
                "must be finite",
            )?;
            check(
                "road_preview.grade_rad",
                p.grade_rad,
                p.grade_rad.abs() < 0.5,
                "must be within ±0.5 rad",
            )?;
        }
        for sig in &self.signals {
            check(
                "signals.stop_line_s_m",
                sig.stop_line_s_m,
                true,
                "must be finite",
            )?;
            check(
                "signals.time_to_change_s",
                sig.time_to_change_s,
                sig.time_to_change_s >= 0.0,
                "must be ≥ 0 s",
            )?;
        }
        if let Some(n) = &self.navigation {
            // `lane` is not checked against `lane_count`: the road may widen before the deadline.
            check(
                "navigation.distance_m",
                n.distance_m,
                true,
                "must be finite",
            )?;
        }
        Ok(())
    }
}
