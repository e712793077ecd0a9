//! Kinetic-energy correction of a run's fuel: runs that end at different speeds compare fairly.
//! The price of kinetic energy is derived from the run's own fuel table
//! ([`ke_price_from_table_g_per_j`]) unless the fixed one is asked for.

use serde::{Deserialize, Serialize};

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

/// Where a run's price of kinetic energy ([`KePrice::g_per_j`]) came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KePriceSource {
    /// Derived from the fuel table the run planned with ([`ke_price_from_table_g_per_j`]).
    #[default]
    FuelTable,
    /// The fixed `CoSimParams::ke_fuel_g_per_j` (1 / (LHV · 0.30)): asked for, or the table
    /// gave no positive marginal cost over the run's speeds.
    Fixed,
}

impl KePriceSource {
    /// The name in summary.json and results.json: `fuel_table` or `fixed`.
    pub fn as_str(self) -> &'static str {
        match self {
            KePriceSource::FuelTable => "fuel_table",
            KePriceSource::Fixed => "fixed",
        }
    }
}

/// The price of kinetic energy a run's correction used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KePrice {
    /// Fuel per joule of kinetic energy [g/J].
    pub g_per_j: f64,
    pub source: KePriceSource,
}

/// Marginal fuel rate per unit of acceleration demand at speed `speed_mps`
/// [g/s per m/s²]: the least-squares slope of `rate_gps(speed_mps, a)` over the accelerations
/// `accels_mps2` (at least two distinct values). `None` if there are fewer than two or the
/// slope is not finite.
///
/// For a table F(v, a) calibrated on a grade equal to the acceleration (the planner's table,
/// `multicruise calibrate`), `a` stands for a traction force m·a beyond the road load at
/// steady speed v, so this slope is the fuel rate per extra traction power m·a·v divided by
/// m·v.
pub fn fuel_rate_slope_gps_per_mps2(
    rate_gps: &dyn Fn(f64, f64) -> f64,
    speed_mps: f64,
    accels_mps2: &[f64],
) -> Option<f64> {
    let n = accels_mps2.len() as f64;
    if accels_mps2.len() < 2 {
        return None;
    }
    let a_mean = accels_mps2.iter().sum::<f64>() / n;
    let rates: Vec<f64> = accels_mps2
        .iter()
        .map(|&a| rate_gps(speed_mps, a))
        .collect();
    let f_mean = rates.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (&a, &f) in accels_mps2.iter().zip(&rates) {
        sxy += (a - a_mean) * (f - f_mean);
        sxx += (a - a_mean).powi(2);
    }
    let slope = sxy / sxx;
    (sxx > 0.0 && slope.is_finite()).then_some(slope)
}

/// Speed steps of the integral in [`ke_price_from_table_g_per_j`] are at most this [m/s].
const KE_PRICE_SPEED_STEP_MPS: f64 = 0.25;
/// Below this speed difference [m/s] the price is the marginal cost at the mean speed.
const KE_PRICE_MIN_SPAN_MPS: f64 = 0.5;
/// The lowest speed at which a marginal cost per joule is taken [m/s] (it diverges at 0).
const KE_PRICE_MIN_SPEED_MPS: f64 = 1.0;

/// Marginal fuel cost of kinetic energy [g/J] for a vehicle of `mass_kg` whose speed went
/// from `start_speed_mps` to `end_speed_mps`, derived from its fuel table `rate_gps(v, a)`
/// [g/s] with the slope s(v) of [`fuel_rate_slope_gps_per_mps2`] over `accels_mps2`:
///
/// ```text
/// price = ∫_{v0}^{v1} s(v) dv / (½ m (v1² − v0²))     [g/J]
/// ```
///
/// (accelerating gently from v0 to v1 at a costs s(v)·a extra fuel per second for Δv/a
/// seconds, i.e. s(v)·dv per speed step, against ½ m d(v²) of kinetic energy; at one speed
/// this is s(v) / (m v)). The integral is trapezoidal in steps of at most 0.25 m/s; when the
/// speeds differ by less than 0.5 m/s the price is s(v̄) / (m v̄) at their mean v̄ (at least
/// 1 m/s). `None` if any slope is missing or the price is not positive and finite.
///
/// `m` must be the mass the table's acceleration refers to (the calibrated FMU's); the
/// corrected fuel itself, ΔKE · price = ½ m Δ(v²) · price, does not depend on it.
pub fn ke_price_from_table_g_per_j(
    rate_gps: &dyn Fn(f64, f64) -> f64,
    accels_mps2: &[f64],
    mass_kg: f64,
    start_speed_mps: f64,
    end_speed_mps: f64,
) -> Option<f64> {
    let slope = |v: f64| fuel_rate_slope_gps_per_mps2(rate_gps, v, accels_mps2);
    let (v0, v1) = (start_speed_mps.max(0.0), end_speed_mps.max(0.0));
    let price = if (v1 - v0).abs() < KE_PRICE_MIN_SPAN_MPS {
        let v = (0.5 * (v0 + v1)).max(KE_PRICE_MIN_SPEED_MPS);
        slope(v)? / (mass_kg * v)
    } else {
        let n = ((v1 - v0).abs() / KE_PRICE_SPEED_STEP_MPS).ceil().max(1.0) as usize;
        let h = (v1 - v0) / n as f64;
        let mut fuel_g = 0.0;
        let mut prev = slope(v0)?;
        for i in 1..=n {
            let next = slope(v0 + h * i as f64)?;
            fuel_g += 0.5 * (prev + next) * h;
            prev = next;
        }
        fuel_g / kinetic_energy_change_j(mass_kg, v0, v1)
    };
    (price.is_finite() && price > 0.0).then_some(price)
}

/// The price of a run's kinetic energy: from the fuel table ([`ke_price_from_table_g_per_j`])
/// when `wanted` is [`KePriceSource::FuelTable`] and it gives one, else `fixed_g_per_j`.
pub fn ke_price(wanted: KePriceSource, table: Option<f64>, fixed_g_per_j: f64) -> KePrice {
    match (wanted, table) {
        (KePriceSource::FuelTable, Some(g_per_j)) => KePrice {
            g_per_j,
            source: KePriceSource::FuelTable,
        },
        _ => KePrice {
            g_per_j: fixed_g_per_j,
            source: KePriceSource::Fixed,
        },
    }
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

    /// A synthetic table F(v, a) = 0.1 + 2e-5·v² + k·m·a·v for a ≥ 0 (fuel proportional to
    /// traction power at k g/J) has the price k at every speed and over every speed span.
    #[test]
    fn price_of_a_table_linear_in_traction_power_is_its_slope() {
        let (k, m) = (6.0e-5, 1500.0);
        let rate = |v: f64, a: f64| 0.1 + 2e-5 * v * v + k * m * a.max(0.0) * v;
        let accels = [0.0, 0.25, 0.5, 0.75, 1.0];
        let s = fuel_rate_slope_gps_per_mps2(&rate, 20.0, &accels).unwrap();
        assert!((s - k * m * 20.0).abs() < 1e-12);
        for (v0, v1) in [
            (19.4, 27.8),
            (27.8, 19.4),
            (0.0, 25.0),
            (20.0, 20.2),
            (0.0, 0.0),
        ] {
            let p = ke_price_from_table_g_per_j(&rate, &accels, m, v0, v1).unwrap();
            assert!((p - k).abs() < 1e-9 * k, "{v0} → {v1}: {p}");
        }
        // The same table on a real grid through the planner's bilinear interpolation.
        let speeds: Vec<f64> = (0..=40).map(f64::from).collect();
        let grid: Vec<f64> = (-8..=12).map(|i| f64::from(i) * 0.25).collect();
        let t = multicruise_planner::FuelTable::from_fn(speeds, grid, rate).unwrap();
        let r = |v: f64, a: f64| t.rate_gps(v, a);
        let p = ke_price_from_table_g_per_j(&r, &accels, m, 19.4, 27.8).unwrap();
        assert!((p - k).abs() < 1e-3 * k, "{p}");
    }

    #[test]
    fn price_grows_where_the_engine_is_less_efficient() {
        // Marginal efficiency falling with speed: k(v) = k0·(1 + v/20).
        let m = 1000.0;
        let rate = |v: f64, a: f64| 1e-4 * (1.0 + v / 20.0) * m * a * v;
        let accels = [0.0, 1.0];
        let low = ke_price_from_table_g_per_j(&rate, &accels, m, 0.0, 10.0).unwrap();
        let high = ke_price_from_table_g_per_j(&rate, &accels, m, 20.0, 30.0).unwrap();
        assert!(high > low);
        // ∫_{20}^{30} 1e-4·m·(1 + v/20)·v dv / (½ m (30² − 20²)) = 1e-4·(250 + 19000/60)/250.
        let want = 1e-4 * (250.0 + (27_000.0 - 8_000.0) / 60.0) / 250.0;
        assert!((high - want).abs() < 1e-4 * want, "{high} vs {want}");
    }

    #[test]
    fn no_table_price_falls_back_to_the_fixed_one() {
        let flat = |_: f64, _: f64| 0.5;
        assert_eq!(
            ke_price_from_table_g_per_j(&flat, &[0.0, 1.0], 1000.0, 10.0, 20.0),
            None
        );
        assert_eq!(
            ke_price_from_table_g_per_j(&flat, &[1.0], 1000.0, 10.0, 20.0),
            None
        );
        let fixed = ke_price(KePriceSource::FuelTable, None, 7.68e-5);
        assert_eq!(fixed.source, KePriceSource::Fixed);
        assert_eq!(fixed.g_per_j, 7.68e-5);
        let asked = ke_price(KePriceSource::Fixed, Some(6e-5), 7.68e-5);
        assert_eq!(asked.source, KePriceSource::Fixed);
        let table = ke_price(KePriceSource::FuelTable, Some(6e-5), 7.68e-5);
        assert_eq!(
            (table.g_per_j, table.source),
            (6e-5, KePriceSource::FuelTable)
        );
        assert_eq!(KePriceSource::FuelTable.as_str(), "fuel_table");
    }
}
