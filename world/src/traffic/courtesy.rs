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
//!     Δv⁺² / (2 · (g − s0_m)) ≤ max_decel_mps2          (it can stop behind the ego comfortably)
//! and then follows the ego as an extra leader (IDM, the minimum with its other constraints).
//! ```
//! Vehicles that cannot yield comfortably drive on (the ego is not in their lane); the next
//! ones, farther back, can. No state: the rule is re-evaluated every step, so it is
//! deterministic and vanishes as soon as the ego's request does.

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
    /// Gap [m] the yielding driver keeps behind the ego's rear when stopped. Default 2 m (s0).
    pub s0_m: f64,
}

impl Default for CourtesyParams {
    fn default() -> Self {
        Self {
            enabled: true,
            max_ego_speed_mps: 3.0,
            range_m: 150.0,
            max_decel_mps2: 2.0,
            s0_m: 2.0,
        }
    }
}

/// Braking [m/s²] a follower at `v_mps` needs to stop its closing speed on an ego at
/// `ego_v_mps` within `gap_m − s0_m`: `Δv⁺² / (2 (g − s0))`, infinite when `g ≤ s0`.
pub fn required_decel_mps2(gap_m: f64, v_mps: f64, ego_v_mps: f64, s0_m: f64) -> f64 {
    let room_m = gap_m - s0_m;
    if room_m <= 0.0 {
        return f64::INFINITY;
    }
    let closing = (v_mps - ego_v_mps).max(0.0);
    closing * closing / (2.0 * room_m)
}

/// Whether a follower at `gap_m` behind the ego's rear, at `v_mps`, yields to the ego at
/// `ego_v_mps` (module rule).
pub fn yields(gap_m: f64, v_mps: f64, ego_v_mps: f64, p: &CourtesyParams) -> bool {
    p.enabled
        && ego_v_mps <= p.max_ego_speed_mps
        && gap_m <= p.range_m
        && required_decel_mps2(gap_m, v_mps, ego_v_mps, p.s0_m) <= p.max_decel_mps2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_driver_far_enough_back_yields_a_close_or_far_one_does_not() {
        let p = CourtesyParams::default();
        // 25 m/s towards a stopped ego: 156 m of room at 2 m/s², beyond the range.
        assert!(!yields(150.0, 25.0, 0.0, &p));
        // 15 m/s: 56 m of room needed.
        assert!(yields(60.0, 15.0, 0.0, &p));
        assert!(!yields(50.0, 15.0, 0.0, &p));
        // Standing or slow traffic right behind.
        assert!(yields(2.5, 0.0, 0.0, &p));
        assert!(!yields(2.0, 0.0, 0.0, &p), "no room at s0");
        // A moving ego, or the concept off: nobody yields.
        assert!(!yields(60.0, 15.0, 5.0, &p));
        let off = CourtesyParams {
            enabled: false,
            ..p
        };
        assert!(!yields(60.0, 15.0, 0.0, &off));
        assert_eq!(required_decel_mps2(52.0, 10.0, 0.0, 2.0), 1.0);
    }
}
