//! One FMU instance: the FMI 2.0 Co-Simulation state machine around a [`VehicleModel`], value
//! access by value reference, and logging through the environment's callback.

use super::types::*;
use crate::model::{Inputs, VehicleModel};
use crate::model_description;
use crate::parameters::Parameters;
use crate::variables::{Causality, VarId, VarType, Variable, by_reference};
use crate::vehicle_data::VehicleData;
use std::ffi::CString;

/// FMI 2.0 Co-Simulation states (the ones this FMU distinguishes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    /// After fmi2Error/fmi2Fatal from a step: only get, reset and free are allowed.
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
    fn name(self) -> &'static str {
        match self {
            Category::Events => "logEvents",
            Category::Warning => "logStatusWarning",
            Category::Error => "logStatusError",
            Category::Calls => "logCalls",
        }
    }
}

/// An instantiated FMU.
pub struct Instance {
    name: CString,
    callbacks: Fmi2CallbackFunctions,
    logging_on: bool,
    /// Enabled categories (all when logging is switched on without a list).
    enabled: [bool; 4],
    pub state: State,
    data: VehicleData,
    params: Parameters,
    inputs: Inputs,
    start_time_s: f64,
    model: Option<VehicleModel>,
}

/// Failure of fmi2Instantiate (logged by the caller through the callback).
pub type InstantiateError = String;

fn category_index(c: Category) -> usize {
    match c {
        Category::Events => 0,
        Category::Warning => 1,
        Category::Error => 2,
        Category::Calls => 3,
    }
}

impl Instance {
    /// Loads the vehicle from `resource_dir` and checks the GUID against it.
    pub fn new(
        name: CString,
        guid: &str,
        resource_dir: &std::path::Path,
        callbacks: Fmi2CallbackFunctions,
        logging_on: bool,
    ) -> Result<Self, InstantiateError> {
        let data = VehicleData::load(resource_dir).map_err(|e| e.to_string())?;
        let (_, expected) = model_description::generate(&data).map_err(|e| e.to_string())?;
        if guid != expected {
            return Err(format!(
                "GUID '{guid}' does not match this FMU (expected '{expected}' for the resources in {})",
                resource_dir.display()
            ));
        }
        let params = Parameters::defaults(&data);
        Ok(Self {
            name,
            callbacks,
            logging_on,
            // logCalls (one line per call) only when asked for by fmi2SetDebugLogging.
            enabled: [true, true, true, false],
            state: State::Instantiated,
            data,
            params,
            inputs: Inputs::default(),
            start_time_s: 0.0,
            model: None,
        })
    }

    /// Sends a message to the environment's logger. Errors and warnings are always sent; the other
    /// categories only when debug logging is on and the category is enabled.
    pub fn log(&self, status: Fmi2Status, category: Category, message: &str) {
        let debug = matches!(category, Category::Events | Category::Calls);
        if debug && !(self.logging_on && self.enabled[category_index(category)]) {
            return;
        }
        log_raw(
            &self.callbacks,
            &self.name,
            status,
            category.name(),
            message,
        );
    }

    /// Logs `message` as an error and returns fmi2Error.
    pub fn error(&self, message: &str) -> Fmi2Status {
        self.log(FMI2_ERROR, Category::Error, message);
        FMI2_ERROR
    }

    pub fn call(&self, what: &str) {
        self.log(FMI2_OK, Category::Calls, what);
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Fmi2Status {
        self.logging_on = on;
        if categories.is_empty() {
            self.enabled = [true; 4];
            return FMI2_OK;
        }
        let mut enabled = [false; 4];
        for c in categories {
            let k = match c.as_str() {
                "logEvents" => 0,
                "logStatusWarning" => 1,
                "logStatusError" => 2,
                "logCalls" => 3,
                other => {
                    return self.error(&format!(
                        "fmi2SetDebugLogging: unknown log category '{other}' (known: logEvents, logStatusWarning, logStatusError, logCalls)"
                    ));
                }
            };
            enabled[k] = true;
        }
        self.enabled = enabled;
        FMI2_OK
    }

    fn require(&self, fname: &str, allowed: &[State]) -> Result<(), Fmi2Status> {
        if allowed.contains(&self.state) {
            Ok(())
        } else {
            Err(self.error(&format!(
                "{fname} is not allowed in state {:?} (allowed in: {allowed:?})",
                self.state
            )))
        }
    }

    pub fn setup_experiment(&mut self, start_time_s: f64) -> Fmi2Status {
        if let Err(s) = self.require("fmi2SetupExperiment", &[State::Instantiated]) {
            return s;
        }
        if !start_time_s.is_finite() {
            return self.error(&format!(
                "fmi2SetupExperiment: start time {start_time_s} is not finite"
            ));
        }
        self.start_time_s = start_time_s;
        FMI2_OK
    }

    pub fn enter_initialization_mode(&mut self) -> Fmi2Status {
        if let Err(s) = self.require("fmi2EnterInitializationMode", &[State::Instantiated]) {
            return s;
        }
        self.state = State::InitializationMode;
        FMI2_OK
    }

    pub fn exit_initialization_mode(&mut self) -> Fmi2Status {
        if let Err(s) = self.require("fmi2ExitInitializationMode", &[State::InitializationMode]) {
            return s;
        }
        match self.build_model() {
            Ok(()) => {
                self.state = State::StepComplete;
                FMI2_OK
            }
            Err(s) => s,
        }
    }

    fn build_model(&mut self) -> Result<(), Fmi2Status> {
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

    pub fn terminate(&mut self) -> Fmi2Status {
        if let Err(s) = self.require(
            "fmi2Terminate",
            &[State::InitializationMode, State::StepComplete, State::Error],
        ) {
            return s;
        }
        self.state = State::Terminated;
        FMI2_OK
    }

    pub fn reset(&mut self) -> Fmi2Status {
        self.params = Parameters::defaults(&self.data);
        self.inputs = Inputs::default();
        self.start_time_s = 0.0;
        self.model = None;
        self.state = State::Instantiated;
        FMI2_OK
    }

    fn lookup(&self, fname: &str, vr: u32, ty: VarType) -> Result<&'static Variable, Fmi2Status> {
        by_reference(vr, ty).ok_or_else(|| {
            self.error(&format!(
                "{fname}: no {ty:?} variable has value reference {vr}"
            ))
        })
    }

    /// Model outputs, building the model first when asked during initialisation.
    fn ensure_model(&mut self, fname: &str) -> Result<&VehicleModel, Fmi2Status> {
        if self.model.is_none() {
            if self.state == State::Instantiated {
                return Err(self.error(&format!(
                    "{fname}: outputs are not available before fmi2EnterInitializationMode"
                )));
            }
            self.build_model()?;
        }
        // Built just above or before.
        self.model
            .as_ref()
            .ok_or_else(|| self.error(&format!("{fname}: model not available")))
    }

    fn get_state_allowed(&self, fname: &str) -> Result<(), Fmi2Status> {
        self.require(
            fname,
            &[
                State::InitializationMode,
                State::StepComplete,
                State::Terminated,
                State::Error,
            ],
        )
        .or_else(|e| {
            // Parameters and inputs may be read right after instantiation too.
            if self.state == State::Instantiated {
                Ok(())
            } else {
                Err(e)
            }
        })
    }

    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Fmi2Status {
        if let Err(s) = self.get_state_allowed("fmi2GetReal") {
            return s;
        }
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let v = match self.lookup("fmi2GetReal", *vr, VarType::Real) {
                Ok(v) => v,
                Err(s) => return s,
            };
            let p = &self.params;
            let i = &self.inputs;
            *out = match v.id {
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
                id => {
                    let m = match self.ensure_model("fmi2GetReal") {
                        Ok(m) => m,
                        Err(s) => return s,
                    };
                    let o = m.outputs();
                    match id {
                        VarId::VehicleSpeed => o.vehicle_speed_m_per_s,
                        VarId::VehicleAccel => o.vehicle_accel_m_per_s2,
                        VarId::Distance => o.distance_m,
                        VarId::FuelRate => o.fuel_rate_g_per_s,
                        VarId::FuelMass => o.fuel_mass_g,
                        VarId::EngineSpeed => o.engine_speed_rpm,
                        VarId::EngineTorque => o.engine_torque_n_m,
                        VarId::BrakeForce => o.brake_force_n,
                        _ => {
                            return self
                                .error(&format!("fmi2GetReal: '{}' is not readable", v.name));
                        }
                    }
                }
            };
        }
        FMI2_OK
    }

    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Fmi2Status {
        if let Err(s) = self.get_state_allowed("fmi2GetInteger") {
            return s;
        }
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let v = match self.lookup("fmi2GetInteger", *vr, VarType::Integer) {
                Ok(v) => v,
                Err(s) => return s,
            };
            match v.id {
                VarId::Gear => {
                    let m = match self.ensure_model("fmi2GetInteger") {
                        Ok(m) => m,
                        Err(s) => return s,
                    };
                    *out = m.outputs().gear as i32;
                }
                _ => return self.error(&format!("fmi2GetInteger: '{}' is not readable", v.name)),
            }
        }
        FMI2_OK
    }

    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [Fmi2Boolean]) -> Fmi2Status {
        if let Err(s) = self.get_state_allowed("fmi2GetBoolean") {
            return s;
        }
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let v = match self.lookup("fmi2GetBoolean", *vr, VarType::Boolean) {
                Ok(v) => v,
                Err(s) => return s,
            };
            match v.id {
                VarId::PedalMode => *out = self.params.pedal_mode as Fmi2Boolean,
                _ => return self.error(&format!("fmi2GetBoolean: '{}' is not readable", v.name)),
            }
        }
        FMI2_OK
    }

    /// Checks that variable `v` may be set now.
    fn settable(&self, fname: &str, v: &Variable) -> Result<(), Fmi2Status> {
        match v.causality {
            Causality::Output => Err(self.error(&format!(
                "{fname}: '{}' is an output and cannot be set",
                v.name
            ))),
            Causality::Parameter => {
                if matches!(self.state, State::Instantiated | State::InitializationMode) {
                    Ok(())
                } else {
                    Err(self.error(&format!(
                        "{fname}: '{}' is a fixed parameter and can only be set before fmi2ExitInitializationMode (state is {:?})",
                        v.name, self.state
                    )))
                }
            }
            Causality::Input => {
                if matches!(
                    self.state,
                    State::Instantiated | State::InitializationMode | State::StepComplete
                ) {
                    Ok(())
                } else {
                    Err(self.error(&format!(
                        "{fname}: input '{}' cannot be set in state {:?}",
                        v.name, self.state
                    )))
                }
            }
        }
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Fmi2Status {
        for (vr, &x) in vrs.iter().zip(values) {
            let v = match self.lookup("fmi2SetReal", *vr, VarType::Real) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if let Err(s) = self.settable("fmi2SetReal", v) {
                return s;
            }
            if !x.is_finite() {
                return self.error(&format!("fmi2SetReal: '{}' = {x} is not finite", v.name));
            }
            if let (Some(lo), Some(hi)) = (v.min, v.max) {
                if !(lo..=hi).contains(&x) {
                    return self.error(&format!(
                        "fmi2SetReal: '{}' = {x} is outside [{lo}, {hi}]",
                        v.name
                    ));
                }
            }
            let p = &mut self.params;
            let i = &mut self.inputs;
            match v.id {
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
                _ => return self.error(&format!("fmi2SetReal: '{}' cannot be set", v.name)),
            }
            if v.causality == Causality::Parameter {
                // Parameters change the model: rebuild it when next needed.
                self.model = None;
            }
        }
        if let Some(m) = self.model.as_mut() {
            m.set_inputs(self.inputs);
        }
        FMI2_OK
    }

    pub fn set_integer(&mut self, vrs: &[u32], _values: &[i32]) -> Fmi2Status {
        for vr in vrs {
            let v = match self.lookup("fmi2SetInteger", *vr, VarType::Integer) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if let Err(s) = self.settable("fmi2SetInteger", v) {
                return s;
            }
        }
        FMI2_OK
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[Fmi2Boolean]) -> Fmi2Status {
        for (vr, &x) in vrs.iter().zip(values) {
            let v = match self.lookup("fmi2SetBoolean", *vr, VarType::Boolean) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if let Err(s) = self.settable("fmi2SetBoolean", v) {
                return s;
            }
            match v.id {
                VarId::PedalMode => self.params.pedal_mode = x != FMI2_FALSE,
                _ => return self.error(&format!("fmi2SetBoolean: '{}' cannot be set", v.name)),
            }
            self.model = None;
        }
        FMI2_OK
    }

    /// Simulation time [s] of the FMU (start time + model time).
    pub fn time_s(&self) -> f64 {
        self.start_time_s + self.model.as_ref().map_or(0.0, |m| m.time_s())
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Fmi2Status {
        if let Err(s) = self.require("fmi2DoStep", &[State::StepComplete]) {
            return s;
        }
        if !(h.is_finite() && h > 0.0) {
            return self.error(&format!(
                "fmi2DoStep: communicationStepSize {h} is invalid (allowed: finite and > 0)"
            ));
        }
        let now = self.time_s();
        if !t.is_finite() || (t - now).abs() > 1e-9 * now.abs().max(1.0) {
            return self.error(&format!(
                "fmi2DoStep: currentCommunicationPoint {t} differs from the FMU time {now}"
            ));
        }
        let Some(m) = self.model.as_mut() else {
            return self.error("fmi2DoStep: model not initialised");
        };
        let gear = m.outputs().gear;
        let lock = m.outputs().lockup;
        let cut = m.outputs().fuel_cut;
        if let Err(e) = m.step(h) {
            return self.error(&format!("fmi2DoStep: {e}"));
        }
        let o = *m.outputs();
        let finite = [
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
        .all(|x| x.is_finite());
        if !finite {
            self.state = State::Error;
            return self.error(&format!("fmi2DoStep: non-finite output at t = {}", t + h));
        }
        if o.gear != gear {
            self.log(
                FMI2_OK,
                Category::Events,
                &format!("t = {:.3} s: gear {gear} -> {}", t + h, o.gear),
            );
        }
        if o.lockup != lock {
            self.log(
                FMI2_OK,
                Category::Events,
                &format!(
                    "t = {:.3} s: lock-up {}",
                    t + h,
                    if o.lockup { "closed" } else { "open" }
                ),
            );
        }
        if o.fuel_cut != cut {
            self.log(
                FMI2_OK,
                Category::Events,
                &format!(
                    "t = {:.3} s: fuel cut-off {}",
                    t + h,
                    if o.fuel_cut { "on" } else { "off" }
                ),
            );
        }
        FMI2_OK
    }
}

/// Calls the logger callback (if any) with `message` passed through a "%s" format.
pub fn log_raw(
    callbacks: &Fmi2CallbackFunctions,
    name: &CString,
    status: Fmi2Status,
    category: &str,
    message: &str,
) {
    let Some(logger) = callbacks.logger else {
        return;
    };
    let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
    let cat = CString::new(category).unwrap_or_default();
    // SAFETY: the logger is the environment's fmi2CallbackLogger; every string is NUL-terminated
    // and outlives the call; the message goes through "%s" so it is never taken as a format.
    unsafe {
        logger(
            callbacks.component_environment,
            name.as_ptr(),
            status,
            cat.as_ptr(),
            c"%s".as_ptr(),
            msg.as_ptr(),
        );
    }
}
