//! Text of the report: the one HTML escape and the number formats every table and paragraph
//! uses (the minus sign typeset as U+2212, "—" for a figure that is not there).

use crate::stats::Spread;

/// Shown for a figure that is missing or not finite.
pub const MISSING: &str = "—";

/// Escapes text for HTML content and attribute values (the only escape of the report).
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// A number with `prec` decimals, the minus sign typeset as U+2212; "−0.0" is shown as "0.0".
pub fn num(x: f64, prec: usize) -> String {
    if !x.is_finite() {
        return MISSING.into();
    }
    let s = format!("{x:.prec$}");
    let unsigned = s.trim_start_matches('-');
    if unsigned.chars().all(|c| c == '0' || c == '.') {
        return unsigned.to_owned();
    }
    s.replace('-', "−")
}

/// [`num`] of a figure that may be missing.
pub fn opt(x: Option<f64>, prec: usize) -> String {
    x.map_or_else(|| MISSING.into(), |v| num(v, prec))
}

/// A number with an explicit sign ("+1.2", "−1.2"); a figure that rounds to zero has none.
pub fn signed(x: f64, prec: usize) -> String {
    let s = num(x, prec);
    let zero = s.chars().all(|c| c == '0' || c == '.');
    if x > 0.0 && !zero { format!("+{s}") } else { s }
}

/// [`signed`] of a figure that may be missing.
pub fn signed_opt(x: Option<f64>, prec: usize) -> String {
    x.map_or_else(|| MISSING.into(), |v| signed(v, prec))
}

/// "mean ± sd" (signed mean), the mean alone with one value, "—" without values.
pub fn spread(s: &Spread, prec: usize) -> String {
    match (s.mean, s.sd) {
        (None, _) => MISSING.into(),
        (Some(mean), Some(sd)) => format!("{} ± {}", signed(mean, prec), num(sd, prec)),
        (Some(mean), None) => signed(mean, prec),
    }
}

/// `items` joined by ", ".
pub fn list<T: ToString>(items: impl IntoIterator<Item = T>) -> String {
    items
        .into_iter()
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_use_a_true_minus_and_no_negative_zero() {
        assert_eq!(num(-1.26, 1), "−1.3");
        assert_eq!(num(-0.04, 1), "0.0");
        assert_eq!(num(f64::NAN, 1), MISSING);
        assert_eq!(signed(0.04, 1), "0.0");
        assert_eq!(signed(2.0, 0), "+2");
        assert_eq!(spread(&Spread::of(vec![-1.0, -3.0]), 2), "−2.00 ± 1.41");
        assert_eq!(spread(&Spread::default(), 2), MISSING);
        assert_eq!(
            esc("<a href='x'>&\"</a>"),
            "&lt;a href=&#39;x&#39;&gt;&amp;&quot;&lt;/a&gt;"
        );
    }
}
