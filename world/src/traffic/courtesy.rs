//! Courtesy yield: traffic lets a waiting ego in. A driver in the target lane who sees a car
//! stopped (or crawling) beside the lane with its indicator on, at the end of its own lane,
//! lets it in if that costs no more than a comfortable braking — real drivers do (the zipper
//! merge), and without it a car stopped before a lane end cannot merge into dense flowing
//! traffic at all: the IDM follower it would cut in front of always needs more than `b_safe`,
//! since the lane's own vehicles drive at exactly their desired spacing.
//!
//! The rule, per world step, for the lane the ego asks to enter ([`crate::Ego::merge_request`]),
//! while the ego is not faster than `max_ego_speed_mps` and not yet in that lane:
//!
//! ```text
//! every vehicle in that lane whose front is behind the ego's rear and within range_m of it,
//! with gap g = ego rear − vehicle front > s0_m and closing speed Δv = v − v_ego, yields if
//!     Δv < 0.5 m/s  (already stopped or creeping behind it)  or
//!     g > s0_m + clearance_m  and  Δv² / (2 · (g − s0_m − clearance_m)) ≤ max_decel_mps2
//!                                             (it can stop in time, comfortably)
//! and then follows the ego as an extra leader placed clearance_m behind the ego's rear (IDM,
//! the minimum with its other constraints): it stops at least s0 + clearance_m behind it, which
//! leaves the gap the ego's space checker asks of a standing follower.
//! ```
//! A yielding vehicle holds its lane (no MOBIL change while it yields: otherwise the braking
//! it accepts would make the lane beside look better, and it would pass the ego there).
//! Vehicles that cannot yield comfortably drive on (the ego is not in their lane); the next
//! ones, farther back, can. No state: the rule is re-evaluated every step, so it is
//! deterministic and vanishes as soon as the ego's request does.

/// Closing speed [m/s] below which a follower counts as stopped behind the ego.
pub const CRAWL_MPS: f64 = 0.5;

/// Courtesy-yield parameters, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CourtesyParams {
    /// Whether traffic yields to a waiting ego at all. Default true.
    pub enabled: bool,
    /// Largest ego speed [m/s] at which a request is honoured. Default 3 m/s: the ego is
    /// waiting at the end of its lane (a moving ego drops behind a gap by itself, see the
    /// planner's mandatory yield).
    pub max_ego_speed_mps: f64,
    /// How far behind the ego's rear [m] drivers consider yielding. Default 150 m (about 5 s
    /// at highway speed; a driver reacts to an indicator well before reaching the car).
    pub range_m: f64,
    /// Largest braking [m/s²] a yielding driver accepts. Default 2 m/s², the upper end of the
    /// cars' comfortable deceleration b (1.5–2 m/s²), well below MOBIL's b_safe (4 m/s²).
    pub max_decel_mps2: f64,
    /// Standstill gap [m] of the yielding driver (its IDM s0). Default 2 m.
    pub s0_m: f64,
    /// Extra room [m] the yielding driver leaves behind the ego's rear on top of `s0_m`.
    /// Default 6 m: the planner's space checker asks of a standing new follower `s0` plus the
    /// IDM term of its speed (2.0–2.5 m measured on map_d heavy seed 2, where traffic stopped
    /// exactly at s0 left the ego waiting), so 8 m in all passes it with margin and is still
    /// less than one car length plus s0 of lost queue room.
    pub clearance_m: f64,
}

impl Default for CourtesyParams {
    fn default() -> Self {
        Self {
            enabled: true,
            max_ego_speed_mps: 3.0,
            range_m: 150.0,
            max_decel_mps2: 2.0,
            s0_m: 2.0,
            clearance_m: 6.0,
        }
    }
}

/// Braking [m/s²] a follower at `v_mps` needs to stop its closing speed on an ego at
/// `ego_v_mps` within `gap_m − keep_m`: `Δv⁺² / (2 (g − keep))`, infinite when `g ≤ keep`.
/// Closing in at less than [`CRAWL_MPS`]: 0 (a driver already stopped or creeping behind the
/// ego keeps yielding; IDM leaves it creeping at a few mm/s at its standstill gap).
pub fn required_decel_mps2(gap_m: f64, v_mps: f64, ego_v_mps: f64, keep_m: f64) -> f64 {
    let closing = (v_mps - ego_v_mps).max(0.0);
    if closing < CRAWL_MPS {
        return 0.0;
    }
    let room_m = gap_m - keep_m;
    if room_m <= 0.0 {
        return f64::INFINITY;
    }
    closing * closing / (2.0 * room_m)
}

/// Whether a follower at `gap_m` behind the ego's rear, at `v_mps`, yields to the ego at
/// `ego_v_mps` (module rule).
pub fn yields(gap_m: f64, v_mps: f64, ego_v_mps: f64, p: &CourtesyParams) -> bool {
    p.enabled
        && ego_v_mps <= p.max_ego_speed_mps
        && gap_m > p.s0_m
        && gap_m <= p.range_m
        && required_decel_mps2(gap_m, v_mps, ego_v_mps, p.s0_m + p.clearance_m) <= p.max_decel_mps2
}

/// The gap [m] at which the yielding driver sees the ego as its leader: `clearance_m` less than
/// the real one.
pub fn virtual_gap_m(gap_m: f64, p: &CourtesyParams) -> f64 {
    gap_m - p.clearance_m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_driver_far_enough_back_yields_a_close_or_far_one_does_not() {
        let p = CourtesyParams::default();
        // 25 m/s towards a stopped ego: 156 m + 8 m of room at 2 m/s², beyond the range.
        assert!(!yields(150.0, 25.0, 0.0, &p));
        // 15 m/s: 56 m + 8 m of room needed.
        assert!(yields(66.0, 15.0, 0.0, &p));
        assert!(!yields(60.0, 15.0, 0.0, &p));
        // Standing or slow traffic right behind.
        assert!(yields(8.5, 0.5, 0.0, &p));
        assert!(!yields(8.0, 0.5, 0.0, &p), "no room at s0 + clearance");
        // Once stopped behind the ego it keeps yielding; right behind at s0 it does not.
        assert!(yields(7.9, 0.0, 0.0, &p));
        assert!(!yields(2.0, 0.0, 0.0, &p));
        // A moving ego, or the concept off: nobody yields.
        assert!(!yields(66.0, 15.0, 5.0, &p));
        let off = CourtesyParams {
            enabled: false,
            ..p
        };
        assert!(!yields(66.0, 15.0, 0.0, &off));
        assert_eq!(required_decel_mps2(52.0, 10.0, 0.0, 2.0), 1.0);
        assert_eq!(virtual_gap_m(20.0, &p), 14.0);
    }
}
