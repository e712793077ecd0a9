//! The paper's simple scenario (Sec. V-C) in a scripted closed loop: 1600 m straight 3-lane road
//! at 112 km/h, a slow lead at 70 km/h ahead of the ego in its lane. MultiCruise overtakes with
//! two lane changes (out, and back right via keep-right); the baseline stays behind.

use multicruise_planner::testing::{ClosedLoop, ScriptedVehicle, kmh, synthetic_fuel_table};
use multicruise_planner::{LaneFollowing, MultiCruise, PlannerParams};

const ROAD_M: f64 = 1600.0;

fn run<P: multicruise_planner::Planner>(planner: P) -> ClosedLoop<P> {
    let limit = kmh(112.0);
    let mut sim = ClosedLoop::new(planner, 3, 0, limit, limit);
    sim.vehicles
        .push(ScriptedVehicle::constant(0, 200.0, kmh(70.0)));
    while sim.ego.s_m < ROAD_M && sim.time_s() < 200.0 {
        sim.tick();
    }
    sim
}

#[test]
fn multicruise_overtakes_with_two_lane_changes() {
    let sim = run(MultiCruise::new(PlannerParams::default(), synthetic_fuel_table()).unwrap());
    let m = &sim.metrics;
    eprintln!("{m:#?} t = {:.1} s", sim.time_s());
    assert_eq!(m.collisions, 0);
    assert_eq!(m.fallback_ticks, 0);
    assert_eq!(m.out_of_bounds_commands, 0);
    assert!(m.aborts.is_empty());
    let lanes: Vec<(usize, usize)> = m
        .completed_changes
        .iter()
        .map(|&(_, o, t)| (o, t))
        .collect();
    assert_eq!(
        lanes,
        vec![(0, 1), (1, 0)],
        "out to the left, back to the right"
    );
    // Back in the right lane, ahead of the slow lead.
    assert_eq!(sim.ego.lane, 0);
    assert!(sim.ego.s_m > sim.vehicles[0].s_m);
    // The return waited for the penalty to fade: no back-to-back changes.
    let (t_out, t_back) = (m.completed_changes[0].0, m.started_changes[1].0);
    assert!(
        t_back - t_out > 5.0,
        "returned after {:.1} s",
        t_back - t_out
    );
}

#[test]
fn baseline_stays_behind_the_slow_lead() {
    let sim = run(LaneFollowing::new(PlannerParams::default(), synthetic_fuel_table()).unwrap());
    let m = &sim.metrics;
    eprintln!("{m:#?} t = {:.1} s", sim.time_s());
    assert!(m.started_changes.is_empty());
    assert_eq!(m.collisions, 0);
    assert_eq!(m.fallback_ticks, 0);
    assert!(sim.ego.s_m < sim.vehicles[0].s_m);
    assert!(m.min_headway_margin_m > -0.05, "{}", m.min_headway_margin_m);
    // Settled at the lead's speed.
    assert!((sim.ego.v_mps - kmh(70.0)).abs() < 0.5, "{}", sim.ego.v_mps);
}
