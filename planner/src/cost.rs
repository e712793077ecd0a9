//! The cruise cost Γ of a candidate (docs/design.md §5; Jan et al., DSCC 2020, as used by the paper):
//!
//! ```text
//! Γ = w_f · Σ F(v_k, a_k + g·sin θ_k)·Δt      fuel [g]
//!   + w_p · Σ (v_cap,k − v_k)·Δt              progress shortfall against driving at the cap [m]
//!   + w_c · Σ j_k²·Δt                         comfort
//! ```
//! over the samples `k = 1 … N` of the common horizon, plus a terminal cost for the speed
//! deficit left at the horizon's end (`w_f·(F(v̄, a_r) − F(v̄, 0))·Δv/a_r + w_p·Δv²/(2a_r)`,
//! `Δv = v_cap − v_T`; see [`CostParams::terminal_reaccel_mps2`] for why). `w_f = 1 /g`,
//! `w_p = k_p · F(v_lim, 0) / v_lim` [g/m] and `w_c` come from [`CostParams`].

use crate::fuel_table::{FuelTable, equivalent_accel_mps2};
use crate::params::CostParams;
use serde::{Deserialize, Serialize};

/// The three weights of Γ for one tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CostWeights {
    /// `w_f` [1/g].
    pub fuel_per_g: f64,
    /// `w_p` [g/m].
    pub progress_g_per_m: f64,
    /// `w_c` [g·s⁵/m²].
    pub comfort: f64,
    /// `a_r` [m/s²] of the terminal cost (0: none).
    pub terminal_reaccel_mps2: f64,
}

impl CostWeights {
    /// Weights at the speed limit `v_lim` [m/s] at the ego: `w_p = k_p · F(v_lim, 0) / v_lim`.
    pub fn at_speed_limit(params: &CostParams, table: &FuelTable, speed_limit_mps: f64) -> Self {
        let v = speed_limit_mps.max(1.0);
        Self {
            fuel_per_g: params.fuel_weight_per_g,
            progress_g_per_m: params.progress_factor * table.rate_gps(v, 0.0) / v,
            comfort: params.comfort_weight,
            terminal_reaccel_mps2: params.terminal_reaccel_mps2,
        }
    }
}

/// Γ and its parts, all in grams of fuel equivalent [g].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CostBreakdown {
    /// `w_f · fuel` [g].
    pub fuel_g: f64,
    /// `w_p · shortfall` [g].
    pub progress_g: f64,
    /// `w_c · Σ j²Δt` [g].
    pub comfort_g: f64,
    /// Terminal cost [g]: re-acceleration fuel and progress for the speed deficit at `H`.
    pub terminal_g: f64,
    /// Fuel over the horizon [g] (unweighted, for logging).
    pub fuel_mass_g: f64,
    /// Progress shortfall against the cap over the horizon [m] (unweighted).
    pub shortfall_m: f64,
    /// Γ = fuel_g + progress_g + comfort_g + terminal_g [g].
    pub total_g: f64,
}

/// Running sums of one candidate's cost terms.
#[derive(Debug, Clone, Copy, Default)]
pub struct CostAccumulator {
    fuel_g: f64,
    shortfall_m: f64,
    jerk_sq: f64,
}

impl CostAccumulator {
    /// Adds one sample of length `Δt` [s]: speed `v` [m/s], acceleration `a` [m/s²], jerk `j`
    /// [m/s³], `sin θ` of the grade and the speed cap there [m/s].
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn add(
        &mut self,
        table: &FuelTable,
        dt_s: f64,
        v_mps: f64,
        a_mps2: f64,
        jerk_mps3: f64,
        sin_grade: f64,
        cap_mps: f64,
    ) {
        self.fuel_g += table.rate_gps(v_mps, equivalent_accel_mps2(a_mps2, sin_grade)) * dt_s;
        self.shortfall_m += (cap_mps - v_mps).max(0.0) * dt_s;
        self.jerk_sq += jerk_mps3 * jerk_mps3 * dt_s;
    }

    /// [`CostAccumulator::add`] for a sample held at constant speed (`a = 0`, `j = 0`) whose
    /// fuel rate `F(v, g·sin θ)` [g/s] was looked up by the caller: the same sums bit for bit
    /// (the jerk term would add exactly zero to a sum that is never −0).
    #[inline(always)]
    pub fn add_held(&mut self, fuel_rate_gps: f64, dt_s: f64, v_mps: f64, cap_mps: f64) {
        self.fuel_g += fuel_rate_gps * dt_s;
        self.shortfall_m += (cap_mps - v_mps).max(0.0) * dt_s;
    }

    /// Adds `count` identical samples (a trajectory held at constant speed on a uniform
    /// stretch of road).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn add_repeated(
        &mut self,
        count: usize,
        table: &FuelTable,
        dt_s: f64,
        v_mps: f64,
        a_mps2: f64,
        jerk_mps3: f64,
        sin_grade: f64,
        cap_mps: f64,
    ) {
        let span = count as f64 * dt_s;
        self.fuel_g += table.rate_gps(v_mps, equivalent_accel_mps2(a_mps2, sin_grade)) * span;
        self.shortfall_m += (cap_mps - v_mps).max(0.0) * span;
        self.jerk_sq += jerk_mps3 * jerk_mps3 * span;
    }

    /// Weighted Γ so far [g] (every term is non-decreasing in the samples added).
    #[inline]
    pub fn partial_total_g(&self, w: &CostWeights) -> f64 {
        w.fuel_per_g * self.fuel_g
            + w.progress_g_per_m * self.shortfall_m
            + w.comfort * self.jerk_sq
    }

    /// The weighted breakdown, with the terminal cost for ending at `v_T` [m/s] where the cap
    /// is `v_ref` [m/s].
    pub fn finish(
        &self,
        w: &CostWeights,
        table: &FuelTable,
        terminal_speed_mps: f64,
        terminal_cap_mps: f64,
    ) -> CostBreakdown {
        let fuel_g = w.fuel_per_g * self.fuel_g;
        let progress_g = w.progress_g_per_m * self.shortfall_m;
        let comfort_g = w.comfort * self.jerk_sq;
        let terminal_g = terminal_cost_g(w, table, terminal_speed_mps, terminal_cap_mps);
        CostBreakdown {
            fuel_g,
            progress_g,
            comfort_g,
            terminal_g,
            fuel_mass_g: self.fuel_g,
            shortfall_m: self.shortfall_m,
            total_g: fuel_g + progress_g + comfort_g + terminal_g,
        }
    }
}

/// Terminal cost [g] of ending the horizon at `v_T` below the cap `v_ref`: the fuel and the
/// progress it takes to get back to `v_ref` at `a_r`,
/// `w_f·(F(v̄, a_r) − F(v̄, 0))·Δv/a_r + w_p·Δv²/(2·a_r)`, `Δv = v_ref − v_T`, `v̄ = v_T + Δv/2`.
pub fn terminal_cost_g(
    w: &CostWeights,
    table: &FuelTable,
    terminal_speed_mps: f64,
    terminal_cap_mps: f64,
) -> f64 {
    let a_r = w.terminal_reaccel_mps2;
    let dv = terminal_cap_mps - terminal_speed_mps;
    if a_r <= 0.0 || dv <= 0.0 {
        return 0.0;
    }
    let v_mid = terminal_speed_mps + 0.5 * dv;
    let extra_fuel_gps = reaccel_extra_rate_gps(table, v_mid, a_r);
    w.fuel_per_g * extra_fuel_gps * dv / a_r + w.progress_g_per_m * dv * dv / (2.0 * a_r)
}

/// `max(0, F(v̄, a_r) − F(v̄, 0))` [g/s]: the extra fuel rate of re-accelerating at `a_r`
/// [m/s²] at speed `v̄` [m/s]. Both rates at the same speed, so its cell is located once
/// (`rate_in_cell_gps` of `speed_cell(v̄)` is `rate_gps(v̄, ·)`, bit for bit).
fn reaccel_extra_rate_gps(table: &FuelTable, v_mid_mps: f64, a_r_mps2: f64) -> f64 {
    let cell = table.speed_cell(v_mid_mps);
    (table.rate_in_cell_gps(cell, a_r_mps2) - table.rate_in_cell_gps(cell, 0.0)).max(0.0)
}

/// `Γ_free` [g]: the fuel term of cruising the horizon `H` [s] at the speed limit `v_lim` [m/s]
/// on a free flat lane, `w_f · F(v_lim, 0) · H` (the scale of the keep-right preference).
pub fn free_cruise_g(
    w: &CostWeights,
    table: &FuelTable,
    speed_limit_mps: f64,
    horizon_s: f64,
) -> f64 {
    w.fuel_per_g * table.rate_gps(speed_limit_mps.max(0.0), 0.0) * horizon_s
}

/// The highest speed [m/s] at the end of the horizon from which slowing at `b_l` [m/s²] still
/// reaches a lead's speed `v_L` [m/s] at the required gap: `v_L + √(2·b_l·max(0, gap − gap_req))`,
/// `gap` [m] the bumper gap at the end of the horizon, `gap_req` [m] the required gap at `v_L`
/// (the lead extrapolated at constant speed beyond the horizon).
pub fn lead_reference_speed_mps(
    lead_speed_mps: f64,
    gap_m: f64,
    required_gap_m: f64,
    decel_mps2: f64,
) -> f64 {
    lead_speed_mps + (2.0 * decel_mps2 * (gap_m - required_gap_m).max(0.0)).sqrt()
}

/// Lead-aware terminal cost [g] of ending the horizon at `v_T` above the speed `v_lead,ref` a
/// lead allows there ([`lead_reference_speed_mps`]): the excess will be braked away, priced as
/// the fuel it took to gain it at `a_r`, `w_f·(F(v̄, a_r) − F(v̄, 0))·(v_T − v_lead,ref)/a_r`,
/// `v̄` the mid speed. 0 at or below `v_lead,ref`, or with `a_r = 0`.
pub fn lead_excess_cost_g(
    w: &CostWeights,
    table: &FuelTable,
    terminal_speed_mps: f64,
    lead_reference_mps: f64,
) -> f64 {
    let a_r = w.terminal_reaccel_mps2;
    let dv = terminal_speed_mps - lead_reference_mps;
    if a_r <= 0.0 || dv <= 0.0 {
        return 0.0;
    }
    let v_mid = lead_reference_mps + 0.5 * dv;
    let extra_fuel_gps = reaccel_extra_rate_gps(table, v_mid, a_r);
    w.fuel_per_g * extra_fuel_gps * dv / a_r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terms_add_up_with_weights() {
        let table = FuelTable::from_fn(vec![0.0, 40.0], vec![-4.0, 4.0], |v, a| {
            0.1 + 0.01 * v + 0.1 * (a + 4.0)
        })
        .unwrap();
        let w = CostWeights::at_speed_limit(&CostParams::default(), &table, 30.0);
        assert!((w.progress_g_per_m - 3.0 * (0.1 + 0.3 + 0.4) / 30.0).abs() < 1e-12);
        let mut acc = CostAccumulator::default();
        acc.add(&table, 0.1, 20.0, 0.0, 2.0, 0.0, 30.0);
        let b = acc.finish(&w, &table, 30.0, 30.0);
        assert_eq!(b.terminal_g, 0.0);
        assert!((b.fuel_mass_g - 0.07).abs() < 1e-12);
        assert!((b.shortfall_m - 1.0).abs() < 1e-12);
        assert!((b.comfort_g - 0.1 * 0.4).abs() < 1e-12);
        assert!((b.total_g - (b.fuel_g + b.progress_g + b.comfort_g)).abs() < 1e-12);
        assert!((acc.partial_total_g(&w) - b.total_g).abs() < 1e-12);
    }

    #[test]
    fn terminal_cost_prices_the_speed_deficit() {
        let table = FuelTable::from_fn(vec![0.0, 40.0], vec![-4.0, 4.0], |v, a| {
            0.1 + 0.001 * v * (a + 4.0)
        })
        .unwrap();
        let w = CostWeights::at_speed_limit(&CostParams::default(), &table, 30.0);
        assert_eq!(terminal_cost_g(&w, &table, 30.0, 30.0), 0.0);
        // Δv = 10 at v̄ = 25: extra fuel 0.025 g/s for 10 s, plus w_p·50 m.
        let c = terminal_cost_g(&w, &table, 20.0, 30.0);
        assert!((c - (0.25 + w.progress_g_per_m * 50.0)).abs() < 1e-9, "{c}");
        let off = CostWeights {
            terminal_reaccel_mps2: 0.0,
            ..w
        };
        assert_eq!(terminal_cost_g(&off, &table, 20.0, 30.0), 0.0);
    }

    #[test]
    fn lead_excess_prices_the_speed_to_be_braked_away() {
        let table = FuelTable::from_fn(vec![0.0, 40.0], vec![-4.0, 4.0], |v, a| {
            0.1 + 0.001 * v * (a + 4.0)
        })
        .unwrap();
        let w = CostWeights::at_speed_limit(&CostParams::default(), &table, 30.0);
        // A lead at 20 m/s, 100 m beyond the required gap: 20 + √(2·0.5·100) = 30 m/s.
        let v_ref = lead_reference_speed_mps(20.0, 132.0, 32.0, 0.5);
        assert!((v_ref - 30.0).abs() < 1e-12);
        // Already closer than the required gap: the lead's own speed.
        assert_eq!(lead_reference_speed_mps(20.0, 10.0, 32.0, 0.5), 20.0);
        assert_eq!(lead_excess_cost_g(&w, &table, 30.0, 30.0), 0.0);
        assert_eq!(lead_excess_cost_g(&w, &table, 25.0, 30.0), 0.0);
        // 10 m/s too fast at v̄ = 25: 0.025 g/s of extra fuel for 10 s.
        let c = lead_excess_cost_g(&w, &table, 30.0, 20.0);
        assert!((c - 0.25).abs() < 1e-9, "{c}");
        // Free cruise: F(30, 0) = 0.22 g/s over 10 s.
        assert!((free_cruise_g(&w, &table, 30.0, 10.0) - 2.2).abs() < 1e-12);
    }
}
