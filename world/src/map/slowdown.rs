//! Lane-specific slowdowns (map data, opt-in): from `from_s_m` to `to_s_m` in one lane the speed
//! limit is lower, optionally only for a time window — an incident ahead, rubbernecking, a lane
//! narrowed by road works. Background traffic in that lane slows down (anticipating the zone as
//! it does a lower segment limit) and MOBIL moves drivers out of it because the neighbouring
//! lanes now offer a higher acceleration. A stopped vehicle (a lane blocked at a point) is a
//! `[[scripted]]` vehicle with `speed_kmh = 0`.
//!
//! ```text
//! v0_lane(s) = min(v0, v_zone)                              inside [from, to] while active
//!            = min(v0, √(v_zone² + 2·b_anticipation·(from − s)))   before it (within look-ahead)
//! ```

use serde::Serialize;

use super::error::Checker;
use super::file::SlowdownFile;
use super::{Map, MapError};
use crate::units::kmh_to_mps;

/// A lower speed limit in one lane over a stretch of route and a time window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LaneSlowdown {
    /// Name from the file, or `lane_slowdown\[i\]`.
    pub name: String,
    /// Lane.
    pub lane: u8,
    /// Start of the zone along the route \[m\].
    pub from_m: f64,
    /// End of the zone along the route \[m\].
    pub to_m: f64,
    /// Speed limit in the zone [m/s] (> 0).
    pub speed_limit_mps: f64,
    /// Active from this time \[s\].
    pub start_t_s: f64,
    /// Active until this time \[s\] (infinite = to the end).
    pub end_t_s: f64,
}

impl LaneSlowdown {
    /// Whether the zone is in force at time `t_s`.
    pub fn is_active(&self, t_s: f64) -> bool {
        t_s >= self.start_t_s && t_s < self.end_t_s
    }
}

/// Desired-speed cap [m/s] of a zone with limit `v_zone_mps` for a vehicle whose front is
/// `distance_m` before the zone's start (0 inside), anticipated at `anticipation_decel_mps2`.
pub fn anticipated_cap_mps(v_zone_mps: f64, distance_m: f64, anticipation_decel_mps2: f64) -> f64 {
    (v_zone_mps * v_zone_mps + 2.0 * anticipation_decel_mps2 * distance_m.max(0.0)).sqrt()
}

impl Map {
    /// The lowest speed limit [m/s] in `lane` at `s` and time `t_s`: the segment's, or a lane
    /// slowdown's in force there.
    pub fn lane_speed_limit_mps(&self, lane: u8, s: f64, t_s: f64) -> f64 {
        let mut v = self.segment_at(s).speed_limit_mps;
        for z in &self.lane_slowdowns {
            if z.lane == lane && z.is_active(t_s) && s >= z.from_m && s <= z.to_m {
                v = v.min(z.speed_limit_mps);
            }
        }
        v
    }
}

/// Checks `lane_slowdown[i]`.
pub(crate) fn check_slowdown(
    map: &Map,
    i: usize,
    z: &SlowdownFile,
    c: &Checker<'_>,
) -> Result<LaneSlowdown, MapError> {
    let f = |n: &str| format!("lane_slowdown[{i}].{n}");
    let len = map.length_m();
    c.range(&f("from_s_m"), z.from_s_m, 0.0, len, "m (within the route)")?;
    if !(z.to_s_m.is_finite() && z.to_s_m > z.from_s_m && z.to_s_m <= len) {
        return Err(c.invalid(
            f("to_s_m"),
            format!("zone end {} m", z.to_s_m),
            format!(
                "after from_s_m ({} m) and at most the route length {len} m",
                z.from_s_m
            ),
        ));
    }
    if z.lane < 0 || z.lane > 255 || !map.lane_exists(z.lane as u8, z.from_s_m) {
        return Err(c.invalid(
            f("lane"),
            format!("lane {} does not exist at s = {} m", z.lane, z.from_s_m),
            "a lane of the road at from_s_m (0 = rightmost)",
        ));
    }
    c.positive(
        &f("speed_limit_kmh"),
        z.speed_limit_kmh,
        200.0,
        "km/h (a blocked lane is a [[scripted]] vehicle with speed_kmh = 0)",
    )?;
    c.range(&f("start_t_s"), z.start_t_s, 0.0, 1.0e6, "s")?;
    let end = z.end_t_s.unwrap_or(f64::INFINITY);
    if end.is_nan() || end <= z.start_t_s {
        return Err(c.invalid(
            f("end_t_s"),
            format!("end {end} s"),
            format!("after start_t_s ({} s)", z.start_t_s),
        ));
    }
    Ok(LaneSlowdown {
        name: z
            .name
            .clone()
            .unwrap_or_else(|| format!("lane_slowdown[{i}]")),
        lane: z.lane as u8,
        from_m: z.from_s_m,
        to_m: z.to_s_m,
        speed_limit_mps: kmh_to_mps(z.speed_limit_kmh),
        start_t_s: z.start_t_s,
        end_t_s: end,
    })
}
