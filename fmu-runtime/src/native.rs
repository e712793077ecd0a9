//! The `native` backend: the FMU's shared library loaded in-process through the `fmi` crate,
//! FMI 2.0 and 3.0, Co-Simulation and Model Exchange.

use std::path::Path;

use fmi::fmi2::Fmi2Error;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation as _, Common as Common2, ModelExchange as _};
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::{
    CoSimulation as _, Common as Common3, Fmi3Error, Fmi3Model as _, GetSet as _,
    ModelExchange as _,
};
use fmi::traits::FmiImport;

use super::archive::{FmuArchive, InterfaceType, RunnableInterface};
use super::description::FmiVersion;
use super::error::{FmiStatus, FmuError, RuntimeError};
use super::native_log::LogCapture;
use super::slave::{Common, EventUpdate, FmuSlave, MeInstance, SlaveError, SlaveResult, StepEnd};

fn status2<T>(call: &'static str, r: Result<T, Fmi2Error>) -> SlaveResult<T> {
    r.map_err(|e| SlaveError::Status {
        call,
        status: match e {
            Fmi2Error::Discard => FmiStatus::Discard,
            Fmi2Error::Error => FmiStatus::Error,
            Fmi2Error::Fatal => FmiStatus::Fatal,
            Fmi2Error::TypesPlatformMismatch(_) => FmiStatus::Error,
        },
    })
}

fn status3<T>(call: &'static str, r: Result<T, Fmi3Error>) -> SlaveResult<T> {
    r.map_err(|e| SlaveError::Status {
        call,
        status: match e {
            Fmi3Error::Discard => FmiStatus::Discard,
            Fmi3Error::Error => FmiStatus::Error,
            Fmi3Error::Fatal => FmiStatus::Fatal,
        },
    })
}

fn load_error(path: &Path, message: String) -> FmuError {
    FmuError::Runtime(RuntimeError::Load {
        path: path.to_owned(),
        message,
    })
}

/// Extracts `archive` and reads back its model description for the `fmi` crate.
fn extract(archive: &FmuArchive) -> Result<(tempfile::TempDir, String), FmuError> {
    let dir = archive.extract()?;
    let xml = std::fs::read_to_string(dir.path().join(super::archive::MODEL_DESCRIPTION)).map_err(
        |source| {
            FmuError::Archive(super::archive::ArchiveError::Io {
                path: archive.path.clone(),
                source,
            })
        },
    )?;
    Ok((dir, xml))
}

/// Instantiates `archive` through the `fmi` crate for interface `iface`: a Co-Simulation slave,
/// or a Model Exchange instance (for the runtime's integrator).
pub enum NativeInstance {
    Cs(Box<dyn FmuSlave>),
    Me(Box<dyn MeInstance>),
}

/// Loads and instantiates the FMU (extracted by the runtime's own checked extraction).
pub fn instantiate(
    archive: &FmuArchive,
    iface: &RunnableInterface,
) -> Result<NativeInstance, FmuError> {
    let (dir, xml) = extract(archive)?;
    super::native_symbols::check_binary(archive, iface, dir.path())?;
    let path = archive.path.as_path();
    let log = LogCapture::register("multicruise-native");
    let failed = |call: &str, e: fmi::Error, log: &LogCapture| {
        load_error(
            path,
            format!(
                "{call} failed ({e}); {}",
                super::error::format_log(&log.lines())
            ),
        )
    };
    Ok(match iface.fmi_version {
        FmiVersion::V2 => {
            let import = Fmi2Import::new(dir, &xml).map_err(|e| load_error(path, e.to_string()))?;
            match iface.kind {
                InterfaceType::CoSimulation => {
                    let instance = import
                        .instantiate_cs(log.instance_name(), false, false)
                        .map_err(|e| failed("fmi2Instantiate", e, &log))?;
                    NativeInstance::Cs(Box::new(Native2 {
                        instance,
                        _import: import,
                        log,
                    }))
                }
                InterfaceType::ModelExchange => {
                    let instance = import
                        .instantiate_me(log.instance_name(), false, false)
                        .map_err(|e| failed("fmi2Instantiate", e, &log))?;
                    NativeInstance::Me(Box::new(Native2 {
                        instance,
                        _import: import,
                        log,
                    }))
                }
            }
        }
        FmiVersion::V3 => {
            // The `fmi` crate's schema (fmi-schema 0.8) refuses valid FMI 3.0 attributes (e.g.
            // `unit` on a Float64 variable); the runtime reads the model description itself,
            // so the crate gets only what instantiation needs.
            drop(xml);
            let xml = minimal_fmi3_description(archive, iface);
            let import = Fmi3Import::new(dir, &xml).map_err(|e| load_error(path, e.to_string()))?;
            match iface.kind {
                InterfaceType::CoSimulation => {
                    let instance = log
                        .scoped(|| {
                            import.instantiate_cs(
                                log.instance_name(),
                                false,
                                false,
                                false,
                                false,
                                &[],
                            )
                        })
                        .map_err(|e| failed("fmi3InstantiateCoSimulation", e, &log))?;
                    NativeInstance::Cs(Box::new(Native3 {
                        instance,
                        _import: import,
                        log,
                        path: path.to_owned(),
                    }))
                }
                InterfaceType::ModelExchange => {
                    let instance = log
                        .scoped(|| import.instantiate_me(log.instance_name(), false, false))
                        .map_err(|e| failed("fmi3InstantiateModelExchange", e, &log))?;
                    NativeInstance::Me(Box::new(Native3 {
                        instance,
                        _import: import,
                        log,
                        path: path.to_owned(),
                    }))
                }
            }
        }
    })
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The FMI 3.0 model description the `fmi` crate needs to instantiate `iface`: name, token and
/// the one interface element.
fn minimal_fmi3_description(archive: &FmuArchive, iface: &RunnableInterface) -> String {
    let md = &archive.description;
    let element = match iface.kind {
        InterfaceType::CoSimulation => "CoSimulation",
        InterfaceType::ModelExchange => "ModelExchange",
    };
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"{}\" \
         modelName=\"{}\" instantiationToken=\"{}\">\n  <{element} modelIdentifier=\"{}\"/>\n  \
         <ModelVariables/>\n  <ModelStructure/>\n</fmiModelDescription>\n",
        xml_escape(&md.fmi_version_text),
        xml_escape(&md.model_name),
        xml_escape(&md.guid),
        xml_escape(&iface.model_identifier),
    )
}

/// A native FMI 2.0 instance (Co-Simulation or Model Exchange).
pub struct Native2<I> {
    // Field order is drop order: the instance is freed before the library's folder is removed.
    instance: I,
    _import: Fmi2Import,
    log: LogCapture,
}

impl<I: Common2> Common for Native2<I> {
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult {
        status2("fmi2SetReal", self.instance.set_real(vrs, values)).map(drop)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> SlaveResult {
        status2("fmi2SetInteger", self.instance.set_integer(vrs, values)).map(drop)
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult {
        let v: Vec<i32> = values.iter().map(|&b| i32::from(b)).collect();
        status2("fmi2SetBoolean", self.instance.set_boolean(vrs, &v)).map(drop)
    }
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> SlaveResult {
        status2("fmi2GetReal", self.instance.get_real(vrs, out)).map(drop)
    }
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> SlaveResult {
        status2("fmi2GetInteger", self.instance.get_integer(vrs, out)).map(drop)
    }
    fn enter_initialization(&mut self, start_time_s: f64) -> SlaveResult {
        status2(
            "fmi2SetupExperiment",
            self.instance.setup_experiment(None, start_time_s, None),
        )?;
        status2(
            "fmi2EnterInitializationMode",
            Common2::enter_initialization_mode(&mut self.instance),
        )
        .map(drop)
    }
    fn exit_initialization(&mut self) -> SlaveResult {
        status2(
            "fmi2ExitInitializationMode",
            Common2::exit_initialization_mode(&mut self.instance),
        )
        .map(drop)
    }
    fn terminate(&mut self) -> SlaveResult {
        status2("fmi2Terminate", Common2::terminate(&mut self.instance)).map(drop)
    }
    fn log_lines(&self) -> Vec<String> {
        self.log.lines()
    }
}

impl FmuSlave for Native2<fmi::fmi2::instance::InstanceCS> {
    fn do_step(&mut self, time_s: f64, step_s: f64) -> SlaveResult {
        status2("fmi2DoStep", self.instance.do_step(time_s, step_s, true)).map(drop)
    }
}

impl MeInstance for Native2<fmi::fmi2::instance::InstanceME> {
    fn set_time(&mut self, time_s: f64) -> SlaveResult {
        status2("fmi2SetTime", self.instance.set_time(time_s)).map(drop)
    }
    fn set_continuous_states(&mut self, x: &[f64]) -> SlaveResult {
        status2(
            "fmi2SetContinuousStates",
            self.instance.set_continuous_states(x),
        )
        .map(drop)
    }
    fn get_continuous_states(&mut self, x: &mut [f64]) -> SlaveResult {
        status2(
            "fmi2GetContinuousStates",
            self.instance.get_continuous_states(x),
        )
        .map(drop)
    }
    fn get_derivatives(&mut self, dx: &mut [f64]) -> SlaveResult {
        status2("fmi2GetDerivatives", self.instance.get_derivatives(dx)).map(drop)
    }
    fn get_event_indicators(&mut self, z: &mut [f64]) -> SlaveResult {
        match status2(
            "fmi2GetEventIndicators",
            self.instance.get_event_indicators(z),
        )? {
            true => Ok(()),
            false => Err(SlaveError::Status {
                call: "fmi2GetEventIndicators",
                status: FmiStatus::Discard,
            }),
        }
    }
    fn enter_event_mode(&mut self) -> SlaveResult {
        status2("fmi2EnterEventMode", self.instance.enter_event_mode()).map(drop)
    }
    fn update_discrete_states(&mut self) -> SlaveResult<EventUpdate> {
        let mut flags = fmi::EventFlags::default();
        status2(
            "fmi2NewDiscreteStates",
            self.instance.new_discrete_states(&mut flags),
        )?;
        Ok(event_update(&flags))
    }
    fn enter_continuous_time_mode(&mut self) -> SlaveResult {
        status2(
            "fmi2EnterContinuousTimeMode",
            self.instance.enter_continuous_time_mode(),
        )
        .map(drop)
    }
    fn completed_integrator_step(&mut self) -> SlaveResult<StepEnd> {
        let mut end = StepEnd::default();
        status2(
            "fmi2CompletedIntegratorStep",
            self.instance.completed_integrator_step(
                true,
                &mut end.enter_event_mode,
                &mut end.terminate_simulation,
            ),
        )?;
        Ok(end)
    }
}

fn event_update(flags: &fmi::EventFlags) -> EventUpdate {
    EventUpdate {
        new_discrete_states_needed: flags.discrete_states_need_update,
        terminate_simulation: flags.terminate_simulation,
        values_of_continuous_states_changed: flags.values_of_continuous_states_changed,
        next_event_time_s: flags.next_event_time,
    }
}

/// A native FMI 3.0 instance (Co-Simulation or Model Exchange). FMI 3.0 loggers carry no
/// instance name, so every call runs inside [`LogCapture::scoped`].
pub struct Native3<Tag> {
    instance: fmi::fmi3::instance::Instance<Tag>,
    _import: Fmi3Import,
    log: LogCapture,
    path: std::path::PathBuf,
}

impl<Tag> Native3<Tag> {
    fn call<T>(
        &mut self,
        call: &'static str,
        f: impl FnOnce(&mut fmi::fmi3::instance::Instance<Tag>) -> Result<T, Fmi3Error>,
    ) -> SlaveResult<T> {
        let instance = &mut self.instance;
        status3(call, self.log.scoped(|| f(instance)))
    }
}

impl<Tag> Common for Native3<Tag>
where
    fmi::fmi3::instance::Instance<Tag>: Common3,
{
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult {
        self.call("fmi3SetFloat64", |i| i.set_float64(vrs, values))
            .map(drop)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> SlaveResult {
        self.call("fmi3SetInt32", |i| i.set_int32(vrs, values))
            .map(drop)
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult {
        self.call("fmi3SetBoolean", |i| i.set_boolean(vrs, values))
            .map(drop)
    }
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> SlaveResult {
        self.call("fmi3GetFloat64", |i| i.get_float64(vrs, out))
            .map(drop)
    }
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> SlaveResult {
        self.call("fmi3GetInt32", |i| i.get_int32(vrs, out))
            .map(drop)
    }
    fn enter_initialization(&mut self, start_time_s: f64) -> SlaveResult {
        self.call("fmi3EnterInitializationMode", |i| {
            Common3::enter_initialization_mode(i, None, start_time_s, None)
        })
        .map(drop)
    }
    fn exit_initialization(&mut self) -> SlaveResult {
        self.call("fmi3ExitInitializationMode", |i| {
            Common3::exit_initialization_mode(i)
        })
        .map(drop)
    }
    fn terminate(&mut self) -> SlaveResult {
        self.call("fmi3Terminate", Common3::terminate).map(drop)
    }
    fn log_lines(&self) -> Vec<String> {
        self.log.lines()
    }
}

/// FMI 3.0 Co-Simulation is instantiated with eventModeUsed = false, so it leaves
/// Initialization Mode straight into Step Mode.
impl FmuSlave for Native3<fmi::CS> {
    fn do_step(&mut self, time_s: f64, step_s: f64) -> SlaveResult {
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        self.call("fmi3DoStep", |i| {
            i.do_step(
                time_s,
                step_s,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        })?;
        if terminate {
            return Err(SlaveError::Other(FmuError::Runtime(
                RuntimeError::TerminateRequested {
                    path: self.path.clone(),
                    call: "fmi3DoStep",
                    time_s: time_s + step_s,
                },
            )));
        }
        Ok(())
    }
}

impl MeInstance for Native3<fmi::ME> {
    fn set_time(&mut self, time_s: f64) -> SlaveResult {
        self.call("fmi3SetTime", |i| i.set_time(time_s)).map(drop)
    }
    fn set_continuous_states(&mut self, x: &[f64]) -> SlaveResult {
        self.call("fmi3SetContinuousStates", |i| i.set_continuous_states(x))
            .map(drop)
    }
    fn get_continuous_states(&mut self, x: &mut [f64]) -> SlaveResult {
        self.call("fmi3GetContinuousStates", |i| i.get_continuous_states(x))
            .map(drop)
    }
    fn get_derivatives(&mut self, dx: &mut [f64]) -> SlaveResult {
        self.call("fmi3GetContinuousStateDerivatives", |i| {
            i.get_continuous_state_derivatives(dx)
        })
        .map(drop)
    }
    fn get_event_indicators(&mut self, z: &mut [f64]) -> SlaveResult {
        match self.call("fmi3GetEventIndicators", |i| i.get_event_indicators(z))? {
            true => Ok(()),
            false => Err(SlaveError::Status {
                call: "fmi3GetEventIndicators",
                status: FmiStatus::Discard,
            }),
        }
    }
    fn enter_event_mode(&mut self) -> SlaveResult {
        self.call("fmi3EnterEventMode", Common3::enter_event_mode)
            .map(drop)
    }
    fn update_discrete_states(&mut self) -> SlaveResult<EventUpdate> {
        let mut flags = fmi::EventFlags::default();
        self.call("fmi3UpdateDiscreteStates", |i| {
            Common3::update_discrete_states(i, &mut flags)
        })?;
        Ok(event_update(&flags))
    }
    fn enter_continuous_time_mode(&mut self) -> SlaveResult {
        self.call("fmi3EnterContinuousTimeMode", |i| {
            i.enter_continuous_time_mode()
        })
        .map(drop)
    }
    fn completed_integrator_step(&mut self) -> SlaveResult<StepEnd> {
        let mut end = StepEnd::default();
        self.call("fmi3CompletedIntegratorStep", |i| {
            i.completed_integrator_step(
                true,
                &mut end.enter_event_mode,
                &mut end.terminate_simulation,
            )
        })?;
        Ok(end)
    }
}
