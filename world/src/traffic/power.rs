//! Power-limited trucks (opt-in, per preset): a truck's acceleration is capped by what its engine
//! can deliver against grade, rolling and air resistance, so that loaded trucks slow down on
//! grades (maps B and D have ±3–4 % grades) instead of holding their desired speed.
//!
//! ```text
//! a_max(v, θ) = η·P / (m·max(v, v_min)) − g·sin θ − g·c_rr·cos θ − ρ·c_d·A·v² / (2m)
//! a_truck = min(a_IDM, a_max(v, θ))
//! ```
//! The crawl speed on a grade is where a_max = 0 ([`crawl_speed_mps`]).

/// Standard gravity [m/s²].
pub const G_MPS2: f64 = 9.81;

/// Truck power and resistance parameters. `Default` is a loaded European 40 t articulated truck.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TruckPowerParams {
    /// Engine power P \[W\]. Default 320 000 (435 hp; long-haul tractors are typically sold
    /// with 300–370 kW, i.e. 7.5–9 kW per tonne at 40 t; the German StVZO §35 requires at least
    /// 5.0 kW per tonne of gross weight).
    pub power_w: f64,
    /// Mass m \[kg\]. Default 40 000 (the EU's maximum for a 5-axle articulated vehicle,
    /// Directive 96/53/EC: a fully loaded truck).
    pub mass_kg: f64,
    /// Drivetrain efficiency η (engine to wheels) \[-\]. Default 0.85 (synthetic, typical
    /// textbook value for a heavy-duty driveline with auxiliaries).
    pub drivetrain_efficiency: f64,
    /// Rolling-resistance coefficient c_rr \[-\]. Default 0.006 (truck tyres, typical 0.005–0.007).
    pub rolling_resistance_coeff: f64,
    /// Drag area c_d·A \[m²\]. Default 6.0 (c_d ≈ 0.6 × frontal area ≈ 10 m²).
    pub drag_area_m2: f64,
    /// Air density ρ [kg/m³]. Default 1.2 (sea level, 20 °C).
    pub air_density_kgpm3: f64,
    /// Below this speed [m/s] the power term is evaluated at it (traction, not power, limits
    /// a start; the IDM's a = 1.0 m/s² caps it anyway). Default 2.0.
    pub min_speed_mps: f64,
}

impl Default for TruckPowerParams {
    fn default() -> Self {
        Self {
            power_w: 320_000.0,
            mass_kg: 40_000.0,
            drivetrain_efficiency: 0.85,
            rolling_resistance_coeff: 0.006,
            drag_area_m2: 6.0,
            air_density_kgpm3: 1.2,
            min_speed_mps: 2.0,
        }
    }
}

/// Tractive acceleration at full power, `η·P / (m·max(v, v_min))` [m/s²].
pub fn power_accel_mps2(p: &TruckPowerParams, v_mps: f64) -> f64 {
    p.drivetrain_efficiency * p.power_w / (p.mass_kg * v_mps.max(p.min_speed_mps))
}

/// Deceleration by the grade, `g·sin θ` [m/s²] (negative downhill).
pub fn grade_decel_mps2(grade_rad: f64) -> f64 {
    G_MPS2 * grade_rad.sin()
}

/// Deceleration by rolling resistance, `g·c_rr·cos θ` [m/s²].
pub fn rolling_decel_mps2(p: &TruckPowerParams, grade_rad: f64) -> f64 {
    G_MPS2 * p.rolling_resistance_coeff * grade_rad.cos()
}

/// Deceleration by air drag, `ρ·c_d·A·v² / (2m)` [m/s²].
pub fn drag_decel_mps2(p: &TruckPowerParams, v_mps: f64) -> f64 {
    p.air_density_kgpm3 * p.drag_area_m2 * v_mps * v_mps / (2.0 * p.mass_kg)
}

/// Largest acceleration the truck can reach at `v_mps` on grade `grade_rad` [m/s²].
pub fn max_accel_mps2(p: &TruckPowerParams, v_mps: f64, grade_rad: f64) -> f64 {
    power_accel_mps2(p, v_mps)
        - grade_decel_mps2(grade_rad)
        - rolling_decel_mps2(p, grade_rad)
        - drag_decel_mps2(p, v_mps)
}

/// Steady speed at full power on a constant grade [m/s] (where [`max_accel_mps2`] = 0; it
/// falls with v), found by bisection on [v_min, 100 m/s]; `v_min` if even that is too fast.
pub fn crawl_speed_mps(p: &TruckPowerParams, grade_rad: f64) -> f64 {
    let (mut lo, mut hi) = (p.min_speed_mps, 100.0);
    if max_accel_mps2(p, lo, grade_rad) <= 0.0 {
        return lo;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if max_accel_mps2(p, mid, grade_rad) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::grade_pct_to_rad;

    #[test]
    fn steeper_grades_give_lower_crawl_speeds_and_flat_allows_cruising() {
        let p = TruckPowerParams::default();
        let flat = crawl_speed_mps(&p, 0.0);
        let g3 = crawl_speed_mps(&p, grade_pct_to_rad(3.0));
        let g4 = crawl_speed_mps(&p, grade_pct_to_rad(4.0));
        assert!(
            flat > 25.0,
            "a 90 km/h truck can cruise on the flat: {flat}"
        );
        assert!(g4 < g3 && g3 < flat);
        assert!(max_accel_mps2(&p, g4, grade_pct_to_rad(4.0)).abs() < 1e-9);
        // more power per tonne climbs faster
        let strong = TruckPowerParams {
            power_w: 2.0 * p.power_w,
            ..p
        };
        assert!(crawl_speed_mps(&strong, grade_pct_to_rad(4.0)) > g4);
    }
}
