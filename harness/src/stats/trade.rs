//! The fuel–time trade of MultiCruise against a baseline: grams of fuel per second of travel
//! time saved.

/// Below this travel-time difference [s] the trade is undefined (the ratio would be dominated
/// by noise, and is infinite at 0).
pub const MIN_TIME_DIFF_S: f64 = 1.0;

/// Fuel per second of travel time saved [g/s]:
///
/// ```text
/// trade = Δfuel / (−Δt),   Δfuel = fuel_MultiCruise − fuel_baseline [g],
///                          Δt    = t_MultiCruise − t_baseline [s]
/// ```
///
/// Positive: MultiCruise pays fuel to arrive earlier (Δfuel > 0, Δt < 0), or saves fuel by
/// arriving later (both signs flipped); the figure is the price of a second in fuel either
/// way. Negative: MultiCruise saves fuel and time together (or loses both). `None` when
/// |Δt| < [`MIN_TIME_DIFF_S`] or either input is not finite.
pub fn fuel_per_time_saved_g_per_s(d_fuel_g: f64, d_time_s: f64) -> Option<f64> {
    (d_fuel_g.is_finite() && d_time_s.is_finite() && d_time_s.abs() >= MIN_TIME_DIFF_S)
        .then(|| d_fuel_g / -d_time_s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paying_fuel_for_time_is_positive_and_a_double_win_negative() {
        // 28 g more fuel, 19.4 s earlier: 1.44 g per second saved.
        let t = fuel_per_time_saved_g_per_s(28.0, -19.4).unwrap();
        assert!((t - 28.0 / 19.4).abs() < 1e-12);
        // 5 g less fuel and 10 s later: 0.5 g saved per second lost, also positive.
        assert_eq!(fuel_per_time_saved_g_per_s(-5.0, 10.0), Some(0.5));
        // Less fuel and earlier: negative.
        assert_eq!(fuel_per_time_saved_g_per_s(-5.0, -10.0), Some(-0.5));
    }

    #[test]
    fn no_trade_without_a_time_difference() {
        assert_eq!(fuel_per_time_saved_g_per_s(3.0, 0.0), None);
        assert_eq!(fuel_per_time_saved_g_per_s(3.0, 0.99), None);
        assert_eq!(fuel_per_time_saved_g_per_s(f64::NAN, 5.0), None);
        assert!(fuel_per_time_saved_g_per_s(3.0, 1.0).is_some());
    }
}
