//! The `fmpy` backend: FMPy 0.3.32's low-level `fmpy.fmi2.FMU2Slave`, embedded through pyo3.
//!
//! The interpreter is the CPython pyo3 was built against (the one the project venv was created
//! from); the venv's site-packages is put on `sys.path` at first use (see [`super::venv`]), so no
//! activation is needed. The harness extracts the FMU itself (checked, see [`super::archive`])
//! and hands FMPy the folder. Values cross as Python floats/ints (IEEE doubles, 32-bit ints), so
//! the FMU sees exactly the doubles the native backend passes.

use std::ffi::CString;
use std::sync::OnceLock;

use pyo3::prelude::*;
use pyo3::types::PyModule;

use super::archive::FmuArchive;
use super::error::{FmiStatus, FmuError};
use super::slave::{FmuSlave, SlaveError, SlaveResult};
use super::venv;

const BRIDGE_SRC: &str = include_str!("fmpy_bridge.py");

fn py_err(context: &str, e: PyErr) -> FmuError {
    FmuError::Python {
        context: context.to_owned(),
        message: e.to_string(),
    }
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
                c"multicruise_fmpy_bridge.py",
                c"multicruise_fmpy_bridge",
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
        Err(msg) => Err(FmuError::PythonInit(msg.clone())),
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

/// An FMU2Slave instance driven from Rust.
pub struct FmpySlave {
    slave: Py<PyAny>,
    fmu: Py<PyAny>,
    _dir: tempfile::TempDir,
}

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
    /// Extracts the checked `archive` and instantiates it with FMPy.
    pub fn instantiate(archive: &FmuArchive) -> Result<Self, FmuError> {
        let model_identifier = archive.require_cosimulation_binary()?;
        let bridge = init()?;
        let dir = archive.extract()?;
        static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let name = format!(
            "multicruise-fmpy-{}",
            COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
        );
        Python::attach(|py| {
            let slave = bridge
                .bind(py)
                .getattr("Slave")
                .and_then(|cls| {
                    cls.call1((
                        dir.path().display().to_string(),
                        archive.description.guid.clone(),
                        model_identifier,
                        name,
                    ))
                })
                .map_err(|e| FmuError::Load {
                    path: archive.path.clone(),
                    message: format!("FMPy could not instantiate the FMU: {e}"),
                })?;
            let fmu = slave.getattr("fmu").map_err(|e| py_err("FMU2Slave", e))?;
            Ok(Self {
                fmu: fmu.unbind(),
                slave: slave.unbind(),
                _dir: dir,
            })
        })
    }

    fn call<R>(
        &self,
        call: &'static str,
        f: impl FnOnce(&Bound<'_, PyAny>) -> PyResult<R>,
    ) -> SlaveResult<R> {
        Python::attach(|py| f(self.fmu.bind(py)).map_err(|e| slave_err(py, call, e)))
    }
}

impl FmuSlave for FmpySlave {
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult {
        self.call("fmi2SetReal", |f| {
            f.call_method1("setReal", (vrs, values)).map(drop)
        })
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> SlaveResult {
        self.call("fmi2SetInteger", |f| {
            f.call_method1("setInteger", (vrs, values)).map(drop)
        })
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult {
        self.call("fmi2SetBoolean", |f| {
            f.call_method1("setBoolean", (vrs, values)).map(drop)
        })
    }
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> SlaveResult {
        let v: Vec<f64> = self.call("fmi2GetReal", |f| {
            f.call_method1("getReal", (vrs,))?.extract()
        })?;
        out.copy_from_slice(&v);
        Ok(())
    }
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> SlaveResult {
        let v: Vec<i32> = self.call("fmi2GetInteger", |f| {
            f.call_method1("getInteger", (vrs,))?.extract()
        })?;
        out.copy_from_slice(&v);
        Ok(())
    }
    fn enter_initialization(&mut self, start_time_s: f64) -> SlaveResult {
        self.call("fmi2SetupExperiment", |f| {
            f.call_method1("setupExperiment", (None::<f64>, start_time_s, None::<f64>))
                .map(drop)
        })?;
        self.call("fmi2EnterInitializationMode", |f| {
            f.call_method0("enterInitializationMode").map(drop)
        })
    }
    fn exit_initialization(&mut self) -> SlaveResult {
        self.call("fmi2ExitInitializationMode", |f| {
            f.call_method0("exitInitializationMode").map(drop)
        })
    }
    fn do_step(&mut self, time_s: f64, step_s: f64) -> SlaveResult {
        self.call("fmi2DoStep", |f| {
            f.call_method1("doStep", (time_s, step_s)).map(drop)
        })
    }
    fn terminate(&mut self) -> SlaveResult {
        self.call("fmi2Terminate", |f| f.call_method0("terminate").map(drop))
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

impl Drop for FmpySlave {
    fn drop(&mut self) {
        // fmi2FreeInstance + unload the library before the extraction folder is removed.
        Python::attach(|py| {
            let _ = self.slave.bind(py).call_method0("free");
        });
    }
}
