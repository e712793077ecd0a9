//! Turning a demanded acceleration into the FMU's inputs, whatever its interface: the demand
//! itself for acceleration-input FMUs, pedal positions from the pedal driver for pedal-input ones.

use crate::fmu::pedal_driver::{PedalDriver, PedalDriverParams};
use crate::fmu::{FmuError, InterfaceKind, Signal, VehicleModel};

/// Sets acceleration demand and road grade on a model before each step.
#[derive(Debug, Clone)]
pub struct Actuator {
    interface: InterfaceKind,
    pedal: PedalDriver,
    has_grade: bool,
    has_accel_output: bool,
    v_prev_mps: Option<f64>,
}

impl Actuator {
    /// An actuator for `model`'s interface.
    pub fn new(model: &dyn VehicleModel, pedal: PedalDriverParams) -> Self {
        Self {
            interface: model.mapping().interface,
            pedal: PedalDriver::new(pedal),
            has_grade: model.has(Signal::RoadGrade),
            has_accel_output: model.has(Signal::VehicleAccel),
            v_prev_mps: None,
        }
    }

    /// Sets the inputs for the next step of `step_s`: demanded acceleration `accel_mps2` [m/s²]
    /// on road grade `grade_rad` [rad].
    pub fn apply(
        &mut self,
        model: &mut dyn VehicleModel,
        accel_mps2: f64,
        grade_rad: f64,
        step_s: f64,
    ) -> Result<(), FmuError> {
        match self.interface {
            InterfaceKind::Acceleration => model.set_input(Signal::AccelDemand, accel_mps2)?,
            InterfaceKind::Pedal => {
                let v = model.output(Signal::VehicleSpeed)?;
                let measured = if self.has_accel_output {
                    model.output(Signal::VehicleAccel)?
                } else {
                    self.v_prev_mps.map_or(0.0, |vp| (v - vp) / step_s)
                };
                self.v_prev_mps = Some(v);
                let p = self.pedal.update(accel_mps2, measured, step_s);
                model.set_input(Signal::AcceleratorPedal, p.accelerator)?;
                model.set_input(Signal::BrakePedal, p.brake)?;
            }
        }
        if self.has_grade {
            model.set_input(Signal::RoadGrade, grade_rad)?;
        }
        Ok(())
    }
}
