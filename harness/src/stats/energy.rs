//! Kinetic-energy correction of a run's fuel: runs that end at different speeds compare fairly.

/// Change of kinetic energy [J] of a body of `mass_kg` from `start_speed_mps` to `end_speed_mps`.
pub fn kinetic_energy_change_j(mass_kg: f64, start_speed_mps: f64, end_speed_mps: f64) -> f64 {
    0.5 * mass_kg * (end_speed_mps.powi(2) - start_speed_mps.powi(2))
}

/// Fuel [g] corrected for the kinetic energy the run stored (positive `d_ke_j`) or gave away,
/// priced at `fuel_g_per_j`: `fuel_g − ΔKE · fuel_g_per_j`. Ending faster stored energy that
/// cost fuel, so it is credited back.
pub fn ke_corrected_fuel_g(fuel_g: f64, d_ke_j: f64, fuel_g_per_j: f64) -> f64 {
    fuel_g - d_ke_j * fuel_g_per_j
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ending_faster_is_credited() {
        let d = kinetic_energy_change_j(1000.0, 10.0, 20.0);
        assert_eq!(d, 150_000.0);
        assert!(ke_corrected_fuel_g(100.0, d, 1e-4) < 100.0);
        assert!(ke_corrected_fuel_g(100.0, -d, 1e-4) > 100.0);
        assert_eq!(ke_corrected_fuel_g(100.0, 0.0, 1e-4), 100.0);
    }
}
