//! Relative change, the product's headline figure.

/// `(value − reference) / reference · 100` [%]; `None` unless both are finite and the
/// reference is positive (a relative figure against nothing is not a figure).
///
/// Relative fuel: `relative_pct(fuel_multicruise, fuel_baseline)`, negative = MultiCruise saves.
/// Regression: `relative_pct(new, old)`, positive = the new run is worse (for fuel and time).
pub fn relative_pct(value: f64, reference: f64) -> Option<f64> {
    (reference.is_finite() && reference > 0.0 && value.is_finite())
        .then(|| (value - reference) / reference * 100.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_saving_is_negative_and_an_increase_positive() {
        // MultiCruise 90 g against a 100 g baseline: a 10 % saving is −10 %.
        assert_eq!(relative_pct(90.0, 100.0), Some(-10.0));
        // The arguments are (value, reference): swapping them is not the same figure.
        assert!((relative_pct(100.0, 90.0).unwrap() - 11.111_111_111_111_11).abs() < 1e-12);
        assert_eq!(relative_pct(132.0, 100.0), Some(32.0));
        assert_eq!(relative_pct(100.0, 100.0), Some(0.0));
    }

    #[test]
    fn no_figure_against_nothing() {
        assert_eq!(relative_pct(1.0, 0.0), None);
        assert_eq!(relative_pct(1.0, -5.0), None);
        assert_eq!(relative_pct(f64::NAN, 5.0), None);
        assert_eq!(relative_pct(1.0, f64::INFINITY), None);
    }
}
