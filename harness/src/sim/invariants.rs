//! Invariants of a run, checked every FMU step: a run that breaks one is failed, never "ok".
//!
//! - **On the route**: the ego's centre is in a lane that exists where it is. Being in a lane
//!   past the point where the route drops it is a *missed exit* (the lane diverges onto another
//!   road) or *driving past a lane's end* (a lane drop).
//! - **Signals**: the front bumper does not cross a stop line while its signal is red (yellow is
//!   legal). Running a red light is also a safety event: the master loop does not stop there
//!   but counts every crossing (`RunFigures::red_lights_run`, `red_lights_run` in
//!   summary.json, results and the regress rules) and fails the run at its end with the first.
//! - **Physical plausibility of the FMU's outputs**: every mapped output finite; speed ≥ 0 and
//!   below a limit; the speed change per step bounded by an acceleration limit; fuel rate ≥ 0;
//!   cumulative fuel and distance never decreasing; the distance output consistent with the
//!   speed output (trapezoid over the step).
//! - **The start**: the FMU starts at the map's start speed (a mapping without `initial_speed`
//!   would silently start the ego from the FMU's own initial speed); the ego starts before the
//!   end of the route.
//!
//! The limits are [`PlausibilityParams`], part of `CoSimParams`.

use multicruise_world::Map;
use multicruise_world::map::{LaneEnd, SignalState};
use serde::{Deserialize, Serialize};

/// Limits of the physical-plausibility checks of the FMU's outputs, SI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlausibilityParams {
    /// Largest speed [m/s]. Default 100 m/s (360 km/h).
    pub max_speed_mps: f64,
    /// Most negative speed taken as rounding at standstill [m/s]. Default −0.01 m/s.
    pub min_speed_mps: f64,
    /// Largest |Δv| / h between two communication points [m/s²]. Default 15 m/s² (≈ 1.5 g;
    /// a road car brakes at about 1 g on dry asphalt, and no powertrain accelerates faster).
    pub max_abs_accel_mps2: f64,
    /// Most negative fuel rate taken as rounding [g/s]. Default −1e-9 g/s.
    pub min_fuel_rate_gps: f64,
    /// Largest plausible fuel rate [g/s]. Default 100 g/s (a 500 kW engine at full load burns
    /// about 30 g/s).
    pub max_fuel_rate_gps: f64,
    /// Tolerance of the distance output against the trapezoid of speed over one step [m]:
    /// `|Δd − (v0 + v1)/2 · h| ≤ abs + rel · |Δd|`. Default abs 1 mm.
    pub distance_tolerance_m: f64,
    /// Relative part of that tolerance [-]. Default 0.02.
    pub distance_tolerance_rel: f64,
    /// Largest difference between the FMU's speed after initialisation and the map's start
    /// speed [m/s]. Default 0.05 m/s.
    pub start_speed_tolerance_mps: f64,
}

impl Default for PlausibilityParams {
    fn default() -> Self {
        Self {
            max_speed_mps: 100.0,
            min_speed_mps: -0.01,
            max_abs_accel_mps2: 15.0,
            min_fuel_rate_gps: -1e-9,
            max_fuel_rate_gps: 100.0,
            distance_tolerance_m: 1e-3,
            distance_tolerance_rel: 0.02,
            start_speed_tolerance_mps: 0.05,
        }
    }
}

/// A broken invariant: the run fails with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Violation {
    #[error(
        "missed exit at s = {at_m:.1} m: the route continues in lanes 0..{allowed} there, the ego was in lane {lane} (s = {s_m:.1} m, t = {time_s:.2} s)"
    )]
    MissedExit {
        time_s: f64,
        s_m: f64,
        lane: u8,
        at_m: f64,
        allowed: u8,
    },
    #[error(
        "left the road at t = {time_s:.2} s, s = {s_m:.1} m: lane {lane} does not exist there (the road has {lanes} lanes)"
    )]
    OffRoad {
        time_s: f64,
        s_m: f64,
        lane: i64,
        lanes: u8,
    },
    #[error(
        "ran the red light {signal} (stop line at s = {stop_line_m:.1} m) at t = {time_s:.2} s at {speed_mps:.1} m/s"
    )]
    RedLight {
        time_s: f64,
        signal: String,
        stop_line_m: f64,
        speed_mps: f64,
    },
    #[error(
        "implausible FMU output {variable} = {} at t = {time_s:.2} s: {rule} (limits: CoSimParams::plausibility)",
        fmt_value(*.value)
    )]
    Implausible {
        time_s: f64,
        variable: String,
        value: f64,
        rule: String,
    },
    #[error(
        "the FMU starts at {fmu_mps:.3} m/s but the map starts the ego at {map_mps:.3} m/s: bind the FMU's initial-speed parameter to the signal `initial_speed` in the mapping (harness/data/README.md)"
    )]
    StartSpeed { fmu_mps: f64, map_mps: f64 },
    #[error(
        "the ego starts at s = {start_m:.1} m, at or past the end of the route ({route_m:.1} m): nothing to drive"
    )]
    StartsAtEnd { start_m: f64, route_m: f64 },
}

/// A value as a person reads it: plain for ordinary magnitudes, in e-notation for huge or
/// tiny ones (`1e300`, not 301 digits).
fn fmt_value(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e9).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Checks the start: the ego before the end of the route, the FMU at the map's start speed.
pub fn check_start(map: &Map, fmu_speed_mps: f64, p: &PlausibilityParams) -> Result<(), Violation> {
    let route_m = map.length_m();
    if map.ego_start.s_m >= route_m {
        return Err(Violation::StartsAtEnd {
            start_m: map.ego_start.s_m,
            route_m,
        });
    }
    if (fmu_speed_mps - map.ego_start.speed_mps).abs() > p.start_speed_tolerance_mps {
        return Err(Violation::StartSpeed {
            fmu_mps: fmu_speed_mps,
            map_mps: map.ego_start.speed_mps,
        });
    }
    Ok(())
}

/// Lane index of a lateral position `y_m` [m from the right road edge] (negative: off the
/// road to the right).
pub fn lane_of(y_m: f64, lane_width_m: f64) -> i64 {
    (y_m / lane_width_m).floor() as i64
}

/// Checks that the ego's centre at `y_m` is in a lane that exists at `s_m`.
pub fn check_on_route(map: &Map, time_s: f64, s_m: f64, y_m: f64) -> Result<(), Violation> {
    let lane = lane_of(y_m, map.lane_width_m);
    let lanes = map.road_at(s_m).lanes;
    if let Ok(l) = u8::try_from(lane)
        && map.lane_exists(l, s_m)
    {
        return Ok(());
    }
    // A lane the ego was in that ended behind it: where and how did it end?
    let ended = u8::try_from(lane)
        .ok()
        .and_then(|l| {
            map.lane_intervals(l)
                .iter()
                .rev()
                .find(|iv| iv.end_m <= s_m)
                .map(|iv| (l, *iv))
        })
        .filter(|(_, iv)| iv.end == LaneEnd::Diverge);
    match ended {
        Some((l, iv)) => Err(Violation::MissedExit {
            time_s,
            s_m,
            lane: l,
            at_m: iv.end_m,
            allowed: map.road_at(iv.end_m).lanes,
        }),
        None => Err(Violation::OffRoad {
            time_s,
            s_m,
            lane,
            lanes,
        }),
    }
}

/// Checks the stop lines the front bumper crossed going from `s0_m` to `s1_m` during the step
/// that ended at `time_s`: none may be red then.
pub fn check_signals(
    map: &Map,
    time_s: f64,
    s0_m: f64,
    s1_m: f64,
    speed_mps: f64,
) -> Result<(), Violation> {
    let first = map.signals.partition_point(|sg| sg.stop_line_m <= s0_m);
    for sg in map.signals[first..]
        .iter()
        .take_while(|sg| sg.stop_line_m <= s1_m)
    {
        if sg.plan.state_at(time_s).0 == SignalState::Red {
            return Err(Violation::RedLight {
                time_s,
                signal: sg.name.clone(),
                stop_line_m: sg.stop_line_m,
                speed_mps,
            });
        }
    }
    Ok(())
}

/// One FMU step's outputs, SI: what [`check_step`] judges.
#[derive(Debug, Clone, Copy)]
pub struct StepOutputs {
    /// Time at the end of the step [s].
    pub time_s: f64,
    /// Step size [s].
    pub h_s: f64,
    /// Speed before and after [m/s].
    pub v0_mps: f64,
    pub v1_mps: f64,
    /// Fuel rate after [g/s].
    pub fuel_rate_gps: f64,
    /// Cumulative fuel before and after [g], when mapped.
    pub fuel_mass_g: Option<(f64, f64)>,
    /// Distance output before and after [m], when mapped.
    pub distance_m: Option<(f64, f64)>,
}

/// Checks one step's outputs against the limits; `name` gives the FMU variable of a signal.
pub fn check_step(
    o: &StepOutputs,
    p: &PlausibilityParams,
    name: &dyn Fn(crate::fmu::Signal) -> String,
) -> Result<(), Violation> {
    use crate::fmu::Signal;
    let bad = |signal: Signal, value: f64, rule: String| Violation::Implausible {
        time_s: o.time_s,
        variable: name(signal),
        value,
        rule,
    };
    let v = o.v1_mps;
    if !(p.min_speed_mps..=p.max_speed_mps).contains(&v) {
        let rule = format!(
            "speed must be finite and in [{}, {}] m/s",
            p.min_speed_mps, p.max_speed_mps
        );
        return Err(bad(Signal::VehicleSpeed, v, rule));
    }
    let accel = (o.v1_mps - o.v0_mps) / o.h_s;
    if accel.abs() > p.max_abs_accel_mps2 {
        let rule = format!(
            "speed changed by {:.3} m/s in {} s ({accel:.1} m/s², more than ±{} m/s²)",
            o.v1_mps - o.v0_mps,
            o.h_s,
            p.max_abs_accel_mps2
        );
        return Err(bad(Signal::VehicleSpeed, v, rule));
    }
    let fr = o.fuel_rate_gps;
    if !(p.min_fuel_rate_gps..=p.max_fuel_rate_gps).contains(&fr) {
        let rule = format!(
            "fuel rate must be finite, ≥ 0 and ≤ {} g/s",
            p.max_fuel_rate_gps
        );
        return Err(bad(Signal::FuelRate, fr, rule));
    }
    if let Some((m0, m1)) = o.fuel_mass_g
        && (m1 - m0).partial_cmp(&-1e-9) != Some(std::cmp::Ordering::Greater)
    {
        let rule = format!("cumulative fuel must not decrease (was {m0} g)");
        return Err(bad(Signal::FuelMass, m1, rule));
    }
    if let Some((d0, d1)) = o.distance_m {
        let step = d1 - d0;
        let expected = 0.5 * (o.v0_mps + o.v1_mps) * o.h_s;
        let tol = p.distance_tolerance_m + p.distance_tolerance_rel * step.abs();
        let within = (step - expected).abs() <= tol;
        if !within {
            let rule = format!(
                "distance advanced {step:.4} m in {} s while the speed output gives {expected:.4} m",
                o.h_s
            );
            return Err(bad(Signal::Distance, d1, rule));
        }
    }
    Ok(())
}

/// Every mapped output must be finite.
pub fn check_finite(time_s: f64, variable: &str, value: f64) -> Result<(), Violation> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Violation::Implausible {
            time_s,
            variable: variable.to_owned(),
            value,
            rule: "every output must be a finite number".into(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmu::Signal;

    fn map() -> Map {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../tests/fixtures/maps/short_mixed.toml"
        ))
        .unwrap();
        Map::from_toml_str(&text, "short_mixed.toml").unwrap()
    }

    #[test]
    fn a_lane_past_the_diverge_is_a_missed_exit_and_beyond_the_road_is_off_road() {
        let m = map();
        // The 3-lane highway (900–2900 m) then the 1-lane off-ramp.
        let w = m.lane_width_m;
        assert_eq!(check_on_route(&m, 1.0, 2000.0, 2.5 * w), Ok(()));
        assert_eq!(check_on_route(&m, 1.0, 3000.0, 0.5 * w), Ok(()));
        match check_on_route(&m, 90.0, 3000.0, 1.5 * w) {
            Err(Violation::MissedExit {
                lane: 1,
                at_m,
                allowed: 1,
                ..
            }) => assert_eq!(at_m, 2900.0),
            other => panic!("{other:?}"),
        }
        let e = check_on_route(&m, 1.0, 2000.0, -0.2).unwrap_err();
        assert!(matches!(e, Violation::OffRoad { lane: -1, .. }), "{e}");
        assert!(e.to_string().contains("left the road"), "{e}");
    }

    #[test]
    fn crossing_a_stop_line_on_red_is_a_violation_on_yellow_or_green_not() {
        let m = map();
        let plan = m.signals[0].plan;
        let line = m.signals[0].stop_line_m;
        // Green at the offset, red after green + yellow.
        let green_t = plan.offset_s + 1.0;
        let red_t = plan.offset_s + plan.green_s + plan.yellow_s + 1.0;
        let yellow_t = plan.offset_s + plan.green_s + 1.0;
        assert_eq!(
            check_signals(&m, green_t, line - 0.1, line + 0.1, 10.0),
            Ok(())
        );
        assert_eq!(
            check_signals(&m, yellow_t, line - 0.1, line + 0.1, 10.0),
            Ok(())
        );
        let e = check_signals(&m, red_t, line - 0.1, line + 0.1, 10.7).unwrap_err();
        assert!(e.to_string().contains("ran the red light"), "{e}");
        // Standing at the line, or short of it, on red is fine.
        assert_eq!(
            check_signals(&m, red_t, line - 1.0, line - 0.5, 0.5),
            Ok(())
        );
        assert_eq!(check_signals(&m, red_t, line, line, 0.0), Ok(()));
    }

    #[test]
    fn implausible_outputs_name_the_variable_time_and_value() {
        let p = PlausibilityParams::default();
        let ok = StepOutputs {
            time_s: 5.01,
            h_s: 0.01,
            v0_mps: 20.0,
            v1_mps: 20.02,
            fuel_rate_gps: 1.2,
            fuel_mass_g: Some((10.0, 10.012)),
            distance_m: Some((100.0, 100.2001)),
        };
        let name = |s: Signal| format!("var_{}", s.name());
        assert_eq!(check_step(&ok, &p, &name), Ok(()));
        let cases = [
            StepOutputs {
                v1_mps: 1e300,
                ..ok
            },
            StepOutputs {
                v1_mps: f64::NAN,
                ..ok
            },
            StepOutputs { v1_mps: 21.0, ..ok },
            StepOutputs {
                fuel_rate_gps: -50.0,
                ..ok
            },
            StepOutputs {
                fuel_rate_gps: f64::INFINITY,
                ..ok
            },
            StepOutputs {
                fuel_mass_g: Some((10.0, 9.0)),
                ..ok
            },
            StepOutputs {
                distance_m: Some((100.0, 101.0)),
                ..ok
            },
        ];
        let expect = [
            "vehicle_speed",
            "vehicle_speed",
            "vehicle_speed",
            "fuel_rate",
            "fuel_rate",
            "fuel_mass",
            "distance",
        ];
        for (o, var) in cases.iter().zip(expect) {
            let e = check_step(o, &p, &name).unwrap_err();
            let text = e.to_string();
            assert!(
                text.contains(&format!("var_{var}")) && text.contains("t = 5.01 s"),
                "{text}"
            );
        }
        let e = check_step(&cases[0], &p, &name).unwrap_err().to_string();
        assert!(e.contains("= 1e300 at"), "{e}");
        assert!(check_finite(1.0, "x", f64::NEG_INFINITY).is_err());
    }

    #[test]
    fn the_start_must_match_the_map() {
        let m = map();
        let p = PlausibilityParams::default();
        assert_eq!(check_start(&m, m.ego_start.speed_mps, &p), Ok(()));
        let e = check_start(&m, 5.0, &p).unwrap_err();
        assert!(e.to_string().contains("initial_speed"), "{e}");
    }
}
