//! Adaptive cruise control (ACC) as production cars ship it: the speed-control baseline that
//! Eco-Cruise is compared with. No fuel term, no road preview, friction brakes. Each equation is
//! one function.
//!
//! ```text
//! speed control  a_v   = k0 · (v_set − v)                                  (set speed)
//! gap control    a_g   = k1 · (s − s0 − τ·v) + k2 · (v_lead − v)           (constant time gap)
//! approach       a_app = −(v − v_lead)² / (2 · (s − (s0 + τ·v_lead)))      (closing, |a_app| ≥ b_on)
//! safety         b_req = max((v − v_lead)² / (2·(s − s0)),
//!                            v² / (2·(s − s0 + v_lead² / (2·|a_lead|))))   (b_req ≥ b_on)
//! driver at red  a_r   = −v² / (2 · (d_line − m))                          (|a_r| ≥ b_stop)
//! command        a     = clamp(min(a_v, a_g, a_app, −b_req, a_r), −b_max, a_max)
//! ```
//!
//! * **Set speed** `v_set`: the speed limit at the ego's own position (the limit sign the car
//!   has passed, as traffic-sign recognition sets it). No preview: a lower limit ahead, a curve
//!   ahead or a grade ahead are not anticipated; the ACC reacts once it is there.
//! * **Constant time gap** (Rajamani, *Vehicle Dynamics and Control*, 2nd ed. 2012, ch. 6,
//!   the CTG spacing policy `s0 + τ·v`, string stable for τ > 0 with a lower-level
//!   controller of small lag); the gains are the ones Milanés & Shladover (2014) identified on
//!   a production ACC car ("Modeling cooperative and autonomous adaptive cruise control dynamic
//!   responses using experimental data", Transp. Res. C 48, pp. 285–300): `k0 = 0.4 /s` in
//!   speed control, `k1 = 0.23 /s²`, `k2 = 0.07 /s` in gap control. Speed and gap control are
//!   combined by taking the lower command (the usual mode switch of a production ACC).
//! * **Approach**: those gains are identified for small deviations around the time gap; for a
//!   lead 42 km/h slower (the paper's simple scenario) the linear gap law alone stays positive
//!   until the gap error falls to `k2·Δv/k1` ≈ 3.6 m, i.e. it would begin braking only ≈ 52 m
//!   behind the lead while closing at 11.7 m/s. Production ACCs brake early and gently when
//!   closing in; here with the constant deceleration that reaches the lead's speed exactly at
//!   the time-gap spacing (for a lead at constant speed). It, and the safety term, act once
//!   they need at least `b_on` = `approach_onset_decel` (0.5 m/s²): active from the first mm/s
//!   of closing they would cap the command at ≈ 0 and never let the ego close a large gap.
//! * **Radar range** 150 m (the figure of issue 9; ISO 15622 asks the detection range to cover
//!   the largest time gap at the highest set speed, 2.2 s · 50 m/s = 110 m): a lead farther
//!   away is ignored, so is every vehicle outside the ego's lane (or the two lanes it
//!   straddles).
//! * **Limits** (ISO 15622:2018 / ISO 22179:2009 for full-range ACC): average
//!   acceleration ≤ 2 m/s², deceleration ≤ 3.5 m/s² at speeds above 20 m/s (5 m/s² allowed
//!   below 5 m/s, the stricter bound is used throughout). Time gap 1.5 s (ISO 15622 allows
//!   0.8–2.2 s; 1.5 s equals the planner's `τ`). Not modelled: ISO 15622's jerk limit
//!   (the planner is stateless between ticks but for its lane-change machine).
//! * **Emergency**: when the kinematic safety term needs more than `b_max` (a cut-in, a lead
//!   braking hard, a red light appearing late), the command goes up to `emergency_decel` and
//!   the decision is flagged as the fallback — what the driver or an AEB system does beyond the
//!   ACC's authority.
//! * **Red lights**: a production ACC does not see traffic signals; the driver does. Runs with
//!   signals must obey them, so the driver model here stops for a red stop line (and for a
//!   yellow one if the stop needs at most `yellow_stop_decel`, the ITE yellow-interval
//!   deceleration of 10 ft/s² ≈ 3 m/s², the rule Eco-Cruise uses with `|a_min|`): the
//!   driver starts braking when the constant deceleration needed to stop `m` short of the line
//!   reaches `driver_stop_decel` (2 m/s², comfortable), and holds that stop until the light
//!   turns green. On green the ACC resumes.

use crate::observation::{SignalObservation, SignalState};
use crate::params::ParamsError;
use serde::{Deserialize, Serialize};

/// Distance [m] below which the stopping-distance terms stop shrinking their denominator, so
/// that an overlap or an overshoot brakes hard but finitely.
pub const MIN_STOP_DISTANCE_M: f64 = 0.01;

/// Length [m] of the zone before the driver's stopping point in which it always brakes (so a
/// stop that is nearly done is finished, and held, rather than released and re-approached).
pub const HOLD_ZONE_M: f64 = 1.0;

/// ACC and driver-model parameters. Units in the names; sources in the module docs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AccParams {
    /// Radar range [m], default 150 m: leads farther away are ignored.
    pub radar_range_m: f64,
    /// Time gap τ [s], default 1.5 s (ISO 15622: 0.8–2.2 s).
    pub time_gap_s: f64,
    /// Standstill gap s0 [m], default 2 m (the planner's `following.standstill_gap_m`).
    pub standstill_gap_m: f64,
    /// Speed-control gain k0 [1/s], default 0.4 (Milanés & Shladover 2014).
    pub speed_gain_per_s: f64,
    /// Gap-error gain k1 [1/s²], default 0.23 (Milanés & Shladover 2014).
    pub gap_gain_per_s2: f64,
    /// Speed-difference gain k2 [1/s], default 0.07 (Milanés & Shladover 2014).
    pub speed_diff_gain_per_s: f64,
    /// Deceleration [m/s², positive] from which the approach and safety terms brake for a lead
    /// closed in on, default 0.5 (a gentle early brake; below it the gap law acts alone).
    pub approach_onset_decel_mps2: f64,
    /// Largest acceleration command [m/s²], default 2 (ISO 15622).
    pub accel_max_mps2: f64,
    /// Largest deceleration in normal control [m/s²], positive, default 3.5 (ISO 15622 /
    /// ISO 22179 above 20 m/s).
    pub decel_max_mps2: f64,
    /// Largest deceleration in an emergency (driver / AEB beyond the ACC's authority) [m/s²],
    /// positive, default 8 (the planner's `fallback.max_decel_mps2`, dry-road full braking).
    pub emergency_decel_mps2: f64,
    /// Deceleration [m/s²], positive, at which the driver starts braking for a red light:
    /// default 2 (comfortable; the planner's `following.stop_line_decel_mps2`).
    pub driver_stop_decel_mps2: f64,
    /// The driver stops for a yellow light if that needs at most this deceleration [m/s²],
    /// positive, default 3 (ITE: 10 ft/s²).
    pub yellow_stop_decel_mps2: f64,
    /// Distance short of the stop line the driver aims to stop at [m], default 2 m.
    pub stop_line_margin_m: f64,
}

impl Default for AccParams {
    fn default() -> Self {
        Self {
            radar_range_m: 150.0,
            time_gap_s: 1.5,
            standstill_gap_m: 2.0,
            speed_gain_per_s: 0.4,
            gap_gain_per_s2: 0.23,
            speed_diff_gain_per_s: 0.07,
            approach_onset_decel_mps2: 0.5,
            accel_max_mps2: 2.0,
            decel_max_mps2: 3.5,
            emergency_decel_mps2: 8.0,
            driver_stop_decel_mps2: 2.0,
            yellow_stop_decel_mps2: 3.0,
            stop_line_margin_m: 2.0,
        }
    }
}

impl AccParams {
    /// Checks every field against its allowed range (fields named `acc.…`).
    pub fn validate(&self) -> Result<(), ParamsError> {
        let pos = "must be finite and > 0";
        let nonneg = "must be finite and ≥ 0";
        let checks: [(&'static str, f64, bool, &'static str); 13] = [
            (
                "acc.radar_range_m",
                self.radar_range_m,
                self.radar_range_m > 0.0,
                pos,
            ),
            (
                "acc.time_gap_s",
                self.time_gap_s,
                self.time_gap_s > 0.0,
                pos,
            ),
            (
                "acc.standstill_gap_m",
                self.standstill_gap_m,
                self.standstill_gap_m >= 0.0,
                nonneg,
            ),
            (
                "acc.speed_gain_per_s",
                self.speed_gain_per_s,
                self.speed_gain_per_s > 0.0,
                pos,
            ),
            (
                "acc.gap_gain_per_s2",
                self.gap_gain_per_s2,
                self.gap_gain_per_s2 > 0.0,
                pos,
            ),
            (
                "acc.speed_diff_gain_per_s",
                self.speed_diff_gain_per_s,
                self.speed_diff_gain_per_s >= 0.0,
                nonneg,
            ),
            (
                "acc.approach_onset_decel_mps2",
                self.approach_onset_decel_mps2,
                self.approach_onset_decel_mps2 >= 0.0,
                nonneg,
            ),
            (
                "acc.accel_max_mps2",
                self.accel_max_mps2,
                self.accel_max_mps2 > 0.0,
                pos,
            ),
            (
                "acc.decel_max_mps2",
                self.decel_max_mps2,
                self.decel_max_mps2 > 0.0,
                pos,
            ),
            (
                "acc.emergency_decel_mps2",
                self.emergency_decel_mps2,
                self.emergency_decel_mps2 >= self.decel_max_mps2,
                "must be finite and ≥ acc.decel_max_mps2",
            ),
            (
                "acc.driver_stop_decel_mps2",
                self.driver_stop_decel_mps2,
                self.driver_stop_decel_mps2 > 0.0
                    && self.driver_stop_decel_mps2 <= self.decel_max_mps2,
                "must be finite, > 0 and ≤ acc.decel_max_mps2",
            ),
            (
                "acc.yellow_stop_decel_mps2",
                self.yellow_stop_decel_mps2,
                self.yellow_stop_decel_mps2 > 0.0,
                pos,
            ),
            (
                "acc.stop_line_margin_m",
                self.stop_line_margin_m,
                self.stop_line_margin_m >= 0.0,
                nonneg,
            ),
        ];
        for (field, value, ok, allowed) in checks {
            if !(ok && value.is_finite()) {
                return Err(ParamsError {
                    field,
                    value,
                    allowed,
                });
            }
        }
        Ok(())
    }
}

/// A vehicle ahead as the radar sees it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AccLead {
    /// Bumper-to-bumper gap [m].
    pub gap_m: f64,
    /// Speed [m/s].
    pub v_mps: f64,
    /// Acceleration [m/s²].
    pub a_mps2: f64,
}

/// Which term sets the command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AccMode {
    /// Holding or regaining the set speed (no lead in range, or a lead far enough).
    SpeedControl,
    /// Following or approaching a lead.
    GapControl,
    /// The driver brakes for (or holds at) a red or yellow stop line.
    DriverStop,
}

/// One ACC command with what it was computed from (logged in the explanation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AccCommand {
    /// Acceleration command [m/s²]: within `[−decel_max, accel_max]`, or
    /// `[−emergency_decel, accel_max]` when `emergency`.
    pub accel_cmd_mps2: f64,
    /// Which term set the command.
    pub mode: AccMode,
    /// More deceleration than `decel_max` was needed (driver / AEB intervention).
    pub emergency: bool,
    /// Set speed [m/s].
    pub set_speed_mps: f64,
    /// Gap to the lead that constrains the command most, if one is in radar range [m].
    pub lead_gap_m: Option<f64>,
    /// Its speed [m/s].
    pub lead_v_mps: Option<f64>,
    /// Desired gap `s0 + τ·v` at the ego's speed [m].
    pub desired_gap_m: f64,
    /// Distance to the stop line the driver stops for, if any [m].
    pub stop_line_distance_m: Option<f64>,
}

/// Speed control: `k0 · (v_set − v)` [m/s²].
pub fn speed_control_accel_mps2(p: &AccParams, v_mps: f64, set_speed_mps: f64) -> f64 {
    p.speed_gain_per_s * (set_speed_mps - v_mps)
}

/// Constant-time-gap spacing `s0 + τ·v` [m].
pub fn desired_gap_m(p: &AccParams, v_mps: f64) -> f64 {
    p.standstill_gap_m + p.time_gap_s * v_mps
}

/// Gap control: `k1 · (s − s0 − τ·v) + k2 · (v_lead − v)` [m/s²].
pub fn gap_control_accel_mps2(p: &AccParams, v_mps: f64, lead: &AccLead) -> f64 {
    p.gap_gain_per_s2 * (lead.gap_m - desired_gap_m(p, v_mps))
        + p.speed_diff_gain_per_s * (lead.v_mps - v_mps)
}

/// Approach: the constant deceleration [m/s², < 0] that reaches the lead's speed exactly at the
/// time-gap spacing at that speed, while closing in from beyond it, once it needs at least
/// `approach_onset_decel`; `None` otherwise (then gap control alone acts: a small closing
/// speed is its regime, and an approach term active from the first mm/s of closing would cap
/// the command at ≈ 0 and never let the ego close a large gap).
pub fn approach_accel_mps2(p: &AccParams, v_mps: f64, lead: &AccLead) -> Option<f64> {
    let closing = v_mps - lead.v_mps;
    let room = lead.gap_m - desired_gap_m(p, lead.v_mps);
    if closing <= 0.0 || room <= 0.0 {
        return None;
    }
    let decel = closing * closing / (2.0 * room);
    (decel >= p.approach_onset_decel_mps2).then_some(-decel)
}

/// Safety: the deceleration [m/s², ≥ 0] needed to stay `s0` behind the lead — the larger of
/// matching its speed (lead at constant speed) and stopping behind where it stops (lead
/// braking at its current deceleration).
pub fn required_decel_mps2(p: &AccParams, v_mps: f64, lead: &AccLead) -> f64 {
    let room = (lead.gap_m - p.standstill_gap_m).max(MIN_STOP_DISTANCE_M);
    let closing = v_mps - lead.v_mps;
    let matching = if closing > 0.0 {
        closing * closing / (2.0 * room)
    } else {
        0.0
    };
    let stopping = if lead.a_mps2 < 0.0 {
        let lead_stop_m = lead.v_mps * lead.v_mps / (2.0 * -lead.a_mps2);
        v_mps * v_mps / (2.0 * (room + lead_stop_m))
    } else {
        0.0
    };
    matching.max(stopping)
}

/// The constant deceleration [m/s², ≥ 0] that stops the ego `margin` short of a stop line
/// `line_distance_m` ahead.
pub fn stop_decel_mps2(p: &AccParams, v_mps: f64, line_distance_m: f64) -> f64 {
    let room = (line_distance_m - p.stop_line_margin_m).max(MIN_STOP_DISTANCE_M);
    v_mps * v_mps / (2.0 * room)
}

/// The deceleration [m/s², ≥ 0] the driver brakes with for a stop line `line_distance_m`
/// ahead: [`stop_decel_mps2`], and at least `driver_stop_decel` once at or past the point it
/// aims at while still rolling (to finish the stop there); 0 when standing.
pub fn driver_brake_decel_mps2(p: &AccParams, v_mps: f64, line_distance_m: f64) -> f64 {
    if v_mps <= 0.0 {
        0.0
    } else if line_distance_m - p.stop_line_margin_m <= MIN_STOP_DISTANCE_M {
        stop_decel_mps2(p, v_mps, line_distance_m).max(p.driver_stop_decel_mps2)
    } else {
        stop_decel_mps2(p, v_mps, line_distance_m)
    }
}

/// Whether the driver stops for `signal` [m ahead of the front bumper: `line_distance_m`]: red
/// always; yellow if that needs at most `yellow_stop_decel`; never for green or a line passed.
pub fn driver_stops_for(
    p: &AccParams,
    signal: SignalState,
    v_mps: f64,
    line_distance_m: f64,
) -> bool {
    if line_distance_m < 0.0 {
        return false;
    }
    match signal {
        SignalState::Red => true,
        SignalState::Yellow => {
            line_distance_m >= p.stop_line_margin_m
                && stop_decel_mps2(p, v_mps, line_distance_m) <= p.yellow_stop_decel_mps2
        }
        SignalState::Green => false,
    }
}

/// Whether the driver is braking for a stop line it stops for: once the needed deceleration
/// reaches `driver_stop_decel`, and throughout the last [`HOLD_ZONE_M`] before the point it
/// aims at (where it brakes to, and holds, the stop).
pub fn driver_brakes(p: &AccParams, v_mps: f64, line_distance_m: f64) -> bool {
    line_distance_m <= p.stop_line_margin_m + HOLD_ZONE_M
        || stop_decel_mps2(p, v_mps, line_distance_m) >= p.driver_stop_decel_mps2
}

/// Distance [m] from the front bumper at `ego_front_s_m` to the nearest stop line the driver
/// stops for, if any.
pub fn stop_line_distance_m(
    p: &AccParams,
    signals: &[SignalObservation],
    ego_front_s_m: f64,
    v_mps: f64,
) -> Option<f64> {
    signals
        .iter()
        .map(|s| (s.state, s.stop_line_s_m - ego_front_s_m))
        .filter(|&(state, d)| driver_stops_for(p, state, v_mps, d))
        .map(|(_, d)| d)
        .min_by(f64::total_cmp)
}

/// The ACC command at speed `v_mps` with set speed `set_speed_mps`, behind `leads` (those
/// beyond the radar range are ignored), with the driver's stop line `stop_line_m` ahead.
pub fn command(
    p: &AccParams,
    v_mps: f64,
    set_speed_mps: f64,
    leads: &[AccLead],
    stop_line_m: Option<f64>,
) -> AccCommand {
    let mut accel = speed_control_accel_mps2(p, v_mps, set_speed_mps);
    let mut mode = AccMode::SpeedControl;
    let mut needed_decel: f64 = 0.0;
    let mut constraining: Option<(f64, &AccLead)> = None;
    for lead in leads.iter().filter(|l| l.gap_m <= p.radar_range_m) {
        let required = required_decel_mps2(p, v_mps, lead);
        needed_decel = needed_decel.max(required);
        let mut a = gap_control_accel_mps2(p, v_mps, lead);
        if let Some(approach) = approach_accel_mps2(p, v_mps, lead) {
            a = a.min(approach);
        }
        if required >= p.approach_onset_decel_mps2 {
            a = a.min(-required);
        }
        if constraining.is_none_or(|(best, _)| a < best) {
            constraining = Some((a, lead));
        }
    }
    if let Some((a, _)) = constraining {
        if a < accel {
            accel = a;
            mode = AccMode::GapControl;
        }
    }
    let stop_line_distance_m = stop_line_m;
    if let Some(d) = stop_line_m {
        if driver_brakes(p, v_mps, d) {
            let decel = driver_brake_decel_mps2(p, v_mps, d);
            needed_decel = needed_decel.max(decel);
            if -decel <= accel {
                accel = -decel;
                mode = AccMode::DriverStop;
            }
        }
    }
    let emergency = needed_decel > p.decel_max_mps2;
    let floor = if emergency {
        p.emergency_decel_mps2
    } else {
        p.decel_max_mps2
    };
    AccCommand {
        accel_cmd_mps2: accel.clamp(-floor, p.accel_max_mps2),
        mode,
        emergency,
        set_speed_mps,
        lead_gap_m: constraining.map(|(_, l)| l.gap_m),
        lead_v_mps: constraining.map(|(_, l)| l.v_mps),
        desired_gap_m: desired_gap_m(p, v_mps),
        stop_line_distance_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lead(gap_m: f64, v_mps: f64, a_mps2: f64) -> AccLead {
        AccLead {
            gap_m,
            v_mps,
            a_mps2,
        }
    }

    #[test]
    fn defaults_validate_and_bad_values_name_the_field() {
        assert!(AccParams::default().validate().is_ok());
        let bad = AccParams {
            time_gap_s: -1.0,
            ..AccParams::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "acc.time_gap_s");
        let bad = AccParams {
            emergency_decel_mps2: 2.0,
            ..AccParams::default()
        };
        assert_eq!(
            bad.validate().unwrap_err().field,
            "acc.emergency_decel_mps2"
        );
    }

    #[test]
    fn free_road_holds_the_set_speed_and_regains_it() {
        let p = AccParams::default();
        let c = command(&p, 30.0, 30.0, &[], None);
        assert_eq!(c.accel_cmd_mps2, 0.0);
        assert_eq!(c.mode, AccMode::SpeedControl);
        // Far below the set speed: limited to a_max; above: braking, limited to b_max.
        assert_eq!(command(&p, 10.0, 30.0, &[], None).accel_cmd_mps2, 2.0);
        assert_eq!(command(&p, 30.0, 10.0, &[], None).accel_cmd_mps2, -3.5);
    }

    #[test]
    fn equilibrium_at_the_time_gap_is_zero_command() {
        let p = AccParams::default();
        let v = 20.0;
        let l = lead(desired_gap_m(&p, v), v, 0.0);
        assert!(gap_control_accel_mps2(&p, v, &l).abs() < 1e-12);
        let c = command(&p, v, 30.0, &[l], None);
        assert!(c.accel_cmd_mps2.abs() < 1e-12);
        assert_eq!(c.mode, AccMode::GapControl);
    }

    #[test]
    fn a_lead_beyond_radar_range_is_ignored() {
        let p = AccParams::default();
        let far = lead(150.5, 0.0, 0.0);
        let c = command(&p, 30.0, 30.0, &[far], None);
        assert_eq!(c.accel_cmd_mps2, 0.0);
        assert_eq!(c.lead_gap_m, None);
        let near = lead(149.5, 0.0, 0.0);
        assert!(command(&p, 30.0, 30.0, &[near], None).accel_cmd_mps2 < 0.0);
    }

    #[test]
    fn required_decel_flags_an_emergency_only_beyond_b_max() {
        let p = AccParams::default();
        // Closing at 10 m/s with 30 m of room: 100/60 = 1.67 m/s², normal control.
        let c = command(&p, 30.0, 30.0, &[lead(32.0, 20.0, 0.0)], None);
        assert!(!c.emergency);
        assert!(c.accel_cmd_mps2 >= -3.5);
        // Closing at 20 m/s with 20 m of room: 10 m/s², emergency, clamped at 8.
        let c = command(&p, 30.0, 30.0, &[lead(22.0, 10.0, 0.0)], None);
        assert!(c.emergency);
        assert_eq!(c.accel_cmd_mps2, -8.0);
    }

    #[test]
    fn driver_stops_for_red_and_for_a_yellow_it_can_stop_at() {
        let p = AccParams::default();
        assert!(driver_stops_for(&p, SignalState::Red, 30.0, 10.0));
        assert!(!driver_stops_for(&p, SignalState::Red, 30.0, -0.1));
        assert!(!driver_stops_for(&p, SignalState::Green, 30.0, 100.0));
        // 900 / (2 · 148) = 3.04 > 3: proceeds; 900 / (2 · 158) = 2.85: stops.
        assert!(!driver_stops_for(&p, SignalState::Yellow, 30.0, 150.0));
        assert!(driver_stops_for(&p, SignalState::Yellow, 30.0, 160.0));
        // Braking starts when 2 m/s² are needed: 400 / (2 · 98) = 2.04.
        assert!(!driver_brakes(&p, 20.0, 110.0));
        assert!(driver_brakes(&p, 20.0, 100.0));
        // Standing near the line: hold.
        let c = command(&p, 0.0, 30.0, &[], Some(2.5));
        assert_eq!(c.accel_cmd_mps2, 0.0);
        assert_eq!(c.mode, AccMode::DriverStop);
    }
}
