//! Blocked mandatory lane changes in closed loop (`src/mandatory.rs`): the ego slows to drop
//! behind the target-lane vehicle that blocks the gap and changes before the deadline; with the
//! target lane jammed it stops before the deadline in its own lane, `stop_margin` per lane still
//! to cross, and an aborted change never carries it past that stop point; with a free target lane
//! nothing changes. Each scenario also runs with `mandatory.enabled = false` to show that it
//! exercises the concept (the old planner passes the deadline in the wrong lane).

use multicruise_planner::testing::{ClosedLoop, ScriptedVehicle, kmh, synthetic_fuel_table};
use multicruise_planner::{DecisionReason, LaneChangeState, Planner, PlannerParams, Protocol};

const LIMIT_KMH: f64 = 112.0;

fn planner(protocol: Protocol, enabled: bool) -> Box<dyn Planner> {
    let mut p = PlannerParams::default();
    p.mandatory.enabled = enabled;
    multicruise_planner::build_planner(protocol, p, synthetic_fuel_table()).unwrap()
}

/// `Box<dyn Planner>` as a `Planner`, so that `ClosedLoop` takes either protocol.
struct Boxed(Box<dyn Planner>);

impl Planner for Boxed {
    fn plan(&mut self, obs: &multicruise_planner::Observation) -> multicruise_planner::Decision {
        self.0.plan(obs)
    }
    fn protocol(&self) -> Protocol {
        self.0.protocol()
    }
    fn params(&self) -> &PlannerParams {
        self.0.params()
    }
    fn lane_change(&self) -> &multicruise_planner::LaneChangeMachine {
        self.0.lane_change()
    }
}

/// What a run did at the deadline.
#[derive(Debug)]
struct Outcome {
    /// Completed changes (time [s], origin, target).
    completed: Vec<(f64, usize, usize)>,
    /// Route position [m] of the ego's centre when it first was past the deadline in a lane
    /// other than the route's (a missed exit), if ever.
    missed_at_m: Option<f64>,
    /// Ticks with the reason `mandatory_yield`.
    yield_ticks: usize,
    /// Lowest speed [m/s] before the change completed (or over the run).
    min_speed_mps: f64,
    /// Final front-bumper position [m] and speed [m/s].
    final_s_m: f64,
    final_v_mps: f64,
    collisions: usize,
    out_of_bounds: usize,
}

/// Ego in lane 1 of 2 at the limit, exit in lane 0 at `exit_m` (below D_Thr from the start),
/// target-lane traffic `vehicles`; runs `t_end_s`.
fn run(
    protocol: Protocol,
    enabled: bool,
    exit_m: f64,
    vehicles: Vec<ScriptedVehicle>,
    t_end_s: f64,
) -> Outcome {
    let limit = kmh(LIMIT_KMH);
    let mut sim = ClosedLoop::new(Boxed(planner(protocol, enabled)), 2, 1, limit, limit);
    sim.vehicles = vehicles;
    sim.exit = Some((exit_m, 0));
    let (mut missed_at_m, mut yield_ticks, mut min_speed_mps) = (None, 0, f64::INFINITY);
    sim.run_until(t_end_s, |sim, d| {
        if matches!(d.explanation.reason, DecisionReason::MandatoryYield { .. }) {
            yield_ticks += 1;
        }
        let centre_m = sim.ego.s_m - 0.5 * sim.ego.length_m;
        if missed_at_m.is_none() && centre_m > exit_m && sim.occupied_lanes().contains(&1) {
            missed_at_m = Some(centre_m);
        }
        if sim.metrics.completed_changes.is_empty() {
            min_speed_mps = min_speed_mps.min(sim.ego.v_mps);
        }
    });
    Outcome {
        completed: sim.metrics.completed_changes.clone(),
        missed_at_m,
        yield_ticks,
        min_speed_mps,
        final_s_m: sim.ego.s_m,
        final_v_mps: sim.ego.v_mps,
        collisions: sim.metrics.collisions,
        out_of_bounds: sim.metrics.out_of_bounds_commands,
    }
}

/// A car in the target lane exactly alongside the ego, at the ego's speed.
fn alongside() -> Vec<ScriptedVehicle> {
    vec![ScriptedVehicle::constant(0, 1.0, kmh(LIMIT_KMH))]
}

#[test]
fn a_car_alongside_is_dropped_behind_and_the_change_completes_before_the_deadline() {
    let exit_m = 700.0;
    for protocol in Protocol::ALL {
        let o = run(protocol, true, exit_m, alongside(), 60.0);
        assert_eq!(o.collisions, 0, "{protocol}: {o:?}");
        assert_eq!(o.out_of_bounds, 0, "{protocol}: {o:?}");
        assert!(o.yield_ticks > 0, "{protocol}: {o:?}");
        assert_eq!(o.missed_at_m, None, "{protocol}: {o:?}");
        let &(t, origin, target) = o.completed.first().expect("the change completes");
        assert_eq!((origin, target), (1, 0), "{protocol}");
        // It slowed below the blocker to open the gap behind it, but did not stop.
        assert!(o.min_speed_mps < kmh(LIMIT_KMH) - 1.0, "{protocol}: {o:?}");
        assert!(o.min_speed_mps > 5.0, "{protocol}: {o:?}");
        // Before the deadline: at 31 m/s the ego needs ~22 s to the exit.
        assert!(
            t < exit_m / kmh(LIMIT_KMH),
            "{protocol}: completed at {t:.1} s"
        );
        // Without the concept the ego stays alongside and passes the deadline in lane 1.
        let old = run(protocol, false, exit_m, alongside(), 60.0);
        assert!(old.missed_at_m.is_some(), "{protocol} (off): {old:?}");
        assert!(old.completed.is_empty(), "{protocol} (off): {old:?}");
    }
}

/// A dense queue crawling at 2 m/s in the target lane, 3 m bumper to bumper: the ego never fits.
fn jam() -> Vec<ScriptedVehicle> {
    (0..140)
        .map(|k| ScriptedVehicle::constant(0, -250.0 + 7.5 * k as f64, 2.0))
        .collect()
}

#[test]
fn a_jammed_target_lane_stops_the_ego_before_the_deadline_in_its_lane() {
    let exit_m = 400.0;
    let p = PlannerParams::default();
    for protocol in Protocol::ALL {
        let o = run(protocol, true, exit_m, jam(), 120.0);
        assert_eq!(o.collisions, 0, "{protocol}: {o:?}");
        assert_eq!(o.out_of_bounds, 0, "{protocol}: {o:?}");
        assert!(o.completed.is_empty(), "{protocol}: {o:?}");
        assert_eq!(o.missed_at_m, None, "{protocol}: {o:?}");
        // Stopped, at the latest at the virtual stop point `stop_margin` before the deadline
        // (the queue crawls at less than the yield margin, so the ego waits for a gap as soon
        // as it is alongside it).
        assert!(o.final_v_mps < 0.05, "{protocol}: {o:?}");
        assert!(
            o.final_s_m <= exit_m - p.mandatory.stop_margin_m,
            "{protocol}: {o:?}"
        );
        let old = run(protocol, false, exit_m, jam(), 120.0);
        assert!(old.missed_at_m.is_some(), "{protocol} (off): {old:?}");
    }
}

#[test]
fn a_free_target_lane_gives_the_same_decisions_as_without_the_concept() {
    // Mandatory change into an empty lane, and into a lane with a car well ahead and one well
    // behind: the space checker passes at once, nothing is constrained.
    let limit = kmh(LIMIT_KMH);
    for vehicles in [
        vec![],
        vec![
            ScriptedVehicle::constant(0, 150.0, limit),
            ScriptedVehicle::constant(0, -120.0, limit),
        ],
    ] {
        for protocol in Protocol::ALL {
            let mut on = ClosedLoop::new(Boxed(planner(protocol, true)), 2, 1, limit, limit);
            let mut off = ClosedLoop::new(Boxed(planner(protocol, false)), 2, 1, limit, limit);
            for sim in [&mut on, &mut off] {
                sim.vehicles = vehicles.clone();
                sim.exit = Some((700.0, 0));
            }
            let mut changes = 0;
            for _ in 0..300 {
                let (a, b) = (on.tick(), off.tick());
                assert_eq!(format!("{a:?}"), format!("{b:?}"), "{protocol}");
                assert!(
                    !matches!(
                        a.explanation.reason,
                        DecisionReason::MandatoryYield { .. }
                            | DecisionReason::MandatoryBlocked { .. }
                    ),
                    "{protocol}: {:?}",
                    a.explanation.reason
                );
                changes += usize::from(matches!(
                    a.explanation.reason,
                    DecisionReason::MandatoryChange { .. }
                ));
            }
            assert_eq!(changes, 1, "{protocol}");
            assert_eq!(on.metrics.completed_changes.len(), 1);
        }
    }
}

/// Dense traffic at the limit in `lane`, 20 m bumper to bumper (the space checker asks about
/// 50 m at that speed): the ego never fits.
fn dense_flow(lane: usize) -> Vec<ScriptedVehicle> {
    (0..60)
        .map(|k| ScriptedVehicle::constant(lane, -950.0 + 24.5 * k as f64, kmh(LIMIT_KMH)))
        .collect()
}

/// Runs `sim` to `t_end_s`; the farthest front-bumper position [m] the ego reached while it
/// could still end up in `lane`: idle in it, changing out of it within the abort window, or
/// returning to it after an abort (a change past the window completes into the other lane).
fn farthest_bound_to(sim: &mut ClosedLoop<Boxed>, lane: usize, t_end_s: f64) -> f64 {
    let window = PlannerParams::default().lane_change.abort_window_progress;
    let mut farthest_m = f64::NEG_INFINITY;
    sim.run_until(t_end_s, |sim, d| {
        let bound = match d.lane_change {
            LaneChangeState::Idle => sim.ego.lane == lane,
            LaneChangeState::Changing {
                origin, progress, ..
            } => origin == lane && progress < window,
            LaneChangeState::Aborting { origin, .. } => origin == lane,
        };
        if bound {
            farthest_m = farthest_m.max(sim.ego.s_m);
        }
    });
    farthest_m
}

#[test]
fn each_lane_still_to_cross_keeps_its_own_stop_margin() {
    // Three lanes, the ego in lane 2, the route in lane 0: the change to lane 1 never finds a
    // gap, so the ego creeps up to a stop `2 · stop_margin` (plus the stop-line spacing)
    // before the deadline, leaving the change after it (1 → 0) room of its own.
    let exit_m = 500.0;
    let margin_m = PlannerParams::default().mandatory.stop_margin_m;
    for protocol in Protocol::ALL {
        let limit = kmh(LIMIT_KMH);
        let mut sim = ClosedLoop::new(Boxed(planner(protocol, true)), 3, 2, limit, limit);
        sim.vehicles = dense_flow(1);
        sim.exit = Some((exit_m, 0));
        let farthest_m = farthest_bound_to(&mut sim, 2, 40.0);
        let m = &sim.metrics;
        assert!(m.started_changes.is_empty(), "{protocol}: {m:?}");
        assert_eq!(m.collisions, 0, "{protocol}");
        assert!(
            farthest_m <= exit_m - 2.0 * margin_m,
            "{protocol}: reached {farthest_m:.2} m, stop point at {} m",
            exit_m - 2.0 * margin_m
        );
        // … and not much earlier: it creeps up to the stop point.
        assert!(
            farthest_m > exit_m - 2.0 * margin_m - 15.0,
            "{protocol}: {farthest_m:.2} m"
        );
    }
}

#[test]
fn an_aborted_change_never_carries_the_ego_past_the_stop_point() {
    // The ego at 10 m/s, 40 m before the deadline: the target lane is free, the change starts
    // at once; a car from behind then closes in fast and the change is aborted in its first
    // half. While the ego may still end up in lane 1 the stop point of lane 1 holds (without
    // it, 1.3 s of change and 1 s of return at ~10 m/s leave too little room to stop).
    let exit_m = 40.0;
    let margin_m = PlannerParams::default().mandatory.stop_margin_m;
    for protocol in Protocol::ALL {
        let limit = kmh(LIMIT_KMH);
        let mut sim = ClosedLoop::new(Boxed(planner(protocol, true)), 2, 1, 10.0, limit);
        sim.vehicles = vec![ScriptedVehicle {
            accel_mps2: 6.0,
            accel_from_s: 0.2,
            max_speed_mps: 40.0,
            ..ScriptedVehicle::constant(0, -40.0, 10.0)
        }];
        sim.exit = Some((exit_m, 0));
        let farthest_m = farthest_bound_to(&mut sim, 1, 30.0);
        let m = &sim.metrics;
        assert!(
            !m.aborts.is_empty(),
            "{protocol}: the scenario must abort: {m:?}"
        );
        assert_eq!(m.collisions, 0, "{protocol}");
        assert!(
            farthest_m <= exit_m - margin_m,
            "{protocol}: reached {farthest_m:.2} m in lane 1, stop point at {} m",
            exit_m - margin_m
        );
    }
}
