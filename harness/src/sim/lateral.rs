//! Ego lateral kinematics: a lane change moves the lateral offset along the planner's quintic
//! (y(τ) = y0 + Δy·(10τ³ − 15τ⁴ + 6τ⁵), τ = t / T_lc: zero lateral speed and acceleration at
//! both ends, the minimum-jerk profile). Yaw follows from the path: ψ = atan(ẏ / v).

use multicruise_planner::LateralPosition;

/// Lateral position of the ego's centre [m] and its rate [m/s] from the planner's lane-change
/// state `lat` (the quintic is the planner's, `multicruise_planner::lane_change`): between the
/// origin and target lane centres during a change, else the centre of `idle_lane`.
pub fn ego_lateral(lat: &LateralPosition, idle_lane: usize, lane_width_m: f64) -> (f64, f64) {
    match (lat.origin, lat.target) {
        (Some(o), Some(tg)) => {
            let (yo, yt) = (
                lane_centre_m(o, lane_width_m),
                lane_centre_m(tg, lane_width_m),
            );
            (yo + lat.fraction * (yt - yo), lat.rate_per_s * (yt - yo))
        }
        _ => (lane_centre_m(idle_lane, lane_width_m), 0.0),
    }
}

/// Lateral position [m] of the centre of `lane` (0 = rightmost) from the right road edge.
pub fn lane_centre_m(lane: usize, lane_width_m: f64) -> f64 {
    (lane as f64 + 0.5) * lane_width_m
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
    fn idle_is_the_lane_centre_and_a_change_interpolates() {
        let idle = LateralPosition {
            fraction: 0.0,
            rate_per_s: 0.0,
            origin: None,
            target: None,
        };
        assert_eq!(ego_lateral(&idle, 1, 3.5), (5.25, 0.0));
        let half = LateralPosition {
            fraction: 0.5,
            rate_per_s: 0.25,
            origin: Some(0),
            target: Some(1),
        };
        assert_eq!(ego_lateral(&half, 0, 3.5), (3.5, 0.875));
        // Back to the right: the rate is negative.
        let back = LateralPosition {
            origin: Some(1),
            target: Some(0),
            ..half
        };
        assert_eq!(ego_lateral(&back, 1, 3.5), (3.5, -0.875));
    }

    #[test]
    fn peak_yaw_of_a_4s_change_at_highway_speed_is_small() {
        // 3.5 m in 4 s: peak lateral speed 1.875·3.5/4 = 1.64 m/s; at 30 m/s yaw ≈ 3.1°.
        let peak = 1.875 * 3.5 / 4.0;
        let yaw = yaw_rad(peak, 30.0).to_degrees();
        assert!(yaw > 3.0 && yaw < 3.2, "{yaw}");
        assert_eq!(yaw_rad(1.0, 0.05), 0.0);
    }
}
