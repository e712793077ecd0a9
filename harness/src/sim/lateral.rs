//! Ego lateral kinematics: a lane change moves the lateral offset along a quintic.
//!
//! The quintic y(τ) = y0 + Δy·(10τ³ − 15τ⁴ + 6τ⁵), τ = t / T_lc, starts and ends with zero lateral
//! speed and acceleration (the minimum-jerk profile). Yaw follows from the path: ψ = atan(ẏ / v).

/// Lateral offset [m] at normalised progress `tau` ∈ [0, 1] of a change from `y0` to `y1` [m].
pub fn quintic_offset_m(y0: f64, y1: f64, tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    y0 + (y1 - y0) * t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
}

/// Lateral speed [m/s] at progress `tau` of a change from `y0` to `y1` [m] lasting `duration_s`.
pub fn quintic_rate_mps(y0: f64, y1: f64, tau: f64, duration_s: f64) -> f64 {
    if !(0.0..=1.0).contains(&tau) || duration_s <= 0.0 {
        return 0.0;
    }
    let t = tau;
    (y1 - y0) / duration_s * 30.0 * t * t * (1.0 - t) * (1.0 - t)
}

/// Yaw angle [rad] relative to the road of a vehicle at longitudinal speed `v_mps` moving
/// sideways at `lateral_rate_mps`. At standstill the heading is taken as along the road.
pub fn yaw_rad(lateral_rate_mps: f64, v_mps: f64) -> f64 {
    if v_mps <= 0.1 {
        0.0
    } else {
        (lateral_rate_mps / v_mps).atan()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_starts_and_ends_at_rest_in_the_lanes() {
        assert_eq!(quintic_offset_m(0.0, 3.5, 0.0), 0.0);
        assert!((quintic_offset_m(0.0, 3.5, 1.0) - 3.5).abs() < 1e-12);
        assert!((quintic_offset_m(0.0, 3.5, 0.5) - 1.75).abs() < 1e-12);
        assert_eq!(quintic_rate_mps(0.0, 3.5, 0.0, 4.0), 0.0);
        assert!(quintic_rate_mps(0.0, 3.5, 1.0, 4.0).abs() < 1e-12);
    }

    #[test]
    fn rate_is_the_derivative_of_the_offset() {
        let (y0, y1, dur) = (3.5, 0.0, 4.0);
        for i in 1..20 {
            let tau = i as f64 / 20.0;
            let h = 1e-6;
            let numeric = (quintic_offset_m(y0, y1, tau + h) - quintic_offset_m(y0, y1, tau - h))
                / (2.0 * h)
                / dur;
            assert!((numeric - quintic_rate_mps(y0, y1, tau, dur)).abs() < 1e-6);
        }
    }

    #[test]
    fn peak_yaw_of_a_4s_change_at_highway_speed_is_small() {
        // 3.5 m in 4 s: peak lateral speed 1.875·3.5/4 = 1.64 m/s; at 30 m/s yaw ≈ 3.1°.
        let peak = quintic_rate_mps(0.0, 3.5, 0.5, 4.0);
        assert!((peak - 1.640625).abs() < 1e-9);
        let yaw = yaw_rad(peak, 30.0).to_degrees();
        assert!(yaw > 3.0 && yaw < 3.2, "{yaw}");
    }
}
