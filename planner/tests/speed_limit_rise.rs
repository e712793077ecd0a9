//! A speed-limit rise ahead (Map A: the 72 km/h on-ramp becomes the 105 km/h highway) must not
//! make Eco-Cruise slow down behind a lead that keeps its speed. Before the road table held the
//! lowest cap from the ego onwards, Γ charged a candidate that crossed the rise with the
//! progress shortfall and terminal deficit against the higher cap, so every tick preferred the
//! candidate that stayed short of the rise, and the ego came to a stop at it (issue 9).

use multicruise_planner::observation::{LaneObservation, PreviewPoint, VehicleObservation};
use multicruise_planner::testing::{empty_road, kmh, synthetic_fuel_table};
use multicruise_planner::{LaneFollowing, Planner, PlannerParams};

const RISE_AT_M: f64 = 1150.0;

fn limit_at(s_m: f64) -> f64 {
    if s_m < RISE_AT_M {
        kmh(72.0)
    } else {
        kmh(105.0)
    }
}

/// The preview as the harness gives it: every 10 m over 400 m from the ego.
fn preview(ego_s_m: f64) -> Vec<PreviewPoint> {
    (0..=40)
        .map(|i| {
            let s_m = ego_s_m + 10.0 * f64::from(i);
            PreviewPoint {
                s_m,
                speed_limit_mps: limit_at(s_m),
                curvature_per_m: 0.0,
                grade_rad: 0.0,
            }
        })
        .collect()
}

#[test]
fn a_limit_rise_ahead_does_not_slow_the_ego_behind_a_steady_lead() {
    let mut planner = LaneFollowing::new(PlannerParams::default(), synthetic_fuel_table()).unwrap();
    let dt = 0.1;
    let lead_v = 16.8;
    // Map A moderate seed 1 at t = 322 s: 16.86 m/s, 27.6 m behind a 12 m truck at 16.8 m/s.
    let (mut s, mut v, mut a) = (1000.0_f64, 16.86_f64, 0.0_f64);
    let mut lead_rear = s + 27.6;
    let mut min_v = v;
    for k in 0..200 {
        let mut obs = empty_road(1, 0, v, kmh(72.0));
        obs.time_s = 100.0 + f64::from(k) * dt;
        obs.ego.s_m = s;
        obs.ego.a_mps2 = a;
        obs.road_preview = preview(s);
        obs.current_lane = LaneObservation {
            enterable: true,
            lead: Some(VehicleObservation {
                gap_m: lead_rear - s,
                v_mps: lead_v,
                a_mps2: 0.0,
                length_m: 12.0,
            }),
            rear: None,
        };
        let d = planner.plan(&obs);
        assert!(!d.fallback, "fallback at t = {:.1} s", obs.time_s);
        a = d.accel_cmd_mps2;
        v = (v + a * dt).max(0.0);
        s += v * dt;
        lead_rear += lead_v * dt;
        min_v = min_v.min(v);
    }
    assert!(
        s > RISE_AT_M + 100.0,
        "the ego got only to {s:.1} m in 20 s"
    );
    assert!(
        min_v > 15.5,
        "the ego slowed to {min_v:.2} m/s before the rise"
    );
}
