//! Linear unit conversions to the harness units, so that a mapping may give only an FMU
//! variable's unit and have the scale derived (SI = fmu_value · scale + offset).
//!
//! Only conversions that are exact and unambiguous are known. Volume-based fuel units (L/h) need
//! a fuel density and therefore an explicit `scale` in the mapping (e.g. 0.745 kg/L gasoline:
//! 1 L/h = 745 g / 3600 s = 0.206944… g/s).

use std::f64::consts::PI;

/// `(fmu_unit, scale to the harness unit)` pairs accepted for each harness unit.
fn table(si_unit: &str) -> &'static [(&'static str, f64)] {
    match si_unit {
        "m/s2" => &[("m/s2", 1.0), ("m/s^2", 1.0), ("m/s²", 1.0)],
        "rad" => &[("rad", 1.0), ("deg", PI / 180.0)],
        "1" => &[("1", 1.0), ("-", 1.0), ("", 1.0), ("%", 0.01)],
        "m/s" => &[("m/s", 1.0), ("km/h", 1.0 / 3.6), ("mph", 0.44704)],
        "m" => &[("m", 1.0), ("km", 1000.0)],
        "g/s" => &[
            ("g/s", 1.0),
            ("kg/s", 1000.0),
            ("mg/s", 1e-3),
            ("kg/h", 1000.0 / 3600.0),
            ("g/h", 1.0 / 3600.0),
        ],
        "g" => &[("g", 1.0), ("kg", 1000.0)],
        "rpm" => &[("rpm", 1.0), ("1/min", 1.0), ("rad/s", 60.0 / (2.0 * PI))],
        "N.m" => &[("N.m", 1.0), ("Nm", 1.0), ("N*m", 1.0)],
        "N" => &[("N", 1.0), ("kN", 1000.0)],
        _ => &[],
    }
}

/// The scale from `fmu_unit` to `si_unit`, if the conversion is known.
pub fn scale_to(si_unit: &str, fmu_unit: &str) -> Option<f64> {
    table(si_unit)
        .iter()
        .find(|(u, _)| *u == fmu_unit)
        .map(|(_, s)| *s)
}

/// The FMU units with a known conversion to `si_unit`, for error messages.
pub fn known_units(si_unit: &str) -> Vec<&'static str> {
    table(si_unit)
        .iter()
        .map(|(u, _)| *u)
        .filter(|u| !u.is_empty())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions() {
        assert_eq!(scale_to("g/s", "kg/s"), Some(1000.0));
        assert_eq!(scale_to("m/s", "km/h"), Some(1.0 / 3.6));
        assert_eq!(scale_to("g/s", "L/h"), None);
        assert!(known_units("g/s").contains(&"kg/h"));
    }
}
