//! The production-ACC baseline (`lane-following-acc`) and the protocol type: steady following,
//! a lead braking to a stop, the paper's simple scenario, the radar range, red lights, the
//! command limits, mandatory changes, and the protocol as lane policy × speed control.

mod common;

use multicruise_planner::acc::{AccMode, AccParams};
use multicruise_planner::observation::{
    LaneObservation, NavigationGoal, Observation, PreviewPoint, SignalObservation, SignalState,
    VehicleObservation,
};
use multicruise_planner::testing::synthetic_fuel_table;
use multicruise_planner::testing::{ClosedLoop, ScriptedVehicle, car, empty_road, kmh};
use multicruise_planner::{
    Decision, DecisionReason, LaneFollowingAcc, LanePolicy, Planner, PlannerParams, Protocol,
    SpeedControl, build_planner,
};
use proptest::prelude::*;

fn acc() -> LaneFollowingAcc {
    LaneFollowingAcc::new(PlannerParams::default(), synthetic_fuel_table()).unwrap()
}

/// Commands outside the ACC's normal range without the emergency flag, and emergency ticks.
#[derive(Debug, Default)]
struct CommandLog {
    out_of_bounds: usize,
    emergencies: usize,
    min_cmd_mps2: f64,
    max_cmd_mps2: f64,
}

impl CommandLog {
    fn new() -> Self {
        Self {
            min_cmd_mps2: f64::INFINITY,
            max_cmd_mps2: f64::NEG_INFINITY,
            ..Self::default()
        }
    }

    fn record(&mut self, d: &Decision) {
        let p = AccParams::default();
        let a = d.accel_cmd_mps2;
        if d.fallback {
            self.emergencies += 1;
        } else if a < -p.decel_max_mps2 - 1e-12 || a > p.accel_max_mps2 + 1e-12 {
            self.out_of_bounds += 1;
        }
        self.min_cmd_mps2 = self.min_cmd_mps2.min(a);
        self.max_cmd_mps2 = self.max_cmd_mps2.max(a);
    }
}

/// Bumper gap from the ego to scripted vehicle `i` [m].
fn gap_to(sim: &ClosedLoop<impl Planner>, i: usize) -> f64 {
    let v = &sim.vehicles[i];
    v.s_m - v.length_m - sim.ego.s_m
}

#[test]
fn steady_following_converges_to_the_time_gap() {
    let p = AccParams::default();
    let limit = kmh(112.0);
    let v_lead = 25.0;
    let mut sim = ClosedLoop::new(acc(), 1, 0, v_lead, limit);
    // 60 m ahead, 20 m more than the time gap 2 + 1.5 · 25 = 39.5 m.
    sim.vehicles
        .push(ScriptedVehicle::constant(0, 60.0 + 4.5, v_lead));
    let mut log = CommandLog::new();
    sim.run_until(120.0, |_, d| log.record(d));
    let desired = p.standstill_gap_m + p.time_gap_s * v_lead;
    let gap = gap_to(&sim, 0);
    eprintln!(
        "gap {gap:.3} m (desired {desired:.3}), v {:.4} m/s, {log:?}",
        sim.ego.v_mps
    );
    assert!(
        (gap - desired).abs() < 0.05,
        "gap {gap:.3} m, desired {desired:.3} m"
    );
    assert!((sim.ego.v_mps - v_lead).abs() < 0.01);
    assert_eq!(sim.metrics.collisions, 0);
    assert_eq!(log.out_of_bounds, 0);
    assert_eq!(log.emergencies, 0);
}

#[test]
fn lead_braking_at_3_mps2_to_a_stop_keeps_at_least_s0() {
    let p = AccParams::default();
    let v0 = 30.0;
    let mut sim = ClosedLoop::new(acc(), 1, 0, v0, v0);
    let gap0 = p.standstill_gap_m + p.time_gap_s * v0;
    let mut lead = ScriptedVehicle::constant(0, gap0 + 4.5, v0);
    lead.accel_mps2 = -3.0;
    lead.accel_from_s = 5.0;
    sim.vehicles.push(lead);
    let mut log = CommandLog::new();
    sim.run_until(60.0, |_, d| log.record(d));
    eprintln!(
        "min gap {:.3} m, final gap {:.3} m, {log:?}",
        sim.metrics.min_gap_m,
        gap_to(&sim, 0)
    );
    assert_eq!(sim.metrics.collisions, 0);
    assert!(sim.vehicles[0].v_mps == 0.0 && sim.ego.v_mps < 0.05);
    assert!(
        sim.metrics.min_gap_m >= p.standstill_gap_m,
        "min gap {:.3} m < s0",
        sim.metrics.min_gap_m
    );
    // Within the ACC's own authority: no emergency, and it did brake.
    assert_eq!(log.emergencies, 0);
    assert_eq!(log.out_of_bounds, 0);
    assert!(log.min_cmd_mps2 < -2.0);
}

/// The paper's simple scenario for the ACC: ego at 112 km/h, a 70 km/h lead 250 m ahead.
#[test]
fn slower_lead_holds_set_speed_until_in_radar_range_then_brakes_and_follows() {
    let p = AccParams::default();
    let limit = kmh(112.0);
    let v_lead = kmh(70.0);
    let mut sim = ClosedLoop::new(acc(), 3, 0, limit, limit);
    sim.vehicles
        .push(ScriptedVehicle::constant(0, 250.0 + 4.5, v_lead));
    let mut log = CommandLog::new();
    let mut first_brake_gap_m: Option<f64> = None;
    let mut held_before = 0usize;
    sim.run_until(150.0, |_, d| {
        log.record(d);
        let acc = d
            .explanation
            .acc
            .expect("ACC protocols explain the ACC command");
        match acc.lead_gap_m {
            None => {
                // Out of radar range: exactly the set speed, exactly zero command.
                assert_eq!(acc.mode, AccMode::SpeedControl);
                assert_eq!(d.accel_cmd_mps2, 0.0);
                held_before += 1;
            }
            Some(g) => {
                assert!(g <= p.radar_range_m);
                if first_brake_gap_m.is_none() && d.accel_cmd_mps2 < 0.0 {
                    first_brake_gap_m = Some(g);
                }
            }
        }
        assert!(matches!(
            d.explanation.reason,
            DecisionReason::LaneFollowingAcc { .. }
        ));
    });
    let first = first_brake_gap_m.expect("the ACC brakes for the slower lead");
    let desired = p.standstill_gap_m + p.time_gap_s * v_lead;
    let gap = gap_to(&sim, 0);
    eprintln!(
        "held {held_before} ticks, first brake at {first:.1} m, final gap {gap:.2} m \
         (desired {desired:.2}), v {:.3} m/s, {log:?}",
        sim.ego.v_mps
    );
    // (250 − 150) m at 11.7 m/s closing ≈ 8.6 s of holding; the first braking tick is the
    // first with the lead in range.
    assert!(held_before >= 80);
    assert!(first > p.radar_range_m - 2.0, "first brake at {first:.1} m");
    assert!(log.min_cmd_mps2 < 0.0 && log.min_cmd_mps2 >= -p.decel_max_mps2);
    assert_eq!(log.emergencies, 0);
    assert_eq!(log.out_of_bounds, 0);
    assert!(sim.metrics.started_changes.is_empty());
    assert_eq!(sim.metrics.collisions, 0);
    assert!(
        (gap - desired).abs() < 0.05,
        "gap {gap:.2} m, desired {desired:.2} m"
    );
    assert!((sim.ego.v_mps - v_lead).abs() < 0.01);
}

#[test]
fn a_lead_beyond_radar_range_is_ignored() {
    let p = AccParams::default();
    let limit = kmh(112.0);
    let mut planner = acc();
    let mut obs = empty_road(1, 0, limit, limit);
    obs.current_lane.lead = car(p.radar_range_m + 1.0, 0.0);
    let far = planner.plan(&obs);
    assert_eq!(far.accel_cmd_mps2, 0.0);
    assert_eq!(far.explanation.acc.unwrap().lead_gap_m, None);
    obs.current_lane.lead = car(p.radar_range_m - 1.0, 0.0);
    let near = planner.plan(&obs);
    assert!(near.accel_cmd_mps2 < 0.0);
    assert_eq!(
        near.explanation.acc.unwrap().lead_gap_m,
        Some(p.radar_range_m - 1.0)
    );
}

#[test]
fn the_driver_stops_at_a_red_light_comfortably_and_drives_on_at_green() {
    let p = AccParams::default();
    let stop_line = 300.0;
    let v0 = kmh(60.0);
    let mut sim = ClosedLoop::new(acc(), 1, 0, v0, v0);
    sim.signals.push(SignalObservation {
        stop_line_s_m: stop_line,
        state: SignalState::Red,
        time_to_change_s: 60.0,
    });
    let mut log = CommandLog::new();
    let mut braking_from_m: Option<f64> = None;
    sim.run_until(60.0, |s, d| {
        log.record(d);
        let acc = d.explanation.acc.unwrap();
        if acc.mode == AccMode::DriverStop && braking_from_m.is_none() {
            braking_from_m = Some(stop_line - (s.ego.s_m - s.ego.v_mps * 0.1));
        }
    });
    let from = braking_from_m.expect("the driver brakes for the red light");
    eprintln!(
        "braking from {from:.1} m, stopped {:.2} m short, {log:?}",
        stop_line - sim.ego.s_m
    );
    assert!(sim.ego.s_m <= stop_line, "past the red stop line");
    assert!(sim.ego.s_m >= stop_line - p.stop_line_margin_m - 1.0);
    assert!(sim.ego.v_mps < 0.05);
    // Braking starts where 2 m/s² are needed (v²/(2·b) + margin ≈ 71 m at 60 km/h), not
    // earlier: the ACC itself does not see the signal.
    let onset = v0 * v0 / (2.0 * p.driver_stop_decel_mps2) + p.stop_line_margin_m;
    assert!(
        from <= onset + 1.0 && from >= onset - 3.0,
        "braking from {from:.1} m"
    );
    assert_eq!(log.emergencies, 0);
    assert_eq!(log.out_of_bounds, 0);
    assert!(log.min_cmd_mps2 >= -p.driver_stop_decel_mps2 - 0.3);
    // Green: it drives on through.
    sim.signals[0].state = SignalState::Green;
    sim.run_until(90.0, |_, _| {});
    assert!(sim.ego.s_m > stop_line + 50.0);
}

#[test]
fn a_red_light_too_close_for_the_acc_is_an_emergency_stop() {
    let limit = kmh(112.0);
    let mut obs = empty_road(1, 0, limit, limit);
    obs.signals.push(SignalObservation {
        stop_line_s_m: obs.ego.s_m + 60.0,
        state: SignalState::Red,
        time_to_change_s: 30.0,
    });
    let d = acc().plan(&obs);
    // 31.1² / (2 · 58) = 8.3 m/s² > 3.5: flagged, at the emergency limit.
    assert!(d.fallback);
    assert_eq!(d.accel_cmd_mps2, -AccParams::default().emergency_decel_mps2);
    // A yellow it cannot stop at comfortably: it proceeds.
    obs.signals[0].state = SignalState::Yellow;
    let d = acc().plan(&obs);
    assert!(!d.fallback);
    assert_eq!(d.accel_cmd_mps2, 0.0);
}

#[test]
fn mandatory_changes_still_happen_under_acc() {
    let limit = kmh(112.0);
    let mut obs = empty_road(3, 0, limit, limit);
    obs.navigation = Some(NavigationGoal {
        distance_m: 500.0,
        lane: 1,
    });
    let mut planner = acc();
    let d = planner.plan(&obs);
    assert_eq!(common::started(&d), Some((0, 1, true)));
    assert!(matches!(
        d.explanation.reason,
        DecisionReason::MandatoryChange { target: 1, .. }
    ));
    assert!(d.explanation.acc.is_some());
    // Far from the deadline: no discretionary change behind a slow lead.
    let mut obs = common::slow_lead(0, 90.0, 0.0);
    obs.navigation = None;
    let d = acc().plan(&obs);
    assert_eq!(common::started(&d), None);
}

#[test]
fn protocol_is_lane_policy_times_speed_control() {
    let names: Vec<&str> = Protocol::ALL.iter().map(|p| p.as_str()).collect();
    assert_eq!(
        names,
        ["multicruise", "lane-following", "lane-following-acc"]
    );
    for p in Protocol::ALL {
        assert_eq!(Protocol::new(p.lane_policy(), p.speed_control()), Some(p));
        assert_eq!(p.as_str().parse::<Protocol>().unwrap(), p);
        assert_eq!(p.to_string(), p.as_str());
        let json = serde_json::to_string(&p).unwrap();
        assert_eq!(json, format!("\"{}\"", p.as_str()));
        assert_eq!(serde_json::from_str::<Protocol>(&json).unwrap(), p);
    }
    assert_eq!(
        Protocol::LaneFollowingAcc.lane_policy(),
        LanePolicy::StayInLane
    );
    assert_eq!(
        Protocol::LaneFollowingAcc.speed_control(),
        SpeedControl::Acc
    );
    assert_eq!(
        Protocol::new(LanePolicy::MultiCruise, SpeedControl::Acc),
        None
    );
    assert!(
        Protocol::DEFAULT_SUITE
            .iter()
            .all(|p| Protocol::ALL.contains(p))
    );
    assert!(Protocol::DEFAULT_SUITE.contains(&Protocol::LaneFollowingAcc));
    let err = "acc".parse::<Protocol>().unwrap_err();
    assert!(err.contains("lane-following-acc"), "{err}");
    for p in Protocol::ALL {
        let planner = build_planner(p, PlannerParams::default(), synthetic_fuel_table()).unwrap();
        assert_eq!(planner.protocol(), p);
    }
}

#[test]
fn invalid_acc_parameters_are_refused_with_the_field_named() {
    let mut params = PlannerParams::default();
    params.acc.radar_range_m = 0.0;
    let err = LaneFollowingAcc::new(params, synthetic_fuel_table()).unwrap_err();
    assert_eq!(err.field, "acc.radar_range_m");
}

fn vehicle() -> impl Strategy<Value = Option<VehicleObservation>> {
    proptest::option::of((-10.0..250.0f64, 0.0..40.0f64, -6.0..2.0f64).prop_map(
        |(gap_m, v_mps, a_mps2)| VehicleObservation {
            gap_m,
            v_mps,
            a_mps2,
            length_m: 4.5,
        },
    ))
}

fn lane() -> impl Strategy<Value = LaneObservation> {
    (any::<bool>(), vehicle(), vehicle()).prop_map(|(enterable, lead, rear)| LaneObservation {
        enterable,
        lead,
        rear,
    })
}

prop_compose! {
    fn observation()(
        v in 0.0..40.0f64, lane_idx in 0usize..3,
        cur in lane(), left in lane(), right in lane(),
        limits in proptest::collection::vec(8.0..36.0f64, 3),
        signal in proptest::option::of((-20.0..300.0f64, 0u8..3)),
        nav in proptest::option::of((0.0..2000.0f64, 0usize..3)),
    ) -> Observation {
        let mut o = empty_road(3, lane_idx, v, limits[0]);
        o.current_lane = cur;
        o.left_lane = o.left_lane.map(|_| left);
        o.right_lane = o.right_lane.map(|_| right);
        o.road_preview = (0..3).map(|i| PreviewPoint {
            s_m: o.ego.s_m - 5.0 + 150.0 * i as f64,
            speed_limit_mps: limits[i],
            curvature_per_m: 0.0,
            grade_rad: 0.0,
        }).collect();
        o.signals = signal.into_iter().map(|(d, st)| SignalObservation {
            stop_line_s_m: o.ego.s_m + d,
            state: [SignalState::Red, SignalState::Yellow, SignalState::Green][st as usize],
            time_to_change_s: 10.0,
        }).collect();
        o.navigation = nav.map(|(distance_m, lane)| NavigationGoal { distance_m, lane });
        o
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn acc_commands_stay_within_limits_unless_an_emergency_is_flagged(obs in observation()) {
        let p = AccParams::default();
        for protocol in Protocol::ALL.into_iter().filter(|p| p.speed_control() == SpeedControl::Acc) {
            let mut planner =
                build_planner(protocol, PlannerParams::default(), synthetic_fuel_table()).unwrap();
            let d = planner.plan(&obs);
            let a = d.accel_cmd_mps2;
            prop_assert!(a.is_finite());
            prop_assert!(a <= p.accel_max_mps2);
            let acc = d.explanation.acc.expect("ACC explained");
            prop_assert_eq!(d.fallback, acc.emergency);
            if d.fallback {
                prop_assert!(a >= -p.emergency_decel_mps2);
            } else {
                prop_assert!(a >= -p.decel_max_mps2, "{} m/s² without the flag", a);
            }
        }
    }
}
