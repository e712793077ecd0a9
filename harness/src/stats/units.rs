//! Unit constants and the fuel-economy conversions, at the edge where figures leave SI.

/// Metres per international mile.
pub const M_PER_MILE: f64 = 1609.344;
/// Litres per US liquid gallon.
pub const L_PER_US_GALLON: f64 = 3.785_411_784;
/// 2 mph in m/s (the EPA trace-following tolerance, 40 CFR 1066.425).
pub const TWO_MPH_MPS: f64 = 2.0 * M_PER_MILE / 3600.0;
/// Density of gasoline used for every fuel volume [g/L] (EPA certification fuel class).
pub const FUEL_DENSITY_G_PER_L: f64 = 745.0;
/// Lower heating value of gasoline [J/g] (43.4 kJ/g), the fixed KE price's energy content.
pub const FUEL_LHV_J_PER_G: f64 = 43_400.0;
/// Seconds per hour.
pub const S_PER_H: f64 = 3600.0;
/// Metres per kilometre.
pub const M_PER_KM: f64 = 1000.0;

/// Speed conversions, defined once in the world crate (where map files give km/h).
pub use multicruise_world::units::{kmh_to_mps, mps_to_kmh};

/// Fuel volume [L] of `fuel_g` grams at `density_g_per_l`.
pub fn fuel_volume_l(fuel_g: f64, density_g_per_l: f64) -> f64 {
    fuel_g / density_g_per_l
}

/// Fuel consumption [L/100 km] of `fuel_l` litres over `distance_m`; 0 when nothing was driven.
pub fn l_per_100km(fuel_l: f64, distance_m: f64) -> f64 {
    if distance_m > 0.0 {
        fuel_l / (distance_m / 100_000.0)
    } else {
        0.0
    }
}

/// Fuel economy [mpg, US gallons] of `distance_m` on `fuel_l` litres; 0 when no fuel was burnt.
pub fn mpg_us(distance_m: f64, fuel_l: f64) -> f64 {
    if fuel_l > 0.0 {
        (distance_m / M_PER_MILE) / (fuel_l / L_PER_US_GALLON)
    } else {
        0.0
    }
}

/// A fuel mass rate [g/s] as a volume rate [L/h] at `density_g_per_l`.
pub fn gps_to_lph(rate_gps: f64, density_g_per_l: f64) -> f64 {
    rate_gps * S_PER_H / density_g_per_l
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fuel_economy_conversions() {
        // 5 L over 100 km.
        assert!((l_per_100km(5.0, 100_000.0) - 5.0).abs() < 1e-12);
        // 1 US gallon over 1 mile is 1 mpg.
        assert!((mpg_us(M_PER_MILE, L_PER_US_GALLON) - 1.0).abs() < 1e-12);
        // 235.214583 / (L/100 km) = mpg (the usual rule), here at 5 L/100 km.
        assert!((mpg_us(100_000.0, 5.0) - 235.214_583_3 / 5.0).abs() < 1e-6);
        assert_eq!(l_per_100km(1.0, 0.0), 0.0);
        assert_eq!(mpg_us(1000.0, 0.0), 0.0);
        assert!((fuel_volume_l(745.0, FUEL_DENSITY_G_PER_L) - 1.0).abs() < 1e-15);
        assert!((gps_to_lph(745.0 / 3600.0, FUEL_DENSITY_G_PER_L) - 1.0).abs() < 1e-12);
        assert!((TWO_MPH_MPS - 0.894_08).abs() < 1e-12);
    }
}
