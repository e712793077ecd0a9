//! The model's tunable (FMU `fixed`) parameters, with defaults from the vehicle folder.

use crate::error::ModelError;
use crate::vehicle_data::VehicleData;

/// Parameters set before initialisation (FMU variables of causality `parameter`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameters {
    /// Vehicle (test) mass [kg]; the rotating inertias are added on top for m_eff.
    pub mass_kg: f64,
    /// Road load A [N].
    pub roadload_a_n: f64,
    /// Road load B [N·s/m].
    pub roadload_b_n_s_per_m: f64,
    /// Road load C [N·s²/m²].
    pub roadload_c_n_s2_per_m2: f64,
    /// Wheel rolling radius [m].
    pub wheel_radius_m: f64,
    /// Final drive ratio [1].
    pub final_drive: f64,
    /// Vehicle speed at the start time [m/s].
    pub initial_speed_m_per_s: f64,
    /// Inputs are accelerator/brake pedals (true) or an acceleration demand (false).
    pub pedal_mode: bool,
}

impl Parameters {
    /// The vehicle folder's values (`vehicle.toml`), initial speed 0.
    pub fn defaults(data: &VehicleData) -> Self {
        let b = &data.spec.body;
        Self {
            mass_kg: b.mass_kg,
            roadload_a_n: b.roadload_a_n,
            roadload_b_n_s_per_m: b.roadload_b_n_s_per_m,
            roadload_c_n_s2_per_m2: b.roadload_c_n_s2_per_m2,
            wheel_radius_m: b.wheel_radius_m,
            final_drive: data.spec.driveline.final_drive,
            initial_speed_m_per_s: 0.0,
            pedal_mode: data.spec.interface.pedal_mode,
        }
    }

    /// Checks every value's range.
    pub fn validate(&self) -> Result<(), ModelError> {
        let check = |name: &'static str, value: f64, ok: bool, allowed: &'static str| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(ModelError::Parameter {
                    name,
                    value,
                    allowed,
                })
            }
        };
        check("mass", self.mass_kg, self.mass_kg > 0.0, "> 0 kg")?;
        check(
            "roadload_A",
            self.roadload_a_n,
            self.roadload_a_n >= 0.0,
            ">= 0 N",
        )?;
        check(
            "roadload_B",
            self.roadload_b_n_s_per_m,
            self.roadload_b_n_s_per_m >= 0.0,
            ">= 0 N.s/m",
        )?;
        check(
            "roadload_C",
            self.roadload_c_n_s2_per_m2,
            self.roadload_c_n_s2_per_m2 >= 0.0,
            ">= 0 N.s2/m2",
        )?;
        check(
            "wheel_radius",
            self.wheel_radius_m,
            self.wheel_radius_m > 0.0,
            "> 0 m",
        )?;
        check(
            "final_drive",
            self.final_drive,
            self.final_drive > 0.0,
            "> 0",
        )?;
        check(
            "initial_speed",
            self.initial_speed_m_per_s,
            self.initial_speed_m_per_s >= 0.0 && self.initial_speed_m_per_s <= 80.0,
            "0..80 m/s",
        )?;
        Ok(())
    }
}
