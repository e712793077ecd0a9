//! Parameters of the co-simulation master, in one place, with units and defaults.

use serde::{Deserialize, Serialize};

use super::invariants::PlausibilityParams;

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
    /// Period of `/traffic` messages (every vehicle on the map) [s]. Default 1 s: at every
    /// tick a 20 km map with hundreds of vehicles would make the MCAP file ten times larger.
    pub traffic_log_period_s: f64,
    /// Period of `/scene` (`foxglove.SceneUpdate`, traffic near the ego) [s]. Default 0.1 s.
    pub scene_period_s: f64,
    /// Scene entities are drawn for traffic within this distance of the ego [m]. Default 300 m.
    pub scene_range_m: f64,
    /// Vehicle mass for the kinetic-energy correction of fuel [kg]. Default 1644 kg (the
    /// bundled sedan's test weight); `run` takes the FMU's `mass` parameter when mapped.
    pub ke_mass_kg: f64,
    /// Fuel per joule of kinetic energy for the kinetic-energy correction [g/J]: the marginal
    /// cost of acceleration, 1 / (LHV 43.4 kJ/g · marginal efficiency 0.30). Default 7.68e-5.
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
            traffic_log_period_s: 1.0,
            scene_period_s: 0.1,
            scene_range_m: 300.0,
            ke_mass_kg: 1644.0,
            ke_fuel_g_per_j: 1.0 / (43_400.0 * 0.30),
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
