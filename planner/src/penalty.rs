//! The lane-change penalty of the paper's Eq. (2): `P(t_Δ, v_ego) = s · v_ego / t_Δ`, with
//! `t_Δ` the time since the last lane change finished. It is added to the costs of the
//! adjacent lanes (Eq. (1)) so that back-to-back changes are discouraged: very large right
//! after a change, fading as `1/t_Δ`.

/// Penalty `P` [g] for changing lanes now.
///
/// `scale` is `s` [g·s²/m], `ego_speed_mps` is `v_ego` [m/s], `since_last_change_s` is `t_Δ`
/// [s] — `None` before the first lane change, when there is no penalty. `t_Δ ≤ 0` gives an
/// infinite penalty.
pub fn lane_change_penalty_g(
    scale: f64,
    ego_speed_mps: f64,
    since_last_change_s: Option<f64>,
) -> f64 {
    match since_last_change_s {
        None => 0.0,
        Some(t) if t <= 0.0 => f64::INFINITY,
        Some(t) => scale * ego_speed_mps.max(0.0) / t,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_penalty_before_the_first_change() {
        assert_eq!(lane_change_penalty_g(0.2, 30.0, None), 0.0);
    }

    #[test]
    fn penalty_fades_as_one_over_t() {
        let p1 = lane_change_penalty_g(0.2, 30.0, Some(1.0));
        let p10 = lane_change_penalty_g(0.2, 30.0, Some(10.0));
        assert!((p1 - 6.0).abs() < 1e-12);
        assert!((p1 / p10 - 10.0).abs() < 1e-9);
        assert_eq!(lane_change_penalty_g(0.2, 30.0, Some(0.0)), f64::INFINITY);
        // Scales with speed.
        assert!((lane_change_penalty_g(0.2, 15.0, Some(1.0)) - 3.0).abs() < 1e-12);
    }
}
