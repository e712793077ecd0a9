//! Parameters of the co-simulation master, in one place, with units and defaults.

use serde::{Deserialize, Serialize};

use super::invariants::PlausibilityParams;
use crate::stats::energy::KePriceSource;

/// How much of a run `run.mcap` keeps (`--record LEVEL`). Every level writes `/events` in full,
/// and every level keeps what the report reads (`/ego/state`, `/ego/fmu`); the rates of each
/// level are [`RecordLevel::rates`]. The FMU and the safety checks run at every step whatever
/// the level: only what is written changes, never the run (summary.json is the same).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RecordLevel {
    /// `/ego/state` and `/ego/fmu` at 1 Hz, `/ego/plan` every 5 s, `/events`; no `/traffic`, no
    /// `/scene`.
    /// The report's curves at 1 Hz. Numbers rounded to 7 significant digits.
    Minimal,
    /// `/ego/state` and `/ego/fmu` at 5 Hz (the report's curves at 5 Hz), `/ego/plan` every 5 s,
    /// `/events`, `/traffic` every 5 s with only the vehicles in the sensor window
    /// (`sensor_behind_m` behind to `sensor_ahead_m` ahead of the ego), `/scene` at 2 Hz with
    /// the vehicles within 100 m of the ego. Sized to stay under 5 MB per simulated hour in
    /// heavy traffic (figures in harness/benches/mcap_levels.rs). Numbers rounded to 6 significant digits
    /// (0.1 m at 10 km; summary.json is computed from the exact values).
    #[default]
    Default,
    /// Everything: `/ego/state` and `/ego/fmu` at every FMU step (100 Hz), `/ego/plan` at every
    /// planner tick (10 Hz), `/traffic` at 1 Hz with every vehicle on the map, `/scene` at 10 Hz
    /// within 300 m of the ego; numbers exact. What every run recorded before the levels.
    Full,
}

/// Where `/traffic` and `/scene` draw their vehicles from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RecordRange {
    /// Every vehicle on the map.
    All,
    /// Vehicles whose front bumper is within this distance of the ego's, either way [m].
    Within(f64),
    /// The sensor window: `sensor_behind_m` behind to `sensor_ahead_m` ahead of the ego.
    Sensor,
}

impl RecordRange {
    /// How far behind and ahead of the ego's front bumper [m] the range reaches (infinite for
    /// `All`), given the sensor window.
    pub fn extent_m(self, sensor_behind_m: f64, sensor_ahead_m: f64) -> (f64, f64) {
        match self {
            Self::All => (f64::INFINITY, f64::INFINITY),
            Self::Within(m) => (m, m),
            Self::Sensor => (sensor_behind_m, sensor_ahead_m),
        }
    }

    /// Whether a vehicle `offset_m` ahead of the ego (negative: behind) [m] is in range.
    pub fn contains(self, offset_m: f64, sensor_behind_m: f64, sensor_ahead_m: f64) -> bool {
        let (behind, ahead) = self.extent_m(sensor_behind_m, sensor_ahead_m);
        (-behind..=ahead).contains(&offset_m)
    }
}

/// The periods of a [`RecordLevel`] [s]; `None`: the channel is not written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordRates {
    pub ego_state_period_s: f64,
    pub ego_fmu_period_s: f64,
    pub ego_plan_period_s: f64,
    pub traffic_period_s: Option<f64>,
    pub traffic_range: RecordRange,
    pub scene_period_s: Option<f64>,
    pub scene_range: RecordRange,
    /// Significant digits of the numbers of every channel but `/events` (`None`: exact).
    pub float_digits: Option<u32>,
}

impl RecordLevel {
    /// Every level, from the least to the most recorded.
    pub const ALL: [RecordLevel; 3] = [Self::Minimal, Self::Default, Self::Full];

    /// The name used by `--record`, summary.json and the MCAP metadata.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Minimal => "minimal",
            Self::Default => "default",
            Self::Full => "full",
        }
    }

    /// Parses a `--record` value; the error names the allowed values.
    pub fn parse(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|l| l.as_str() == s)
            .ok_or_else(|| {
                format!("unknown record level {s:?}: allowed are minimal, default, full")
            })
    }

    /// The rates of this level (the table of the variants' docs).
    pub fn rates(self) -> RecordRates {
        match self {
            Self::Minimal => RecordRates {
                ego_state_period_s: 1.0,
                ego_fmu_period_s: 1.0,
                ego_plan_period_s: 5.0,
                traffic_period_s: None,
                traffic_range: RecordRange::Sensor,
                scene_period_s: None,
                scene_range: RecordRange::Sensor,
                float_digits: Some(7),
            },
            Self::Default => RecordRates {
                ego_state_period_s: 0.2,
                ego_fmu_period_s: 0.2,
                ego_plan_period_s: 5.0,
                traffic_period_s: Some(5.0),
                traffic_range: RecordRange::Sensor,
                scene_period_s: Some(0.5),
                scene_range: RecordRange::Within(100.0),
                float_digits: Some(6),
            },
            Self::Full => RecordRates {
                ego_state_period_s: 0.0,
                ego_fmu_period_s: 0.0,
                ego_plan_period_s: 0.0,
                traffic_period_s: Some(1.0),
                traffic_range: RecordRange::All,
                scene_period_s: Some(0.1),
                scene_range: RecordRange::Within(300.0),
                float_digits: None,
            },
        }
    }
}

impl std::fmt::Display for RecordLevel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for RecordLevel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::parse(s)
    }
}

/// Co-simulation parameters. Defaults follow docs/design.md §3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CoSimParams {
    /// Communication step of the vehicle FMU `h_fmu` [s]. Default 0.01 s.
    pub fmu_step_s: f64,
    /// Traffic and planner period `h_plan` [s], a whole multiple of `fmu_step_s`. Default 0.1 s;
    /// the planner's command is held between ticks.
    pub plan_step_s: f64,
    /// Sensor range ahead [m]. Default 250 m.
    pub sensor_ahead_m: f64,
    /// Sensor range behind [m]. Default 150 m.
    pub sensor_behind_m: f64,
    /// Road preview length ahead [m]. Default 400 m (a 10 s horizon at 40 m/s).
    pub preview_m: f64,
    /// Spacing of road preview points [m]. Default 10 m.
    pub preview_step_m: f64,
    /// Ego length [m]. Default 4.88 m (Camry-class sedan).
    pub ego_length_m: f64,
    /// Ego width [m]. Default 1.84 m.
    pub ego_width_m: f64,
    /// Lane-change duration `T_lc` [s] (must equal the planner's). Default 4 s.
    pub lane_change_duration_s: f64,
    /// Give up (status failed) when the destination is not reached within this much simulated
    /// time per km of route [s/km], plus 120 s. Default 600 s/km (6 km/h mean speed).
    pub timeout_s_per_km: f64,
    /// What `run.mcap` records, and at which rates ([`RecordLevel`]). Default `default`.
    pub record: RecordLevel,
    /// Vehicle mass for the kinetic-energy correction of fuel [kg]. Default 1644 kg (the
    /// bundled sedan's test weight); `run` takes the FMU's `mass` parameter when mapped.
    pub ke_mass_kg: f64,
    /// Where the price of kinetic energy in the kinetic-energy correction comes from:
    /// `fuel_table` (default) derives it from the fuel table the run plans with
    /// (`stats::energy::ke_price_from_table_g_per_j`, over the run's start and end speeds);
    /// `fixed` uses `ke_fuel_g_per_j`. A table that gives no positive price falls back to
    /// `fixed`, and summary.json says which (`ke_price_source`).
    pub ke_price: KePriceSource,
    /// Highest acceleration [m/s²] of the fit of the fuel table's marginal cost, sampled at
    /// 0, 0.25, … up to it. Default 1 m/s²: the positive-traction region the bundled table
    /// measured without saturation at every speed (above it the engine runs out of power at
    /// highway speeds and the calibration could not hold speed).
    pub ke_fit_accel_max_mps2: f64,
    /// Fixed fuel per joule of kinetic energy [g/J] (`ke_price = fixed`, or the fallback):
    /// 1 / (LHV 43.4 kJ/g · marginal efficiency 0.30). Default 7.68e-5.
    pub ke_fuel_g_per_j: f64,
    /// Limits of the physical-plausibility checks of the FMU's outputs (see
    /// [`super::invariants`]).
    pub plausibility: PlausibilityParams,
}

impl Default for CoSimParams {
    fn default() -> Self {
        Self {
            fmu_step_s: 0.01,
            plan_step_s: 0.1,
            sensor_ahead_m: 250.0,
            sensor_behind_m: 150.0,
            preview_m: 400.0,
            preview_step_m: 10.0,
            ego_length_m: 4.88,
            ego_width_m: 1.84,
            lane_change_duration_s: 4.0,
            timeout_s_per_km: 600.0,
            record: RecordLevel::Default,
            ke_mass_kg: 1644.0,
            ke_price: KePriceSource::FuelTable,
            ke_fit_accel_max_mps2: 1.0,
            ke_fuel_g_per_j: 1.0 / (crate::stats::units::FUEL_LHV_J_PER_G * 0.30),
            plausibility: PlausibilityParams::default(),
        }
    }
}

impl CoSimParams {
    /// FMU steps per planner tick; checks that `plan_step_s` is a whole multiple of `fmu_step_s`.
    pub fn steps_per_tick(&self) -> Result<u32, String> {
        let ratio = self.plan_step_s / self.fmu_step_s;
        let n = ratio.round();
        if !(self.fmu_step_s > 0.0 && n >= 1.0 && (ratio - n).abs() < 1e-9) {
            return Err(format!(
                "plan_step_s = {} s must be a whole multiple (≥ 1) of fmu_step_s = {} s",
                self.plan_step_s, self.fmu_step_s
            ));
        }
        Ok(n as u32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_rates_are_100_hz_and_10_hz() {
        let p = CoSimParams::default();
        assert_eq!(p.steps_per_tick().unwrap(), 10);
        let bad = CoSimParams {
            plan_step_s: 0.105,
            ..p.clone()
        };
        assert!(bad.steps_per_tick().is_err());
    }
}
