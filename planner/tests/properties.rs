//! Property tests over random observations, and the fuel table's effect on the plan.

use multicruise_planner::observation::{
    LaneObservation, NavigationGoal, Observation, PreviewPoint, SignalObservation, SignalState,
    VehicleObservation,
};
use multicruise_planner::testing::{
    ClosedLoop, SyntheticFuelModel, empty_road, kmh, synthetic_fuel_table,
};
use multicruise_planner::{LaneFollowing, MultiCruise, Planner, PlannerParams};
use proptest::prelude::*;

fn vehicle() -> impl Strategy<Value = Option<VehicleObservation>> {
    proptest::option::of((-10.0..250.0f64, 0.0..40.0f64, -4.0..2.0f64).prop_map(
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
        v in 0.0..40.0f64, a in -4.0..3.0f64, lane_idx in 0usize..3,
        cur in lane(), left in lane(), right in lane(),
        limits in proptest::collection::vec(8.0..36.0f64, 3),
        curv in proptest::collection::vec(-0.02..0.02f64, 3),
        grade in proptest::collection::vec(-0.06..0.06f64, 3),
        signal in proptest::option::of((-20.0..300.0f64, 0u8..3, 0.0..30.0f64)),
        nav in proptest::option::of((0.0..2000.0f64, 0usize..3)),
        t in 0.0..1000.0f64,
    ) -> Observation {
        let mut o = empty_road(3, lane_idx, v, limits[0]);
        o.time_s = t;
        o.ego.a_mps2 = a;
        o.current_lane = cur;
        o.left_lane = o.left_lane.map(|_| left);
        o.right_lane = o.right_lane.map(|_| right);
        o.road_preview = (0..3).map(|i| PreviewPoint {
            s_m: o.ego.s_m - 5.0 + 150.0 * i as f64,
            speed_limit_mps: limits[i],
            curvature_per_m: curv[i],
            grade_rad: grade[i],
        }).collect();
        o.signals = signal.into_iter().map(|(d, st, ttc)| SignalObservation {
            stop_line_s_m: o.ego.s_m + d,
            state: [SignalState::Red, SignalState::Yellow, SignalState::Green][st as usize],
            time_to_change_s: ttc,
        }).collect();
        o.navigation = nav.map(|(distance_m, lane)| NavigationGoal { distance_m, lane });
        o
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn every_command_respects_the_limits(obs in observation()) {
        let params = PlannerParams::default();
        let (a_min, a_max) = (params.limits.accel_min_mps2, params.limits.accel_max_mps2);
        let table = synthetic_fuel_table();
        let planners: [Box<dyn Planner>; 2] = [
            Box::new(MultiCruise::new(params.clone(), table.clone()).unwrap()),
            Box::new(LaneFollowing::new(params.clone(), table).unwrap()),
        ];
        for mut p in planners {
            let d = p.plan(&obs);
            prop_assert!(d.accel_cmd_mps2.is_finite());
            if d.fallback {
                prop_assert!(d.accel_cmd_mps2 >= -params.fallback.max_decel_mps2 - 1e-9);
                prop_assert!(d.accel_cmd_mps2 <= a_max + 1e-9);
                prop_assert!(d.explanation.command_candidate.is_none());
            } else {
                prop_assert!(d.accel_cmd_mps2 >= a_min - 1e-9 && d.accel_cmd_mps2 <= a_max + 1e-9,
                    "command {} outside [{a_min}, {a_max}]", d.accel_cmd_mps2);
            }
            // A change only ever targets an adjacent, enterable lane.
            for e in &d.events {
                if let multicruise_planner::LaneChangeEvent::Started { origin, target, .. } = *e {
                    prop_assert_eq!(origin, obs.ego.lane);
                    prop_assert!(obs.lane(target).is_some_and(|l| l.enterable));
                }
            }
            // The harness logs decisions as JSON.
            prop_assert!(serde_json::to_string(&d).is_ok());
        }
    }
}

#[test]
fn invalid_observation_is_a_flagged_fallback_not_a_panic() {
    let mut obs = empty_road(3, 1, 30.0, 31.0);
    obs.ego.v_mps = f64::NAN;
    let mut p = MultiCruise::new(PlannerParams::default(), synthetic_fuel_table()).unwrap();
    let d = p.plan(&obs);
    assert!(d.fallback);
    assert!(matches!(
        d.explanation.reason,
        multicruise_planner::DecisionReason::InvalidObservation { .. }
    ));
    assert!(d.explanation.reason_text.contains("ego.v_mps"));
    obs = empty_road(3, 1, 30.0, 31.0);
    obs.road_preview.clear();
    assert!(p.plan(&obs).fallback);
}

/// Largest acceleration over a 20 s run from 15 m/s on a free 112 km/h road.
fn max_accel_with(model: SyntheticFuelModel) -> f64 {
    let planner = LaneFollowing::new(PlannerParams::default(), model.table()).unwrap();
    let mut sim = ClosedLoop::new(planner, 1, 0, 15.0, kmh(112.0));
    let mut max_a = f64::NEG_INFINITY;
    sim.run_until(20.0, |_, d| max_a = max_a.max(d.accel_cmd_mps2));
    max_a
}

#[test]
fn steeper_fuel_map_makes_gentler_accelerations() {
    let base = SyntheticFuelModel::default();
    // Fuel per joule tripling above 20 kW of traction power: hard acceleration is expensive.
    let steep = SyntheticFuelModel {
        steep_per_joule_g: 2.0 * base.per_joule_g,
        ..base
    };
    let (a_base, a_steep) = (max_accel_with(base), max_accel_with(steep));
    assert!(a_base > 0.3, "accelerates at all: {a_base}");
    assert!(
        a_steep < a_base - 0.1,
        "steep map {a_steep:.3} vs base {a_base:.3} m/s²"
    );
}
