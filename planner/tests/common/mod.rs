//! Scripted observations shared by the behaviour tests.
#![allow(dead_code)]

use multicruise_planner::observation::{LaneObservation, NavigationGoal, Observation};
use multicruise_planner::testing::{car, empty_road, kmh, synthetic_fuel_table};
use multicruise_planner::{
    Decision, LaneChangeEvent, LaneFollowing, MultiCruise, Planner, PlannerParams,
};

pub const LIMIT_KMH: f64 = 112.0;

pub fn multicruise() -> MultiCruise {
    multicruise_with(|_| {})
}

pub fn multicruise_with(edit: impl FnOnce(&mut PlannerParams)) -> MultiCruise {
    let mut p = PlannerParams::default();
    edit(&mut p);
    MultiCruise::new(p, synthetic_fuel_table()).unwrap()
}

pub fn baseline() -> LaneFollowing {
    LaneFollowing::new(PlannerParams::default(), synthetic_fuel_table()).unwrap()
}

/// 3-lane road at 112 km/h, ego in `lane` at 112 km/h, a 70 km/h car `gap_m` ahead in its lane.
pub fn slow_lead(lane: usize, gap_m: f64, time_s: f64) -> Observation {
    let mut o = empty_road(3, lane, kmh(LIMIT_KMH), kmh(LIMIT_KMH));
    o.time_s = time_s;
    o.current_lane.lead = car(gap_m, kmh(70.0));
    o
}

pub fn started(d: &Decision) -> Option<(usize, usize, bool)> {
    d.events.iter().find_map(|e| match *e {
        LaneChangeEvent::Started {
            origin,
            target,
            mandatory,
        } => Some((origin, target, mandatory)),
        _ => None,
    })
}

/// Drives `planner` through a complete change 0 → 1 starting at `t0_s` (behind a slow lead,
/// left lane free); returns the completion time [s].
pub fn complete_change_0_to_1(planner: &mut impl Planner, t0_s: f64) -> f64 {
    let d = planner.plan(&slow_lead(0, 90.0, t0_s));
    assert_eq!(
        started(&d),
        Some((0, 1, false)),
        "{}",
        d.explanation.reason_text
    );
    for k in 1..=60 {
        let t = t0_s + 0.1 * k as f64;
        let d = planner.plan(&slow_lead(0, 90.0, t));
        if d.events
            .iter()
            .any(|e| matches!(e, LaneChangeEvent::Completed { .. }))
        {
            return t;
        }
    }
    panic!("lane change did not complete");
}

/// Ego in the middle lane 1 behind a slow lead, the right lane also behind a slow car, the
/// left lane free: the only better lane is the left one.
pub fn middle_lane_left_free(time_s: f64) -> Observation {
    let mut o = slow_lead(1, 90.0, time_s);
    o.right_lane = Some(LaneObservation {
        lead: car(60.0, kmh(70.0)),
        ..LaneObservation::EMPTY
    });
    o
}

pub fn with_navigation(mut o: Observation, distance_m: f64, lane: usize) -> Observation {
    o.navigation = Some(NavigationGoal { distance_m, lane });
    o
}
