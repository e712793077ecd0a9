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

/// Runs the scenario, returning every decision with the ego's speed [m/s] at the tick.
fn run_recorded<P: multicruise_planner::Planner>(
    planner: P,
) -> (ClosedLoop<P>, Vec<(multicruise_planner::Decision, f64)>) {
    let limit = kmh(112.0);
    let mut sim = ClosedLoop::new(planner, 3, 0, limit, limit);
    sim.vehicles
        .push(ScriptedVehicle::constant(0, 200.0, kmh(70.0)));
    let mut log = Vec::new();
    while sim.ego.s_m < ROAD_M && sim.time_s() < 200.0 {
        let v = sim.ego.v_mps;
        let d = sim.tick();
        log.push((d, v));
    }
    (sim, log)
}

fn lane_following_with(edit: impl FnOnce(&mut PlannerParams)) -> LaneFollowing {
    let mut p = PlannerParams::default();
    edit(&mut p);
    LaneFollowing::new(p, synthetic_fuel_table()).unwrap()
}

fn multicruise_with(edit: impl FnOnce(&mut PlannerParams)) -> MultiCruise {
    let mut p = PlannerParams::default();
    edit(&mut p);
    MultiCruise::new(p, synthetic_fuel_table()).unwrap()
}

/// Issue 9 (a): Eco-Cruise slows for the slow lead from the first tick, gently, instead of
/// holding the limit until the lead binds inside the horizon and then braking harder.
#[test]
fn eco_cruise_anticipates_the_slow_lead_from_the_first_tick() {
    let first_slowing = |log: &[(multicruise_planner::Decision, f64)]| {
        log.iter()
            .position(|(d, _)| d.accel_cmd_mps2 < -0.05)
            .map(|k| log[k].0.time_s)
    };
    let strongest = |log: &[(multicruise_planner::Decision, f64)]| {
        log.iter()
            .map(|(d, _)| d.accel_cmd_mps2)
            .fold(f64::INFINITY, f64::min)
    };
    let (sim, now) = run_recorded(lane_following_with(|_| {}));
    let (_, before) = run_recorded(lane_following_with(|p| {
        p.cost.lead_anticipation_decel_mps2 = 0.0
    }));
    let (t_now, t_before) = (first_slowing(&now), first_slowing(&before));
    let (a_now, a_before) = (strongest(&now), strongest(&before));
    eprintln!(
        "first slowing {t_now:?} vs {t_before:?} s; strongest {a_now:.3} vs {a_before:.3} m/s²"
    );
    assert!(t_now.is_some_and(|t| t <= 0.5), "{t_now:?}");
    assert!(t_before.is_some_and(|t| t >= 3.0), "{t_before:?}");
    assert!(a_now > a_before + 0.1, "{a_now} vs {a_before}");
    assert_eq!(sim.metrics.collisions, 0);
    assert!(sim.metrics.min_headway_margin_m > -0.05);
    assert!((sim.ego.v_mps - kmh(70.0)).abs() < 0.5, "{}", sim.ego.v_mps);
}

/// Issue 9 (c): once the ego has cleared the origin lane, the slow lead there no longer brakes
/// it: the overtake keeps its speed.
#[test]
fn overtake_is_not_braked_by_the_origin_lead_once_clear() {
    let speed_dip = |log: &[(multicruise_planner::Decision, f64)]| {
        let start = log
            .iter()
            .position(|(d, _)| {
                d.events
                    .iter()
                    .any(|e| matches!(e, multicruise_planner::LaneChangeEvent::Started { .. }))
            })
            .expect("a change starts");
        let end = start
            + log[start..]
                .iter()
                .position(|(d, _)| {
                    d.events.iter().any(|e| {
                        matches!(e, multicruise_planner::LaneChangeEvent::Completed { .. })
                    })
                })
                .expect("and completes");
        let v0 = log[start].1;
        let v_min = log[start..=end]
            .iter()
            .map(|(_, v)| *v)
            .fold(f64::INFINITY, f64::min);
        v0 - v_min
    };
    let (sim, now) = run_recorded(multicruise_with(|_| {}));
    let (_, before) = run_recorded(multicruise_with(|p| {
        p.lane_change.origin_clear_fraction = 1.0
    }));
    let (dip_now, dip_before) = (speed_dip(&now), speed_dip(&before));
    eprintln!("speed lost during the change out: {dip_now:.3} vs {dip_before:.3} m/s");
    assert!(dip_now < dip_before - 0.3, "{dip_now} vs {dip_before}");
    assert_eq!(sim.metrics.collisions, 0);
    assert!(sim.metrics.min_headway_margin_m > -0.05);
}
