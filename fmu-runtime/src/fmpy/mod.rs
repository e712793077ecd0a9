//! The `fmpy` backend (cargo feature `fmpy`): FMPy 0.3.32's low-level classes
//! (`fmpy.fmi2.FMU2Slave` / `FMU2Model`, `fmpy.fmi3.FMU3Slave` / `FMU3Model`), embedded through
//! pyo3.
//!
//! The interpreter is the CPython pyo3 was built against (the one the project venv was created
//! from); the venv's site-packages is put on `sys.path` at first use (see [`venv`]), so no
//! activation is needed. The runtime extracts the FMU itself (checked, see [`crate::archive`])
//! and hands FMPy the folder. Values cross as Python floats/ints (IEEE doubles, 32-bit ints), so
//! the FMU sees exactly the doubles the native backend passes.

pub mod venv;

use std::ffi::CString;
use std::sync::OnceLock;

use pyo3::prelude::*;
use pyo3::types::PyModule;

use super::archive::{FmuArchive, InterfaceType, RunnableInterface};
use super::description::FmiVersion;
use super::error::{FmiStatus, FmuError, RuntimeError};
use super::slave::{Common, EventUpdate, FmuSlave, MeInstance, SlaveError, SlaveResult, StepEnd};

/// Faults of the embedded interpreter and of FMPy itself.
#[derive(Debug, thiserror::Error)]
pub enum PythonError {
    /// Initialising the embedded interpreter failed (message complete, remembered per process).
    #[error("{0}")]
    Init(String),

    #[error("fmpy backend: {context}: {message}")]
    Call { context: String, message: String },

    #[error(
        "fmpy backend: no Python virtual environment with FMPy found (searched: {searched}); \
         run scripts/setup, or set {env} to the venv folder",
        env = venv::VENV_ENV
    )]
    VenvNotFound { searched: String },
}

const BRIDGE_SRC: &str = include_str!("bridge.py");

fn py_err(context: &str, e: PyErr) -> FmuError {
    FmuError::Python(PythonError::Call {
        context: context.to_owned(),
        message: e.to_string(),
    })
}

/// Loads the bridge module and sets up `sys.path` once per process; returns FMPy's version.
fn init() -> Result<&'static Py<PyModule>, FmuError> {
    static BRIDGE: OnceLock<Result<(Py<PyModule>, String), String>> = OnceLock::new();
    let r = BRIDGE.get_or_init(|| {
        let venv = venv::find_venv().map_err(|e| e.to_string())?;
        Python::attach(|py| {
            let src = CString::new(BRIDGE_SRC).expect("bridge source has no NUL");
            let module = PyModule::from_code(
                py,
                &src,
                c"fmu_runtime_fmpy_bridge.py",
                c"fmu_runtime_fmpy_bridge",
            )
            .map_err(|e| py_err("loading the bridge module", e).to_string())?;
            let tag: String = module
                .call_method0("python_tag")
                .and_then(|t| t.extract())
                .map_err(|e| py_err("python_tag", e).to_string())?;
            let candidates = venv::fmpy_site_packages(&venv);
            let sp = candidates
                .iter()
                .find(|p| p.parent().and_then(|d| d.file_name()).is_some_and(|n| *n == *tag))
                .ok_or_else(|| {
                    format!(
                        "fmpy backend: venv {} has FMPy in {} but the embedded interpreter is {tag}; \
                         recreate the venv with scripts/setup",
                        venv.display(),
                        candidates
                            .iter()
                            .map(|p| p.display().to_string())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                })?;
            let version: String = module
                .call_method1("setup", (sp.display().to_string(),))
                .and_then(|v| v.extract())
                .map_err(|e| py_err(&format!("importing FMPy from {}", sp.display()), e).to_string())?;
            Ok((module.unbind(), version))
        })
    });
    match r {
        Ok((m, _)) => Ok(m),
        Err(msg) => Err(FmuError::Python(PythonError::Init(msg.clone()))),
    }
}

/// FMPy's version string (initialising the embedded interpreter if needed).
pub fn fmpy_version() -> Result<String, FmuError> {
    init()?;
    Python::attach(|py| {
        py.import("fmpy")
            .and_then(|m| m.getattr("__version__"))
            .and_then(|v| v.extract())
            .map_err(|e| py_err("fmpy.__version__", e))
    })
}

/// `fmpy.validation.validate_fmu(path)`: the problems FMPy finds (empty when valid).
pub fn validate_fmu(path: &std::path::Path) -> Result<Vec<String>, FmuError> {
    let m = init()?;
    Python::attach(|py| {
        m.bind(py)
            .call_method1("validate", (path.display().to_string(),))
            .and_then(|v| v.extract())
            .map_err(|e| py_err("validate_fmu", e))
    })
}

/// `(name, valueReference)` of every variable as `fmpy.read_model_description` reads them.
pub fn variable_refs(path: &std::path::Path) -> Result<Vec<(String, u32)>, FmuError> {
    let m = init()?;
    Python::attach(|py| {
        m.bind(py)
            .call_method1("variable_refs", (path.display().to_string(),))
            .and_then(|v| v.extract())
            .map_err(|e| py_err("read_model_description", e))
    })
}

/// The FMPy method names of the common calls, per FMI version.
struct Names {
    set_real: &'static str,
    set_integer: &'static str,
    get_real: &'static str,
    get_integer: &'static str,
}

const NAMES2: Names = Names {
    set_real: "setReal",
    set_integer: "setInteger",
    get_real: "getReal",
    get_integer: "getInteger",
};

const NAMES3: Names = Names {
    set_real: "setFloat64",
    set_integer: "setInt32",
    get_real: "getFloat64",
    get_integer: "getInt32",
};

/// An FMPy instance driven from Rust: Co-Simulation ([`FmuSlave`]) or Model Exchange
/// ([`MeInstance`]), FMI 2.0 or 3.0.
pub struct FmpySlave {
    slave: Py<PyAny>,
    fmu: Py<PyAny>,
    version: FmiVersion,
    path: std::path::PathBuf,
    calls: &'static CallNames,
    _dir: tempfile::TempDir,
}

/// The FMI function names in error messages, per FMI version.
struct CallNames {
    set_real: &'static str,
    set_integer: &'static str,
    set_boolean: &'static str,
    get_real: &'static str,
    get_integer: &'static str,
    exit_initialization: &'static str,
    terminate: &'static str,
    set_time: &'static str,
    set_states: &'static str,
    get_states: &'static str,
    get_derivatives: &'static str,
    get_event_indicators: &'static str,
    enter_event_mode: &'static str,
    update_discrete_states: &'static str,
    enter_continuous_time_mode: &'static str,
    completed_integrator_step: &'static str,
}

const CALLS2: CallNames = CallNames {
    set_real: "fmi2SetReal",
    set_integer: "fmi2SetInteger",
    set_boolean: "fmi2SetBoolean",
    get_real: "fmi2GetReal",
    get_integer: "fmi2GetInteger",
    exit_initialization: "fmi2ExitInitializationMode",
    terminate: "fmi2Terminate",
    set_time: "fmi2SetTime",
    set_states: "fmi2SetContinuousStates",
    get_states: "fmi2GetContinuousStates",
    get_derivatives: "fmi2GetDerivatives",
    get_event_indicators: "fmi2GetEventIndicators",
    enter_event_mode: "fmi2EnterEventMode",
    update_discrete_states: "fmi2NewDiscreteStates",
    enter_continuous_time_mode: "fmi2EnterContinuousTimeMode",
    completed_integrator_step: "fmi2CompletedIntegratorStep",
};

const CALLS3: CallNames = CallNames {
    set_real: "fmi3SetFloat64",
    set_integer: "fmi3SetInt32",
    set_boolean: "fmi3SetBoolean",
    get_real: "fmi3GetFloat64",
    get_integer: "fmi3GetInt32",
    exit_initialization: "fmi3ExitInitializationMode",
    terminate: "fmi3Terminate",
    set_time: "fmi3SetTime",
    set_states: "fmi3SetContinuousStates",
    get_states: "fmi3GetContinuousStates",
    get_derivatives: "fmi3GetContinuousStateDerivatives",
    get_event_indicators: "fmi3GetEventIndicators",
    enter_event_mode: "fmi3EnterEventMode",
    update_discrete_states: "fmi3UpdateDiscreteStates",
    enter_continuous_time_mode: "fmi3EnterContinuousTimeMode",
    completed_integrator_step: "fmi3CompletedIntegratorStep",
};

impl std::fmt::Debug for FmpySlave {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmpySlave").finish_non_exhaustive()
    }
}

fn slave_err(py: Python<'_>, call: &'static str, e: PyErr) -> SlaveError {
    // fmpy.fmi1.FMICallException carries the FMI status of the failed call.
    let value = e.value(py);
    if let Ok(status) = value.getattr("status").and_then(|s| s.extract::<i32>())
        && value.hasattr("function").unwrap_or(false)
    {
        return SlaveError::Status {
            call,
            status: FmiStatus::from_code(status),
        };
    }
    SlaveError::Other(py_err(call, e))
}

impl FmpySlave {
    /// Extracts the checked `archive` and instantiates interface `iface` with FMPy.
    pub fn instantiate(archive: &FmuArchive, iface: &RunnableInterface) -> Result<Self, FmuError> {
        let bridge = init()?;
        let dir = archive.extract()?;
        crate::native_symbols::check_binary(archive, iface, dir.path())?;
        static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let name = format!(
            "fmu-runtime-fmpy-{}",
            COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
        );
        let version: u8 = match iface.fmi_version {
            FmiVersion::V2 => 2,
            FmiVersion::V3 => 3,
        };
        Python::attach(|py| {
            let slave = bridge
                .bind(py)
                .getattr("Slave")
                .and_then(|cls| {
                    cls.call1((
                        dir.path().display().to_string(),
                        archive.description.guid.clone(),
                        iface.model_identifier.clone(),
                        name,
                        version,
                        iface.kind == InterfaceType::ModelExchange,
                    ))
                })
                .map_err(|e| {
                    FmuError::Runtime(RuntimeError::Load {
                        path: archive.path.clone(),
                        message: format!("FMPy could not instantiate the FMU: {e}"),
                    })
                })?;
            let fmu = slave
                .getattr("fmu")
                .map_err(|e| py_err("FMPy instance", e))?;
            Ok(Self {
                fmu: fmu.unbind(),
                slave: slave.unbind(),
                version: iface.fmi_version,
                path: archive.path.clone(),
                calls: match iface.fmi_version {
                    FmiVersion::V2 => &CALLS2,
                    FmiVersion::V3 => &CALLS3,
                },
                _dir: dir,
            })
        })
    }

    fn names(&self) -> &'static Names {
        match self.version {
            FmiVersion::V2 => &NAMES2,
            FmiVersion::V3 => &NAMES3,
        }
    }

    /// Calls `f` on the FMPy instance (`fmu`).
    fn call<R>(
        &self,
        call: &'static str,
        f: impl FnOnce(&Bound<'_, PyAny>) -> PyResult<R>,
    ) -> SlaveResult<R> {
        Python::attach(|py| f(self.fmu.bind(py)).map_err(|e| slave_err(py, call, e)))
    }

    /// Calls `f` on the bridge object (`Slave`).
    fn bridge<R>(
        &self,
        call: &'static str,
        f: impl FnOnce(&Bound<'_, PyAny>) -> PyResult<R>,
    ) -> SlaveResult<R> {
        Python::attach(|py| f(self.slave.bind(py)).map_err(|e| slave_err(py, call, e)))
    }
}

fn copy_checked(call: &'static str, v: &[f64], out: &mut [f64]) -> SlaveResult {
    if v.len() != out.len() {
        return Err(SlaveError::Other(py_err(
            call,
            PyErr::new::<pyo3::exceptions::PyValueError, _>(format!(
                "returned {} values, expected {}",
                v.len(),
                out.len()
            )),
        )));
    }
    out.copy_from_slice(v);
    Ok(())
}

impl Common for FmpySlave {
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult {
        let name = self.names().set_real;
        self.call(self.calls.set_real, |f| {
            f.call_method1(name, (vrs, values)).map(drop)
        })
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> SlaveResult {
        let name = self.names().set_integer;
        self.call(self.calls.set_integer, |f| {
            f.call_method1(name, (vrs, values)).map(drop)
        })
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult {
        self.call(self.calls.set_boolean, |f| {
            f.call_method1("setBoolean", (vrs, values)).map(drop)
        })
    }
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> SlaveResult {
        let name = self.names().get_real;
        let v: Vec<f64> = self.call(self.calls.get_real, |f| {
            f.call_method1(name, (vrs,))?.extract()
        })?;
        copy_checked(self.calls.get_real, &v, out)
    }
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> SlaveResult {
        let name = self.names().get_integer;
        let v: Vec<i32> = self.call(self.calls.get_integer, |f| {
            f.call_method1(name, (vrs,))?.extract()
        })?;
        out.copy_from_slice(&v);
        Ok(())
    }
    fn enter_initialization(&mut self, start_time_s: f64) -> SlaveResult {
        match self.version {
            FmiVersion::V2 => {
                self.call("fmi2SetupExperiment", |f| {
                    f.call_method1("setupExperiment", (None::<f64>, start_time_s, None::<f64>))
                        .map(drop)
                })?;
                self.call("fmi2EnterInitializationMode", |f| {
                    f.call_method0("enterInitializationMode").map(drop)
                })
            }
            FmiVersion::V3 => self.call("fmi3EnterInitializationMode", |f| {
                f.call_method1(
                    "enterInitializationMode",
                    (None::<f64>, start_time_s, None::<f64>),
                )
                .map(drop)
            }),
        }
    }
    fn exit_initialization(&mut self) -> SlaveResult {
        self.call(self.calls.exit_initialization, |f| {
            f.call_method0("exitInitializationMode").map(drop)
        })
    }
    fn terminate(&mut self) -> SlaveResult {
        self.call(self.calls.terminate, |f| {
            f.call_method0("terminate").map(drop)
        })
    }
    fn log_lines(&self) -> Vec<String> {
        Python::attach(|py| {
            self.slave
                .bind(py)
                .getattr("lines")
                .and_then(|l| l.extract())
                .unwrap_or_else(|e| vec![format!("(FMU log unavailable: {e})")])
        })
    }
}

impl FmuSlave for FmpySlave {
    fn do_step(&mut self, time_s: f64, step_s: f64) -> SlaveResult {
        match self.version {
            FmiVersion::V2 => self.call("fmi2DoStep", |f| {
                f.call_method1("doStep", (time_s, step_s)).map(drop)
            }),
            FmiVersion::V3 => {
                let terminate: bool = self.bridge("fmi3DoStep", |b| {
                    b.call_method1("do_step3", (time_s, step_s))?.extract()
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
    }
}

impl MeInstance for FmpySlave {
    fn set_time(&mut self, time_s: f64) -> SlaveResult {
        self.call(self.calls.set_time, |f| {
            f.call_method1("setTime", (time_s,)).map(drop)
        })
    }
    fn set_continuous_states(&mut self, x: &[f64]) -> SlaveResult {
        self.bridge(self.calls.set_states, |b| {
            b.call_method1("set_states", (x,)).map(drop)
        })
    }
    fn get_continuous_states(&mut self, x: &mut [f64]) -> SlaveResult {
        let call = self.calls.get_states;
        let v: Vec<f64> = self.bridge(call, |b| {
            b.call_method1("get_states", (x.len(),))?.extract()
        })?;
        copy_checked(call, &v, x)
    }
    fn get_derivatives(&mut self, dx: &mut [f64]) -> SlaveResult {
        let call = self.calls.get_derivatives;
        let v: Vec<f64> = self.bridge(call, |b| {
            b.call_method1("get_derivatives", (dx.len(),))?.extract()
        })?;
        copy_checked(call, &v, dx)
    }
    fn get_event_indicators(&mut self, z: &mut [f64]) -> SlaveResult {
        let call = self.calls.get_event_indicators;
        let v: Vec<f64> = self.bridge(call, |b| {
            b.call_method1("get_event_indicators", (z.len(),))?
                .extract()
        })?;
        copy_checked(call, &v, z)
    }
    fn enter_event_mode(&mut self) -> SlaveResult {
        self.call(self.calls.enter_event_mode, |f| {
            f.call_method0("enterEventMode").map(drop)
        })
    }
    fn update_discrete_states(&mut self) -> SlaveResult<EventUpdate> {
        let (need, terminate, changed, next): (bool, bool, bool, Option<f64>) = self
            .bridge(self.calls.update_discrete_states, |b| {
                b.call_method0("update_discrete_states")?.extract()
            })?;
        Ok(EventUpdate {
            new_discrete_states_needed: need,
            terminate_simulation: terminate,
            values_of_continuous_states_changed: changed,
            next_event_time_s: next,
        })
    }
    fn enter_continuous_time_mode(&mut self) -> SlaveResult {
        self.call(self.calls.enter_continuous_time_mode, |f| {
            f.call_method0("enterContinuousTimeMode").map(drop)
        })
    }
    fn completed_integrator_step(&mut self) -> SlaveResult<StepEnd> {
        let (enter, terminate): (bool, bool) = self
            .bridge(self.calls.completed_integrator_step, |b| {
                b.call_method0("completed_integrator_step")?.extract()
            })?;
        Ok(StepEnd {
            enter_event_mode: enter,
            terminate_simulation: terminate,
        })
    }
}

impl Drop for FmpySlave {
    fn drop(&mut self) {
        // FreeInstance + unload the library before the extraction folder is removed.
        Python::attach(|py| {
            let _ = self.slave.bind(py).call_method0("free");
        });
    }
}
