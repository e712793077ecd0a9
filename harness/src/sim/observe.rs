//! Observation building: what the ego's sensors, map and navigation tell the planner each tick.
//!
//! Perception is ideal within range: the nearest vehicle ahead and behind in the ego's lane and
//! in each adjacent lane within `sensor_ahead_m` / `sensor_behind_m`, the road preview over
//! `preview_m`, signals within `sensor_ahead_m`, and the next navigation deadline.

use multicruise_planner::observation::{
    EgoState, LaneObservation, NavigationGoal, Observation, PreviewPoint, RoadKind,
    SignalObservation, SignalState, VehicleObservation,
};
use multicruise_world::World;
use multicruise_world::map::SegmentKind;
use multicruise_world::map::SignalState as WorldSignal;
use multicruise_world::traffic::Neighbour;

use super::params::CoSimParams;

/// The ego as the master tracks it: longitudinal state from the FMU, lane from the planner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EgoKinematics {
    /// Front-bumper position along the route [m].
    pub s_m: f64,
    /// Speed [m/s].
    pub v_mps: f64,
    /// Acceleration [m/s²].
    pub a_mps2: f64,
    /// Lane (during a change: the origin lane).
    pub lane: u8,
    /// During a change: the lane being entered.
    pub target_lane: Option<u8>,
}

fn vehicle(n: &Neighbour) -> VehicleObservation {
    VehicleObservation {
        gap_m: n.gap_m,
        v_mps: n.v_mps.max(0.0),
        a_mps2: n.a_mps2,
        length_m: n.length_m,
    }
}

fn lane_observation(
    world: &World,
    ego: &EgoKinematics,
    lane: u8,
    p: &CoSimParams,
) -> LaneObservation {
    let map = world.map();
    // Enterable: the lane is there now and still there a lane-change length ahead.
    let lookahead_m = ego.s_m + ego.v_mps * p.lane_change_duration_s + p.ego_length_m;
    let enterable = map.lane_exists(lane, ego.s_m) && map.lane_exists(lane, lookahead_m);
    LaneObservation {
        enterable,
        lead: world
            .ahead(lane, ego.s_m, p.sensor_ahead_m)
            .first()
            .map(vehicle),
        rear: world
            .behind(lane, ego.s_m, p.ego_length_m, p.sensor_behind_m)
            .first()
            .map(vehicle),
    }
}

/// The planner's road kind of a map segment kind.
fn road_kind(kind: SegmentKind) -> RoadKind {
    match kind {
        SegmentKind::Highway => RoadKind::Highway,
        SegmentKind::Arterial => RoadKind::Arterial,
        SegmentKind::OnRamp | SegmentKind::OffRamp => RoadKind::Ramp,
    }
}

fn signal_state(s: WorldSignal) -> SignalState {
    match s {
        WorldSignal::Green => SignalState::Green,
        WorldSignal::Yellow => SignalState::Yellow,
        WorldSignal::Red => SignalState::Red,
    }
}

/// The planner's observation of the world around `ego` at the world's current time.
pub fn observe(world: &World, ego: &EgoKinematics, p: &CoSimParams) -> Observation {
    let map = world.map();
    let road = world.road_at(ego.s_m);
    let lane_count = road.lanes.max(ego.lane + 1);
    let exists = |lane: u8| map.lane_exists(lane, ego.s_m);
    let left = ego
        .lane
        .checked_add(1)
        .filter(|&l| l < lane_count && exists(l));
    let right = ego.lane.checked_sub(1).filter(|&l| exists(l));

    let road_preview = world
        .preview(ego.s_m, p.preview_m, p.preview_step_m)
        .into_iter()
        .map(|r| PreviewPoint {
            s_m: r.s_m,
            speed_limit_mps: r.speed_limit_mps,
            curvature_per_m: r.curvature_1pm,
            grade_rad: r.grade_rad,
        })
        .collect();
    let signals = world
        .signals_ahead(ego.s_m, p.sensor_ahead_m)
        .into_iter()
        .map(|s| SignalObservation {
            stop_line_s_m: s.stop_line_m,
            state: signal_state(s.state),
            time_to_change_s: s.time_to_change_s.max(0.0),
        })
        .collect();
    // The route needs one of lanes 0..allowed past the deadline: the nearest such lane.
    let navigation = world.nav_deadline(ego.s_m).map(|d| NavigationGoal {
        distance_m: d.distance_m,
        lane: usize::from(ego.lane.min(d.allowed_lanes.saturating_sub(1))),
    });

    Observation {
        time_s: world.time_s(),
        ego: EgoState {
            s_m: ego.s_m,
            v_mps: ego.v_mps.max(0.0),
            a_mps2: ego.a_mps2,
            lane: usize::from(ego.lane),
            length_m: p.ego_length_m,
        },
        lane_count: usize::from(lane_count),
        current_lane: lane_observation(world, ego, ego.lane, p),
        left_lane: left.map(|l| lane_observation(world, ego, l, p)),
        right_lane: right.map(|l| lane_observation(world, ego, l, p)),
        road_preview,
        signals,
        navigation,
        road_kind: road_kind(road.kind),
    }
}
