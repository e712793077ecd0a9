//! One FMI 3.0 Co-Simulation instance: the state machine around a [`VehicleModel`], value access
//! by value reference (the same table and the same mapping onto the model as the 2.0 layer), and
//! logging through the importer's `fmi3LogMessageCallback`.

use crate::model_description;
use crate::types::*;
use std::ffi::CString;
use vdpt::model::{Inputs, Outputs, VehicleModel};
use vdpt::parameters::Parameters;
use vdpt::variables::{Causality, VarId, VarType, Variable, by_reference};
use vdpt::vehicle_data::VehicleData;

/// FMI 3.0 Co-Simulation states (the ones this FMU distinguishes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    Instantiated,
    InitializationMode,
    /// Only with `eventModeUsed = true`; the model has no events, so nothing changes here.
    EventMode,
    StepMode,
    Terminated,
    /// After fmi3Error/fmi3Fatal from a step: only get, terminate, reset and free are allowed.
    Error,
}

/// Log categories (see `model_description::LOG_CATEGORIES`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    Events,
    Warning,
    Error,
    Calls,
}

impl Category {
    fn index(self) -> usize {
        match self {
            Category::Events => 0,
            Category::Warning => 1,
            Category::Error => 2,
            Category::Calls => 3,
        }
    }

    fn name(self) -> &'static str {
        model_description::LOG_CATEGORIES[self.index()].0
    }
}

/// The importer's logger and its environment pointer.
#[derive(Debug, Clone, Copy)]
pub struct Logger {
    pub environment: Fmi3InstanceEnvironment,
    pub callback: Fmi3LogMessageCallback,
}

impl Logger {
    /// Calls the callback (if any) with `message`.
    pub fn send(&self, status: Fmi3Status, category: &str, message: &str) {
        let Some(cb) = self.callback else {
            return;
        };
        let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
        let cat = CString::new(category).unwrap_or_default();
        // SAFETY: the callback is the importer's fmi3LogMessageCallback; both strings are
        // NUL-terminated and outlive the call.
        unsafe { cb(self.environment, status, cat.as_ptr(), msg.as_ptr()) };
    }
}

/// What fmi3DoStep reports besides its status.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResult {
    pub status: Fmi3Status,
    /// The FMU time after the call [s] (the communication point itself when the step failed).
    pub last_successful_time_s: f64,
}

/// An instantiated FMU.
pub struct Instance {
    name: String,
    logger: Logger,
    logging_on: bool,
    /// Enabled debug categories (all when logging is switched on without a list).
    enabled: [bool; 4],
    event_mode_used: bool,
    pub state: State,
    data: VehicleData,
    params: Parameters,
    inputs: Inputs,
    start_time_s: f64,
    model: Option<VehicleModel>,
}

/// Failure of fmi3InstantiateCoSimulation (logged by the caller).
pub type InstantiateError = String;

impl Instance {
    /// Loads the vehicle from `resource_dir` and checks the instantiation token against it.
    pub fn new(
        name: String,
        token: &str,
        resource_dir: &std::path::Path,
        logger: Logger,
        logging_on: bool,
        event_mode_used: bool,
    ) -> Result<Self, InstantiateError> {
        let data = VehicleData::load(resource_dir).map_err(|e| e.to_string())?;
        let (_, expected) = model_description::generate(&data).map_err(|e| e.to_string())?;
        if token != expected {
            return Err(format!(
                "instantiationToken '{token}' does not match this FMU (expected '{expected}' for the resources in {})",
                resource_dir.display()
            ));
        }
        let params = Parameters::defaults(&data);
        Ok(Self {
            name,
            logger,
            logging_on,
            // logCalls (one line per call) only when asked for by fmi3SetDebugLogging.
            enabled: [true, true, true, false],
            event_mode_used,
            state: State::Instantiated,
            data,
            params,
            inputs: Inputs::default(),
            start_time_s: 0.0,
            model: None,
        })
    }

    /// The instance name given at instantiation.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Sends a message to the importer's logger. Errors and warnings are always sent; the other
    /// categories only when debug logging is on and the category is enabled.
    pub fn log(&self, status: Fmi3Status, category: Category, message: &str) {
        let debug = matches!(category, Category::Events | Category::Calls);
        if debug && !(self.logging_on && self.enabled[category.index()]) {
            return;
        }
        self.logger.send(
            status,
            category.name(),
            &format!("{}: {message}", self.name),
        );
    }

    /// Logs `message` as an error and returns fmi3Error.
    pub fn error(&self, message: &str) -> Fmi3Status {
        self.log(FMI3_ERROR, Category::Error, message);
        FMI3_ERROR
    }

    pub fn call(&self, what: &str) {
        self.log(FMI3_OK, Category::Calls, what);
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Fmi3Status {
        self.logging_on = on;
        if categories.is_empty() {
            self.enabled = [true; 4];
            return FMI3_OK;
        }
        let mut enabled = [false; 4];
        for c in categories {
            let Some(k) = model_description::LOG_CATEGORIES
                .iter()
                .position(|(n, _)| n == c)
            else {
                return self.error(&format!(
                    "fmi3SetDebugLogging: unknown log category '{c}' (known: logEvents, logStatusWarning, logStatusError, logCalls)"
                ));
            };
            enabled[k] = true;
        }
        self.enabled = enabled;
        FMI3_OK
    }

    fn require(&self, fname: &str, allowed: &[State]) -> Result<(), Fmi3Status> {
        if allowed.contains(&self.state) {
            Ok(())
        } else {
            Err(self.error(&format!(
                "{fname} is not allowed in state {:?} (allowed in: {allowed:?})",
                self.state
            )))
        }
    }

    /// fmi3EnterInitializationMode: the start time is given here in FMI 3.0.
    pub fn enter_initialization_mode(&mut self, start_time_s: f64) -> Fmi3Status {
        if let Err(s) = self.require("fmi3EnterInitializationMode", &[State::Instantiated]) {
            return s;
        }
        if !start_time_s.is_finite() {
            return self.error(&format!(
                "fmi3EnterInitializationMode: startTime {start_time_s} is not finite"
            ));
        }
        self.start_time_s = start_time_s;
        self.state = State::InitializationMode;
        FMI3_OK
    }

    pub fn exit_initialization_mode(&mut self) -> Fmi3Status {
        if let Err(s) = self.require("fmi3ExitInitializationMode", &[State::InitializationMode]) {
            return s;
        }
        match self.build_model() {
            Ok(()) => {
                self.state = if self.event_mode_used {
                    State::EventMode
                } else {
                    State::StepMode
                };
                FMI3_OK
            }
            Err(s) => s,
        }
    }

    pub fn enter_event_mode(&mut self) -> Fmi3Status {
        if !self.event_mode_used {
            return self
                .error("fmi3EnterEventMode: the instance was created with eventModeUsed = false");
        }
        if let Err(s) = self.require("fmi3EnterEventMode", &[State::StepMode]) {
            return s;
        }
        self.state = State::EventMode;
        FMI3_OK
    }

    pub fn enter_step_mode(&mut self) -> Fmi3Status {
        if let Err(s) = self.require("fmi3EnterStepMode", &[State::EventMode]) {
            return s;
        }
        self.state = State::StepMode;
        FMI3_OK
    }

    /// fmi3UpdateDiscreteStates in Event Mode: the model has no clocks or events, so nothing needs
    /// an update and no next event time is defined.
    pub fn update_discrete_states(&mut self) -> Fmi3Status {
        if let Err(s) = self.require("fmi3UpdateDiscreteStates", &[State::EventMode]) {
            return s;
        }
        FMI3_OK
    }

    fn build_model(&mut self) -> Result<(), Fmi3Status> {
        match VehicleModel::new(self.data.clone(), self.params) {
            Ok(mut m) => {
                m.set_inputs(self.inputs);
                m.update_outputs();
                self.model = Some(m);
                Ok(())
            }
            Err(e) => Err(self.error(&format!("initialisation failed: {e}"))),
        }
    }

    pub fn terminate(&mut self) -> Fmi3Status {
        if let Err(s) = self.require(
            "fmi3Terminate",
            &[
                State::InitializationMode,
                State::EventMode,
                State::StepMode,
                State::Error,
            ],
        ) {
            return s;
        }
        self.state = State::Terminated;
        FMI3_OK
    }

    pub fn reset(&mut self) -> Fmi3Status {
        self.params = Parameters::defaults(&self.data);
        self.inputs = Inputs::default();
        self.start_time_s = 0.0;
        self.model = None;
        self.state = State::Instantiated;
        FMI3_OK
    }

    fn lookup(&self, fname: &str, vr: u32, ty: VarType) -> Result<&'static Variable, Fmi3Status> {
        by_reference(vr, ty).ok_or_else(|| {
            self.error(&format!(
                "{fname}: no {} variable has value reference {vr}",
                model_description::type_element(ty)
            ))
        })
    }

    /// The model, built first when outputs are asked for during initialisation.
    fn ensure_model(&mut self, fname: &str) -> Result<&VehicleModel, Fmi3Status> {
        if self.model.is_none() {
            if self.state == State::Instantiated {
                return Err(self.error(&format!(
                    "{fname}: outputs are not available before fmi3EnterInitializationMode"
                )));
            }
            self.build_model()?;
        }
        self.model
            .as_ref()
            .ok_or_else(|| self.error(&format!("{fname}: model not available")))
    }

    pub fn get_float64(&mut self, vrs: &[u32], values: &mut [f64]) -> Fmi3Status {
        const F: &str = "fmi3GetFloat64";
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            if *vr == model_description::TIME_VALUE_REFERENCE {
                *out = self.time_s();
                continue;
            }
            let v = match self.lookup(F, *vr, VarType::Real) {
                Ok(v) => v,
                Err(s) => return s,
            };
            *out = match input_or_parameter(v.id, &self.inputs, &self.params) {
                Some(x) => x,
                None => {
                    let m = match self.ensure_model(F) {
                        Ok(m) => m,
                        Err(s) => return s,
                    };
                    match output_float64(v.id, m.outputs()) {
                        Some(x) => x,
                        None => return self.error(&format!("{F}: '{}' is not readable", v.name)),
                    }
                }
            };
        }
        FMI3_OK
    }

    pub fn get_int32(&mut self, vrs: &[u32], values: &mut [i32]) -> Fmi3Status {
        const F: &str = "fmi3GetInt32";
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let v = match self.lookup(F, *vr, VarType::Integer) {
                Ok(v) => v,
                Err(s) => return s,
            };
            match v.id {
                VarId::Gear => {
                    let m = match self.ensure_model(F) {
                        Ok(m) => m,
                        Err(s) => return s,
                    };
                    *out = m.outputs().gear as i32;
                }
                _ => return self.error(&format!("{F}: '{}' is not readable", v.name)),
            }
        }
        FMI3_OK
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [Fmi3Boolean]) -> Fmi3Status {
        const F: &str = "fmi3GetBoolean";
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let v = match self.lookup(F, *vr, VarType::Boolean) {
                Ok(v) => v,
                Err(s) => return s,
            };
            match v.id {
                VarId::PedalMode => *out = self.params.pedal_mode,
                _ => return self.error(&format!("{F}: '{}' is not readable", v.name)),
            }
        }
        FMI3_OK
    }

    /// Checks that variable `v` may be set now.
    fn settable(&self, fname: &str, v: &Variable) -> Result<(), Fmi3Status> {
        let ok = match v.causality {
            Causality::Output => {
                return Err(self.error(&format!(
                    "{fname}: '{}' is an output and cannot be set",
                    v.name
                )));
            }
            Causality::Parameter => {
                matches!(self.state, State::Instantiated | State::InitializationMode)
            }
            Causality::Input => matches!(
                self.state,
                State::Instantiated
                    | State::InitializationMode
                    | State::EventMode
                    | State::StepMode
            ),
        };
        if ok {
            Ok(())
        } else if v.causality == Causality::Parameter {
            Err(self.error(&format!(
                "{fname}: '{}' is a fixed parameter and can only be set before fmi3ExitInitializationMode (state is {:?})",
                v.name, self.state
            )))
        } else {
            Err(self.error(&format!(
                "{fname}: input '{}' cannot be set in state {:?}",
                v.name, self.state
            )))
        }
    }

    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Fmi3Status {
        const F: &str = "fmi3SetFloat64";
        for (vr, &x) in vrs.iter().zip(values) {
            if *vr == model_description::TIME_VALUE_REFERENCE {
                return self.error(&format!(
                    "{F}: 'time' (value reference {vr}) is the independent variable and cannot be set"
                ));
            }
            let v = match self.lookup(F, *vr, VarType::Real) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if let Err(s) = self.settable(F, v) {
                return s;
            }
            if !x.is_finite() {
                return self.error(&format!("{F}: '{}' = {x} is not finite", v.name));
            }
            if let (Some(lo), Some(hi)) = (v.min, v.max) {
                if !(lo..=hi).contains(&x) {
                    return self.error(&format!("{F}: '{}' = {x} is outside [{lo}, {hi}]", v.name));
                }
            }
            if !set_input_or_parameter(v.id, x, &mut self.inputs, &mut self.params) {
                return self.error(&format!("{F}: '{}' cannot be set", v.name));
            }
            if v.causality == Causality::Parameter {
                // Parameters change the model: rebuild it when next needed.
                self.model = None;
            }
        }
        if let Some(m) = self.model.as_mut() {
            m.set_inputs(self.inputs);
        }
        FMI3_OK
    }

    /// fmi3SetInt32: the only Int32 variable (`gear`) is an output, so every call with a value
    /// reference is refused with the reason.
    pub fn set_int32(&mut self, vrs: &[u32], _values: &[i32]) -> Fmi3Status {
        const F: &str = "fmi3SetInt32";
        for vr in vrs {
            let v = match self.lookup(F, *vr, VarType::Integer) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if let Err(s) = self.settable(F, v) {
                return s;
            }
        }
        FMI3_OK
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[Fmi3Boolean]) -> Fmi3Status {
        const F: &str = "fmi3SetBoolean";
        for (vr, &x) in vrs.iter().zip(values) {
            let v = match self.lookup(F, *vr, VarType::Boolean) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if let Err(s) = self.settable(F, v) {
                return s;
            }
            match v.id {
                VarId::PedalMode => self.params.pedal_mode = x,
                _ => return self.error(&format!("{F}: '{}' cannot be set", v.name)),
            }
            self.model = None;
        }
        FMI3_OK
    }

    /// Simulation time [s] of the FMU (start time + model time).
    pub fn time_s(&self) -> f64 {
        self.start_time_s + self.model.as_ref().map_or(0.0, |m| m.time_s())
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> StepResult {
        let status = self.step_status(t, h);
        StepResult {
            status,
            last_successful_time_s: self.time_s(),
        }
    }

    fn step_status(&mut self, t: f64, h: f64) -> Fmi3Status {
        const F: &str = "fmi3DoStep";
        if let Err(s) = self.require(F, &[State::StepMode]) {
            return s;
        }
        if !(h.is_finite() && h > 0.0) {
            return self.error(&format!(
                "{F}: communicationStepSize {h} is invalid (allowed: finite and > 0)"
            ));
        }
        let now = self.time_s();
        if !t.is_finite() || (t - now).abs() > 1e-9 * now.abs().max(1.0) {
            return self.error(&format!(
                "{F}: currentCommunicationPoint {t} differs from the FMU time {now}"
            ));
        }
        let Some(m) = self.model.as_mut() else {
            return self.error(&format!("{F}: model not initialised"));
        };
        let before = *m.outputs();
        if let Err(e) = m.step(h) {
            return self.error(&format!("{F}: {e}"));
        }
        let o = *m.outputs();
        if !outputs_finite(&o) {
            self.state = State::Error;
            return self.error(&format!("{F}: non-finite output at t = {}", t + h));
        }
        self.log_events(t + h, &before, &o);
        FMI3_OK
    }

    /// Logs gear shifts, lock-up and fuel cut-off changes (category logEvents).
    fn log_events(&self, t: f64, before: &Outputs, o: &Outputs) {
        if o.gear != before.gear {
            self.log(
                FMI3_OK,
                Category::Events,
                &format!("t = {t:.3} s: gear {} -> {}", before.gear, o.gear),
            );
        }
        if o.lockup != before.lockup {
            let what = if o.lockup { "closed" } else { "open" };
            self.log(
                FMI3_OK,
                Category::Events,
                &format!("t = {t:.3} s: lock-up {what}"),
            );
        }
        if o.fuel_cut != before.fuel_cut {
            let what = if o.fuel_cut { "on" } else { "off" };
            self.log(
                FMI3_OK,
                Category::Events,
                &format!("t = {t:.3} s: fuel cut-off {what}"),
            );
        }
    }
}

/// The value of a Float64 input or parameter; `None` for outputs.
fn input_or_parameter(id: VarId, i: &Inputs, p: &Parameters) -> Option<f64> {
    Some(match id {
        VarId::AccelDemand => i.accel_demand_m_per_s2,
        VarId::RoadGrade => i.road_grade_rad,
        VarId::AcceleratorPedal => i.accelerator_pedal,
        VarId::BrakePedal => i.brake_pedal,
        VarId::Mass => p.mass_kg,
        VarId::RoadloadA => p.roadload_a_n,
        VarId::RoadloadB => p.roadload_b_n_s_per_m,
        VarId::RoadloadC => p.roadload_c_n_s2_per_m2,
        VarId::WheelRadius => p.wheel_radius_m,
        VarId::FinalDrive => p.final_drive,
        VarId::InitialSpeed => p.initial_speed_m_per_s,
        _ => return None,
    })
}

/// Sets a Float64 input or parameter; `false` if `id` is neither.
fn set_input_or_parameter(id: VarId, x: f64, i: &mut Inputs, p: &mut Parameters) -> bool {
    match id {
        VarId::AccelDemand => i.accel_demand_m_per_s2 = x,
        VarId::RoadGrade => i.road_grade_rad = x,
        VarId::AcceleratorPedal => i.accelerator_pedal = x,
        VarId::BrakePedal => i.brake_pedal = x,
        VarId::Mass => p.mass_kg = x,
        VarId::RoadloadA => p.roadload_a_n = x,
        VarId::RoadloadB => p.roadload_b_n_s_per_m = x,
        VarId::RoadloadC => p.roadload_c_n_s2_per_m2 = x,
        VarId::WheelRadius => p.wheel_radius_m = x,
        VarId::FinalDrive => p.final_drive = x,
        VarId::InitialSpeed => p.initial_speed_m_per_s = x,
        _ => return false,
    }
    true
}

/// The value of a Float64 output; `None` for other variables.
fn output_float64(id: VarId, o: &Outputs) -> Option<f64> {
    Some(match id {
        VarId::VehicleSpeed => o.vehicle_speed_m_per_s,
        VarId::VehicleAccel => o.vehicle_accel_m_per_s2,
        VarId::Distance => o.distance_m,
        VarId::FuelRate => o.fuel_rate_g_per_s,
        VarId::FuelMass => o.fuel_mass_g,
        VarId::EngineSpeed => o.engine_speed_rpm,
        VarId::EngineTorque => o.engine_torque_n_m,
        VarId::BrakeForce => o.brake_force_n,
        _ => return None,
    })
}

fn outputs_finite(o: &Outputs) -> bool {
    [
        o.vehicle_speed_m_per_s,
        o.vehicle_accel_m_per_s2,
        o.distance_m,
        o.fuel_rate_g_per_s,
        o.fuel_mass_g,
        o.engine_speed_rpm,
        o.engine_torque_n_m,
        o.brake_force_n,
    ]
    .iter()
    .all(|x| x.is_finite())
}
