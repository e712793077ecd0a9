//! Point-mass closed loops (ego + scripted vehicles, planner at 10 Hz, integration at 10 ms).

use multicruise_planner::observation::{SignalObservation, SignalState};
use multicruise_planner::testing::{ClosedLoop, ScriptedVehicle, kmh, synthetic_fuel_table};
use multicruise_planner::{LaneFollowing, MultiCruise, PlannerParams};

fn lane_following() -> LaneFollowing {
    LaneFollowing::new(PlannerParams::default(), synthetic_fuel_table()).unwrap()
}

#[test]
fn following_a_lead_braking_to_a_stop_keeps_the_gap() {
    let p = PlannerParams::default();
    let v = 30.0;
    let headway = p.following.standstill_gap_m + p.following.time_headway_s * v;
    // Single lane so that only braking can help; the lead brakes at 3 m/s² from t = 3 s.
    let mut sim = ClosedLoop::new(lane_following(), 1, 0, v, kmh(112.0));
    let mut lead = ScriptedVehicle::constant(0, headway + 4.5 + 1.0, v);
    lead.accel_mps2 = -3.0;
    lead.accel_from_s = 3.0;
    sim.vehicles.push(lead);
    sim.run_until(45.0, |_, _| {});
    let m = &sim.metrics;
    assert_eq!(m.collisions, 0);
    assert_eq!(m.out_of_bounds_commands, 0);
    // The quartic/quintic families cannot express "ramp to a_min at the jerk limit and hold it
    // to a stop" from a0 = 0, so on the very first tick of the lead's braking nothing may be
    // feasible and the flagged fallback brakes; from the next tick on the planner has a plan.
    assert!(m.fallback_ticks <= 1, "{} fallback ticks", m.fallback_ticks);
    assert!(
        m.min_headway_margin_m >= -multicruise_planner::feasibility::GAP_TOLERANCE_M,
        "gap fell {:.3} m below s0 + τ·v",
        -m.min_headway_margin_m
    );
    // Under the time-headway spacing the last metres to a standing car are an asymptotic
    // creep (v ≤ (gap − s0)/τ): 30 s after the lead stopped the ego is at ≈2.4 m beyond s0
    // and still closing at a few cm/s (a known limitation, see README).
    let gap = sim.vehicles[0].s_m - sim.vehicles[0].length_m - sim.ego.s_m;
    assert!(sim.ego.v_mps < 0.3, "ego speed {:.3} m/s", sim.ego.v_mps);
    assert!(gap < p.following.standstill_gap_m + 3.0, "gap {gap:.2} m");
    assert!(sim.vehicles[0].v_mps == 0.0);
}

#[test]
fn harder_braking_lead_uses_and_flags_the_fallback_without_collision() {
    // A lead braking at 6 m/s², beyond the planner's 3 m/s²: the fallback takes over, flagged.
    let v = 30.0;
    let mut sim = ClosedLoop::new(lane_following(), 1, 0, v, kmh(112.0));
    let mut lead = ScriptedVehicle::constant(0, 2.0 + 1.5 * v + 4.5, v);
    lead.accel_mps2 = -6.0;
    lead.accel_from_s = 2.0;
    sim.vehicles.push(lead);
    sim.run_until(20.0, |_, _| {});
    assert_eq!(sim.metrics.collisions, 0);
    assert!(sim.metrics.fallback_ticks > 0);
    assert_eq!(sim.metrics.out_of_bounds_commands, 0);
}

#[test]
fn red_signal_stops_before_the_stop_line() {
    let stop_line = 300.0;
    let mut sim = ClosedLoop::new(lane_following(), 1, 0, kmh(60.0), kmh(60.0));
    sim.signals.push(SignalObservation {
        stop_line_s_m: stop_line,
        state: SignalState::Red,
        time_to_change_s: 60.0,
    });
    sim.run_until(60.0, |_, _| {});
    assert!(
        sim.ego.s_m <= stop_line,
        "front bumper {:.2} m past the line",
        sim.ego.s_m - stop_line
    );
    // At the stop-line spacing s0 = 2 m, give or take.
    assert!(
        sim.ego.s_m > stop_line - 3.0,
        "stopped {:.1} m short",
        stop_line - sim.ego.s_m
    );
    assert!(sim.ego.v_mps < 0.05);
    assert_eq!(sim.metrics.fallback_ticks, 0);
    // Green: it drives on through.
    sim.signals[0].state = SignalState::Green;
    sim.run_until(90.0, |_, _| {});
    assert!(sim.ego.s_m > stop_line + 50.0);
}

#[test]
fn multicruise_overtake_never_collides_with_traffic_in_the_target_lane() {
    // Slow lead ahead, and a platoon in the left lane passing the ego: MultiCruise must wait for
    // the gap behind the platoon, then overtake.
    let limit = kmh(112.0);
    let planner = MultiCruise::new(PlannerParams::default(), synthetic_fuel_table()).unwrap();
    let mut sim = ClosedLoop::new(planner, 2, 0, limit, limit);
    sim.vehicles
        .push(ScriptedVehicle::constant(0, 150.0, kmh(70.0)));
    for k in 0..3 {
        sim.vehicles.push(ScriptedVehicle::constant(
            1,
            -20.0 - 40.0 * k as f64,
            limit + 3.0,
        ));
    }
    sim.run_until(60.0, |_, _| {});
    let m = &sim.metrics;
    assert_eq!(m.collisions, 0);
    assert!(m.min_gap_m > 2.0, "min gap {:.2} m", m.min_gap_m);
    assert!(!m.completed_changes.is_empty(), "{m:?}");
    assert!(sim.ego.s_m > sim.vehicles[0].s_m, "passed the slow lead");
}
