//! Intelligent Driver Model (Treiber, Hennecke & Helbing 2000; Treiber & Kesting, *Traffic Flow
//! Dynamics*, 2013, ch. 11). Each equation is one function.
//!
//! ```text
//! a = a_max · [ 1 − (v/v0)^δ − (s*(v, Δv) / s)² ]
//! s*(v, Δv) = s0 + max(0, v·T + v·Δv / (2·√(a_max·b)))
//! ```
//! with gap `s` (bumper to bumper) and approach rate `Δv = v − v_leader`.

/// IDM parameters of one driver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdmParams {
    /// Desired speed v0 [m/s] (before the speed limit and curvature caps are applied).
    pub desired_speed_mps: f64,
    /// Desired time headway T \[s\]. Default 1.5.
    pub time_headway_s: f64,
    /// Minimum (jam) gap s0 \[m\]. Default 2.
    pub min_gap_m: f64,
    /// Maximum acceleration a [m/s²]. Default 1.5 (cars draw 1.0–1.5).
    pub max_accel_mps2: f64,
    /// Comfortable deceleration b [m/s²], positive. Default 2.0 (cars draw 1.5–2.0).
    pub comfortable_decel_mps2: f64,
    /// Acceleration exponent δ. Default 4.
    pub delta: f64,
}

impl Default for IdmParams {
    fn default() -> Self {
        Self {
            desired_speed_mps: 30.0,
            time_headway_s: 1.5,
            min_gap_m: 2.0,
            max_accel_mps2: 1.5,
            comfortable_decel_mps2: 2.0,
            delta: 4.0,
        }
    }
}

/// Smallest gap used in the interaction term \[m\], so that an overlap brakes hard but finitely.
pub const MIN_EFFECTIVE_GAP_M: f64 = 0.01;

/// `x^δ`, with a fast path for the standard δ = 4.
fn pow_delta(x: f64, delta: f64) -> f64 {
    if delta == 4.0 {
        let x2 = x * x;
        x2 * x2
    } else {
        powf_cold(x, delta)
    }
}

/// `x.powf(delta)` out of line and marked cold, so that the optimiser never computes it
/// ahead of the test for δ = 4 (it did in a loop over all vehicles, a `pow` call each).
#[cold]
#[inline(never)]
fn powf_cold(x: f64, delta: f64) -> f64 {
    x.powf(delta)
}

/// The braking scale `2·√(a_max·b)` [m/s²] of the desired gap: a constant of the driver, so
/// callers that evaluate the IDM often for one driver keep it (`Vehicle::idm_braking_scale_mps2`)
/// and pass it to the `_with_scale` functions, which give the same bits as those without.
pub fn braking_scale_mps2(p: &IdmParams) -> f64 {
    2.0 * (p.max_accel_mps2 * p.comfortable_decel_mps2).sqrt()
}

/// Desired dynamic gap s*(v, Δv) \[m\]; `dv_mps` = own speed − leader speed.
pub fn desired_gap(p: &IdmParams, v_mps: f64, dv_mps: f64) -> f64 {
    desired_gap_with_scale(p, braking_scale_mps2(p), v_mps, dv_mps)
}

/// [`desired_gap`] with the driver's [`braking_scale_mps2`] given.
pub fn desired_gap_with_scale(p: &IdmParams, scale_mps2: f64, v_mps: f64, dv_mps: f64) -> f64 {
    let dynamic = v_mps * p.time_headway_s + v_mps * dv_mps / scale_mps2;
    p.min_gap_m + dynamic.max(0.0)
}

/// Free-road term `1 − (v/v0)^δ` for desired speed `v0_mps` (> 0).
pub fn free_road_term(p: &IdmParams, v_mps: f64, v0_mps: f64) -> f64 {
    1.0 - pow_delta(v_mps / v0_mps, p.delta)
}

/// Interaction term `(s*/s)²` for a leader at `gap_m` closing at `dv_mps`.
pub fn interaction_term(p: &IdmParams, v_mps: f64, dv_mps: f64, gap_m: f64) -> f64 {
    interaction_term_with_scale(p, braking_scale_mps2(p), v_mps, dv_mps, gap_m)
}

/// [`interaction_term`] with the driver's [`braking_scale_mps2`] given.
pub fn interaction_term_with_scale(
    p: &IdmParams,
    scale_mps2: f64,
    v_mps: f64,
    dv_mps: f64,
    gap_m: f64,
) -> f64 {
    let r = desired_gap_with_scale(p, scale_mps2, v_mps, dv_mps) / gap_m.max(MIN_EFFECTIVE_GAP_M);
    r * r
}

/// IDM acceleration [m/s²] with desired speed `v0_mps`, optionally behind a leader
/// `(gap_m, dv_mps)`.
pub fn acceleration(p: &IdmParams, v_mps: f64, v0_mps: f64, leader: Option<(f64, f64)>) -> f64 {
    acceleration_with_scale(p, braking_scale_mps2(p), v_mps, v0_mps, leader)
}

/// [`acceleration`] with the driver's [`braking_scale_mps2`] given. Always inlined: the world
/// step evaluates it several times per vehicle (callgrind, `benches/step.rs`: fewer
/// instructions than the call).
#[inline(always)]
pub fn acceleration_with_scale(
    p: &IdmParams,
    scale_mps2: f64,
    v_mps: f64,
    v0_mps: f64,
    leader: Option<(f64, f64)>,
) -> f64 {
    let free = free_road_term(p, v_mps, v0_mps.max(0.1));
    let inter = leader.map_or(0.0, |(gap, dv)| {
        interaction_term_with_scale(p, scale_mps2, v_mps, dv, gap)
    });
    p.max_accel_mps2 * (free - inter)
}

/// Acceleration from the interaction with a leader alone, `a·(1 − (s*/s)²)` — used for
/// vehicles whose free-road behaviour is scripted.
pub fn interaction_acceleration(p: &IdmParams, v_mps: f64, gap_m: f64, dv_mps: f64) -> f64 {
    p.max_accel_mps2 * (1.0 - interaction_term(p, v_mps, dv_mps, gap_m))
}

/// Equilibrium gap \[m\] at speed `v_mps` (< v0) behind a leader at the same speed:
/// `s_e = s*(v, 0) / √(1 − (v/v0)^δ)`.
pub fn equilibrium_gap(p: &IdmParams, v_mps: f64, v0_mps: f64) -> f64 {
    desired_gap(p, v_mps, 0.0) / free_road_term(p, v_mps, v0_mps).max(1e-12).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_road_acceleration_from_standstill_is_a_max_and_zero_at_v0() {
        let p = IdmParams::default();
        assert!((acceleration(&p, 0.0, 30.0, None) - p.max_accel_mps2).abs() < 1e-12);
        assert!(acceleration(&p, 30.0, 30.0, None).abs() < 1e-12);
        // half the desired speed: a·(1 − 1/16)
        let a = acceleration(&p, 15.0, 30.0, None);
        assert!((a - p.max_accel_mps2 * (1.0 - 1.0 / 16.0)).abs() < 1e-12);
        // above v0 it brakes
        assert!(acceleration(&p, 33.0, 30.0, None) < 0.0);
    }

    #[test]
    fn equilibrium_gap_gives_zero_acceleration() {
        let p = IdmParams::default();
        for v in [5.0, 15.0, 25.0] {
            let s = equilibrium_gap(&p, v, 30.0);
            let a = acceleration(&p, v, 30.0, Some((s, 0.0)));
            assert!(a.abs() < 1e-9, "v = {v}: a = {a}");
            // closer than equilibrium brakes, further accelerates
            assert!(acceleration(&p, v, 30.0, Some((0.9 * s, 0.0))) < 0.0);
            assert!(acceleration(&p, v, 30.0, Some((1.1 * s, 0.0))) > 0.0);
        }
        // at standstill the equilibrium gap is s0
        assert!((equilibrium_gap(&p, 0.0, 30.0) - p.min_gap_m).abs() < 1e-12);
    }

    #[test]
    fn approaching_a_slower_leader_brakes_harder() {
        let p = IdmParams::default();
        let same = acceleration(&p, 25.0, 30.0, Some((60.0, 0.0)));
        let closing = acceleration(&p, 25.0, 30.0, Some((60.0, 10.0)));
        assert!(closing < same);
    }

    #[test]
    fn the_kept_braking_scale_gives_the_same_bits() {
        let mut x = 0x853c_49e6_748f_ea9b_u64;
        let mut draw = |lo: f64, hi: f64| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            lo + (hi - lo) * (x >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..10_000 {
            let p = IdmParams {
                max_accel_mps2: draw(0.3, 3.0),
                comfortable_decel_mps2: draw(0.5, 4.0),
                time_headway_s: draw(0.5, 2.5),
                ..IdmParams::default()
            };
            let scale = braking_scale_mps2(&p);
            let (v, v0, gap, dv) = (
                draw(0.0, 40.0),
                draw(0.0, 40.0),
                draw(-1.0, 200.0),
                draw(-20.0, 20.0),
            );
            assert_eq!(
                acceleration(&p, v, v0, Some((gap, dv))).to_bits(),
                acceleration_with_scale(&p, scale, v, v0, Some((gap, dv))).to_bits()
            );
            assert_eq!(
                desired_gap(&p, v, dv).to_bits(),
                desired_gap_with_scale(&p, scale, v, dv).to_bits()
            );
        }
    }

    #[test]
    fn general_delta_matches_fast_path() {
        let p = IdmParams::default();
        let q = IdmParams {
            delta: 4.000_000_000_001,
            ..p
        };
        let a = acceleration(&p, 20.0, 30.0, Some((40.0, 2.0)));
        let b = acceleration(&q, 20.0, 30.0, Some((40.0, 2.0)));
        assert!((a - b).abs() < 1e-9);
    }
}
