//! Disturbances of scripted vehicles (map data, opt-in): a speed oscillation around the
//! schedule and braking events. All synthetic: they are test inputs, not measured driving.
//!
//! ```text
//! sine:    v_target(t) = v_schedule(t) + A·sin(2π·t/P + φ)
//! random:  v_target(t) = v_schedule(t) + A·r(t),  r(t) smooth-step interpolation between knots
//!          drawn uniform in [−1, 1] every P/2 (seeded), so |offset| ≤ A and one "period" P
//!          holds about one rise and one fall
//! v_target is clamped at 0.
//! braking: when triggered (at time t or when the front passes s): decelerate at d until v ≤ v_b,
//!          hold v_b for t_hold, accelerate at a_r until back on v_target; then the next event.
//! ```

use serde::Serialize;

use super::error::Checker;
use super::file::{BrakingFile, OscillationFile};
use super::{Map, MapError};
use crate::units::kmh_to_mps;

/// Largest oscillation amplitude accepted [m/s].
pub const MAX_AMPLITUDE_MPS: f64 = 10.0;
/// Period range accepted [s].
pub const PERIOD_RANGE_S: (f64, f64) = (2.0, 3600.0);
/// Largest braking-event deceleration accepted [m/s²] (the traffic's physical limit,
/// [`crate::TrafficParams::max_decel_mps2`] = 9).
pub const MAX_EVENT_DECEL_MPS2: f64 = 9.0;
/// Largest recovery acceleration accepted [m/s²].
pub const MAX_RECOVER_ACCEL_MPS2: f64 = 4.0;
/// Default recovery acceleration [m/s²] after a braking event (synthetic: a moderate car
/// acceleration, inside the IDM's 1.0–1.5 m/s² range of this crate's cars).
pub const DEFAULT_RECOVER_ACCEL_MPS2: f64 = 1.0;

/// Shape of a scripted vehicle's speed oscillation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OscillationShape {
    /// `A·sin(2π·t/P + φ)`.
    Sine,
    /// Smooth seeded random offset in `[−A, A]`, a new knot every `P/2`.
    Random,
}

/// A speed oscillation around the schedule (synthetic).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpeedOscillation {
    /// Shape.
    pub shape: OscillationShape,
    /// Amplitude A [m/s]: the offset stays within ±A (0 = steady).
    pub amplitude_mps: f64,
    /// Period P \[s\].
    pub period_s: f64,
    /// Phase φ \[rad\] (sine only).
    pub phase_rad: f64,
    /// Seed of the random shape (combined with the run's seed and the vehicle's index).
    pub seed: u64,
}

/// What starts a braking event.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BrakingTrigger {
    /// At simulation time t \[s\] (or as soon as the previous event is over).
    AtTime(f64),
    /// When the vehicle's front reaches s \[m\] along the route.
    AtPosition(f64),
}

/// A braking event of a scripted vehicle (synthetic).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BrakingEvent {
    /// When it starts.
    pub trigger: BrakingTrigger,
    /// Deceleration d [m/s²], positive.
    pub decel_mps2: f64,
    /// Speed braked to, v_b [m/s] (0 = a stop).
    pub to_speed_mps: f64,
    /// Time held at v_b \[s\].
    pub hold_s: f64,
    /// Acceleration a_r [m/s²] back to the scheduled speed.
    pub recover_accel_mps2: f64,
}

/// The oscillation offset [m/s] of a sine at time `t_s`.
pub fn sine_offset_mps(amplitude_mps: f64, period_s: f64, phase_rad: f64, t_s: f64) -> f64 {
    amplitude_mps * (std::f64::consts::TAU * t_s / period_s + phase_rad).sin()
}

/// Knot `k` of the random shape, uniform in [−1, 1), from `seed` alone (stateless).
pub fn random_knot(seed: u64, k: u64) -> f64 {
    let mut r = crate::Rng::seed_from_u64(seed ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    r.uniform_in(-1.0, 1.0)
}

/// Smooth step `3x² − 2x³` on [0, 1] (zero slope at both ends).
pub fn smooth_step(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The oscillation offset [m/s] of the random shape at time `t_s` (≥ 0): knots every `P/2`,
/// smooth-step interpolation, scaled by the amplitude.
pub fn random_offset_mps(amplitude_mps: f64, period_s: f64, seed: u64, t_s: f64) -> f64 {
    let h = 0.5 * period_s;
    let x = t_s.max(0.0) / h;
    let k = x.floor();
    let (y0, y1) = (random_knot(seed, k as u64), random_knot(seed, k as u64 + 1));
    amplitude_mps * (y0 + (y1 - y0) * smooth_step(x - k))
}

impl SpeedOscillation {
    /// The offset [m/s] at time `t_s`; `seed` is the stream of the random shape for this vehicle
    /// and run (see [`SpeedOscillation::seed`]).
    pub fn offset_mps(&self, t_s: f64, seed: u64) -> f64 {
        match self.shape {
            OscillationShape::Sine => {
                sine_offset_mps(self.amplitude_mps, self.period_s, self.phase_rad, t_s)
            }
            OscillationShape::Random => {
                random_offset_mps(self.amplitude_mps, self.period_s, seed, t_s)
            }
        }
    }
}

/// Why a map parameter could not be overridden.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("map `{map}`: {field}: {problem}; allowed: {allowed}")]
pub struct MapOverrideError {
    /// The map's name.
    pub map: String,
    /// The parameter.
    pub field: String,
    /// What is wrong.
    pub problem: String,
    /// What would be accepted.
    pub allowed: String,
}

impl Map {
    /// The map with every scripted vehicle's speed-oscillation amplitude set to `amplitude_mps`
    /// [m/s] (0 = steady), for sweeps (e.g. 0, 2, 4 m/s on `maps/disturbed/simple_unsteady.toml`).
    /// Errors if the map has no scripted vehicle with an `oscillation`, or the amplitude is not
    /// in 0–[`MAX_AMPLITUDE_MPS`].
    pub fn with_lead_amplitude(mut self, amplitude_mps: f64) -> Result<Map, MapOverrideError> {
        let err = |problem: String, allowed: String| MapOverrideError {
            map: self.name.clone(),
            field: "scripted[].oscillation.amplitude_mps".into(),
            problem,
            allowed,
        };
        if !(amplitude_mps.is_finite() && (0.0..=MAX_AMPLITUDE_MPS).contains(&amplitude_mps)) {
            return Err(err(
                format!("amplitude {amplitude_mps} m/s"),
                format!("0 to {MAX_AMPLITUDE_MPS} m/s"),
            ));
        }
        let mut n = 0;
        for v in &mut self.scripted {
            if let Some(o) = v.oscillation.as_mut() {
                o.amplitude_mps = amplitude_mps;
                n += 1;
            }
        }
        if n == 0 {
            return Err(err(
                "no scripted vehicle has an oscillation".into(),
                "a map whose [[scripted]] vehicle has `oscillation = { … }`".into(),
            ));
        }
        Ok(self)
    }

    /// The oscillation amplitude [m/s] of the first scripted vehicle that has one.
    pub fn lead_amplitude_mps(&self) -> Option<f64> {
        self.scripted
            .iter()
            .find_map(|v| v.oscillation.map(|o| o.amplitude_mps))
    }
}

/// Checks an oscillation table of `scripted[i]`.
pub(crate) fn check_oscillation(
    field: &str,
    o: &OscillationFile,
    c: &Checker<'_>,
) -> Result<SpeedOscillation, MapError> {
    let f = |n: &str| format!("{field}.{n}");
    c.range(
        &f("amplitude_mps"),
        o.amplitude_mps,
        0.0,
        MAX_AMPLITUDE_MPS,
        "m/s",
    )?;
    c.range(
        &f("period_s"),
        o.period_s,
        PERIOD_RANGE_S.0,
        PERIOD_RANGE_S.1,
        "s",
    )?;
    c.range(&f("phase_deg"), o.phase_deg, -360.0, 360.0, "degrees")?;
    if o.shape == OscillationShape::Sine && o.seed != 0 {
        return Err(c.invalid(
            f("seed"),
            "a seed for a sine oscillation",
            "seed only with shape = \"random\"",
        ));
    }
    Ok(SpeedOscillation {
        shape: o.shape,
        amplitude_mps: o.amplitude_mps,
        period_s: o.period_s,
        phase_rad: o.phase_deg.to_radians(),
        seed: o.seed,
    })
}

/// Checks braking event `j` of `scripted[i]` (`field` = `scripted[i].braking[j]`).
pub(crate) fn check_braking(
    map: &Map,
    field: &str,
    b: &BrakingFile,
    c: &Checker<'_>,
) -> Result<BrakingEvent, MapError> {
    let f = |n: &str| format!("{field}.{n}");
    let trigger = match (b.at_t_s, b.at_s_m) {
        (Some(t), None) => {
            c.range(&f("at_t_s"), t, 0.0, 1.0e6, "s")?;
            BrakingTrigger::AtTime(t)
        }
        (None, Some(s)) => {
            c.range(&f("at_s_m"), s, 0.0, map.length_m(), "m (within the route)")?;
            BrakingTrigger::AtPosition(s)
        }
        _ => {
            return Err(c.invalid(
                field,
                "needs exactly one of at_t_s and at_s_m",
                "at_t_s = <time [s]> or at_s_m = <position along the route [m]>",
            ));
        }
    };
    c.positive(&f("decel_mps2"), b.decel_mps2, MAX_EVENT_DECEL_MPS2, "m/s²")?;
    c.range(&f("to_speed_kmh"), b.to_speed_kmh, 0.0, 200.0, "km/h")?;
    c.range(&f("hold_s"), b.hold_s, 0.0, 3600.0, "s")?;
    let recover = b.recover_accel_mps2.unwrap_or(DEFAULT_RECOVER_ACCEL_MPS2);
    c.positive(
        &f("recover_accel_mps2"),
        recover,
        MAX_RECOVER_ACCEL_MPS2,
        "m/s²",
    )?;
    Ok(BrakingEvent {
        trigger,
        decel_mps2: b.decel_mps2,
        to_speed_mps: kmh_to_mps(b.to_speed_kmh),
        hold_s: b.hold_s,
        recover_accel_mps2: recover,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_offset_is_bounded_continuous_and_seeded() {
        let (a, p) = (3.0, 20.0);
        let mut prev = random_offset_mps(a, p, 7, 0.0);
        let mut max = 0.0f64;
        for k in 1..20_000 {
            let t = k as f64 * 0.01;
            let x = random_offset_mps(a, p, 7, t);
            assert!(x.abs() <= a + 1e-12);
            assert!((x - prev).abs() < 0.01, "jump at t = {t}");
            max = max.max(x.abs());
            prev = x;
        }
        assert!(max > 0.5 * a, "uses its range: {max}");
        assert_ne!(
            random_offset_mps(a, p, 7, 33.3),
            random_offset_mps(a, p, 8, 33.3)
        );
        assert_eq!(
            random_offset_mps(a, p, 7, 33.3),
            random_offset_mps(a, p, 7, 33.3)
        );
    }

    #[test]
    fn sine_has_its_amplitude_and_period() {
        assert!((sine_offset_mps(2.0, 40.0, 0.0, 10.0) - 2.0).abs() < 1e-12);
        assert!((sine_offset_mps(2.0, 40.0, 0.0, 30.0) + 2.0).abs() < 1e-12);
        assert!(sine_offset_mps(2.0, 40.0, 0.0, 40.0).abs() < 1e-12);
    }
}
