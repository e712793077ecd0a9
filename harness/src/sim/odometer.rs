//! The ego's longitudinal state and its integrals from the FMU outputs: position, acceleration,
//! distance and fuel (the FMU's cumulative `fuel_mass` where mapped, and always the harness's
//! own trapezoidal integral of `fuel_rate`) and, where `brake_force` is mapped, the energy the
//! friction brakes dissipated.

use crate::fmu::{FmuError, Signal, VehicleModel};

use super::RunFigures;
use super::invariants::StepOutputs;

/// Integrates what the FMU does not output itself, step by step.
#[derive(Debug, Clone)]
pub struct Odometer {
    has_distance: bool,
    has_accel: bool,
    has_fuel_mass: bool,
    /// `fuel_mass` at the start [g].
    fuel_mass_0_g: f64,
    /// `fuel_rate` after the previous step [g/s].
    fuel_rate_prev_gps: f64,
    /// ∫ v dt [m], used when the FMU has no `distance` output.
    distance_integral_m: f64,
    /// Speed before the previous step [m/s], for the acceleration of FMUs without that output.
    v_prev_mps: f64,
    /// The `distance` and `fuel_mass` outputs after the previous step [m], [g], when mapped.
    distance_prev_m: Option<f64>,
    fuel_mass_prev_g: Option<f64>,
    /// Friction-brake power after the previous step [W] (`brake_force` · speed), when mapped.
    brake_power_prev_w: Option<f64>,
}

impl Odometer {
    /// Starts at the model's current outputs.
    pub fn start(model: &dyn VehicleModel) -> Result<Self, FmuError> {
        let has_fuel_mass = model.has(Signal::FuelMass);
        let has_distance = model.has(Signal::Distance);
        let output_if = |has: bool, s: Signal| has.then(|| model.output(s)).transpose();
        let v0 = model.output(Signal::VehicleSpeed)?;
        let brake_force_n = output_if(model.has(Signal::BrakeForce), Signal::BrakeForce)?;
        Ok(Self {
            brake_power_prev_w: brake_force_n.map(|f| brake_power_w(f, v0)),
            distance_prev_m: output_if(has_distance, Signal::Distance)?,
            fuel_mass_prev_g: output_if(has_fuel_mass, Signal::FuelMass)?,
            has_distance,
            has_accel: model.has(Signal::VehicleAccel),
            has_fuel_mass,
            fuel_mass_0_g: if has_fuel_mass {
                model.output(Signal::FuelMass)?
            } else {
                0.0
            },
            fuel_rate_prev_gps: model.output(Signal::FuelRate)?,
            distance_integral_m: 0.0,
            v_prev_mps: v0,
        })
    }

    /// Speed at the start [m/s].
    pub fn start_speed_mps(&self) -> f64 {
        self.v_prev_mps
    }

    /// Acceleration [m/s²]: the FMU's output, else the backward difference of speed `v_mps`
    /// over the step `h_s`.
    pub fn accel_mps2(
        &self,
        model: &dyn VehicleModel,
        v_mps: f64,
        h_s: f64,
    ) -> Result<f64, FmuError> {
        if self.has_accel {
            model.output(Signal::VehicleAccel)
        } else {
            Ok((v_mps - self.v_prev_mps) / h_s)
        }
    }

    /// Distance driven [m]: the FMU's output, else the integral of speed.
    pub fn driven_m(&self, model: &dyn VehicleModel) -> Result<f64, FmuError> {
        if self.has_distance {
            model.output(Signal::Distance)
        } else {
            Ok(self.distance_integral_m)
        }
    }

    /// After a step of `h_s` that started at speed `v_mps` and ended at `time_s`: the fuel and
    /// distance integrals. Returns the step's outputs for the plausibility checks.
    pub fn after_step(
        &mut self,
        model: &dyn VehicleModel,
        v_mps: f64,
        time_s: f64,
        h_s: f64,
        fig: &mut RunFigures,
    ) -> Result<StepOutputs, FmuError> {
        let fuel_rate = model.output(Signal::FuelRate)?;
        fig.fuel_rate_integral_g += trapezoid(self.fuel_rate_prev_gps, fuel_rate, h_s);
        self.fuel_rate_prev_gps = fuel_rate;
        let v1 = model.output(Signal::VehicleSpeed)?;
        self.distance_integral_m += trapezoid(v_mps, v1, h_s);
        self.v_prev_mps = v_mps;
        let mut fuel_mass_g = None;
        if self.has_fuel_mass {
            let m1 = model.output(Signal::FuelMass)?;
            fig.fuel_mass_g = Some(m1 - self.fuel_mass_0_g);
            fuel_mass_g = self.fuel_mass_prev_g.replace(m1).map(|m0| (m0, m1));
        }
        if let Some(p0) = self.brake_power_prev_w {
            let p1 = brake_power_w(model.output(Signal::BrakeForce)?, v1);
            *fig.brake_energy_j.get_or_insert(0.0) += trapezoid(p0, p1, h_s);
            self.brake_power_prev_w = Some(p1);
        }
        let mut distance_m = None;
        if self.has_distance {
            let d1 = model.output(Signal::Distance)?;
            distance_m = self.distance_prev_m.replace(d1).map(|d0| (d0, d1));
        }
        Ok(StepOutputs {
            time_s,
            h_s,
            v0_mps: v_mps,
            v1_mps: v1,
            fuel_rate_gps: fuel_rate,
            fuel_mass_g,
            distance_m,
        })
    }
}

/// Power [W] dissipated by the friction brakes: the (positive) brake force [N] times speed.
fn brake_power_w(brake_force_n: f64, v_mps: f64) -> f64 {
    brake_force_n.abs() * v_mps.max(0.0)
}

/// Trapezoidal integral of a quantity going from `y0` to `y1` over `h_s`.
fn trapezoid(y0: f64, y1: f64, h_s: f64) -> f64 {
    0.5 * (y1 + y0) * h_s
}
