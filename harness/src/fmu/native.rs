//! The `native` backend: the FMU's shared library loaded in-process through the `fmi` crate.

use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::{Fmi2Error, import::Fmi2Import};
use fmi::traits::FmiImport;

use super::archive::FmuArchive;
use super::error::{FmiStatus, FmuError};
use super::native_log::LogCapture;
use super::slave::{FmuSlave, SlaveError, SlaveResult};

/// A native FMI 2.0 Co-Simulation instance.
pub struct NativeSlave {
    // Field order is drop order: the instance is freed before the library's folder is removed.
    instance: InstanceCS,
    _import: Fmi2Import,
    log: LogCapture,
}

impl std::fmt::Debug for NativeSlave {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NativeSlave")
            .field("instance", &self.log.instance_name())
            .finish()
    }
}

fn status(call: &'static str, r: Result<fmi::fmi2::Fmi2Res, Fmi2Error>) -> SlaveResult {
    r.map(|_| ()).map_err(|e| SlaveError::Status {
        call,
        status: match e {
            Fmi2Error::Discard => FmiStatus::Discard,
            Fmi2Error::Error => FmiStatus::Error,
            Fmi2Error::Fatal => FmiStatus::Fatal,
            Fmi2Error::TypesPlatformMismatch(_) => FmiStatus::Error,
        },
    })
}

impl NativeSlave {
    /// Extracts the checked `archive` (own safe extraction) and instantiates its
    /// Co-Simulation interface.
    pub fn instantiate(archive: &FmuArchive) -> Result<Self, FmuError> {
        archive.require_cosimulation_binary()?;
        let dir = archive.extract()?;
        let xml = std::fs::read_to_string(dir.path().join(super::archive::MODEL_DESCRIPTION))
            .map_err(|source| FmuError::Io {
                path: archive.path.clone(),
                source,
            })?;
        let load = |message: String| FmuError::Load {
            path: archive.path.clone(),
            message,
        };
        let import = Fmi2Import::new(dir, &xml).map_err(|e| load(e.to_string()))?;
        let log = LogCapture::register("multicruise-native");
        let instance = import
            .instantiate_cs(log.instance_name(), false, false)
            .map_err(|e| {
                let lines = log.lines();
                load(format!(
                    "fmi2Instantiate failed ({e}); {}",
                    super::error::format_log(&lines)
                ))
            })?;
        Ok(Self {
            instance,
            _import: import,
            log,
        })
    }
}

impl FmuSlave for NativeSlave {
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult {
        status("fmi2SetReal", self.instance.set_real(vrs, values))
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> SlaveResult {
        status("fmi2SetInteger", self.instance.set_integer(vrs, values))
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult {
        let v: Vec<i32> = values.iter().map(|&b| i32::from(b)).collect();
        status("fmi2SetBoolean", self.instance.set_boolean(vrs, &v))
    }
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> SlaveResult {
        status("fmi2GetReal", self.instance.get_real(vrs, out))
    }
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> SlaveResult {
        status("fmi2GetInteger", self.instance.get_integer(vrs, out))
    }
    fn enter_initialization(&mut self, start_time_s: f64) -> SlaveResult {
        status(
            "fmi2SetupExperiment",
            self.instance.setup_experiment(None, start_time_s, None),
        )?;
        status(
            "fmi2EnterInitializationMode",
            Common::enter_initialization_mode(&mut self.instance),
        )
    }
    fn exit_initialization(&mut self) -> SlaveResult {
        status(
            "fmi2ExitInitializationMode",
            Common::exit_initialization_mode(&mut self.instance),
        )
    }
    fn do_step(&mut self, time_s: f64, step_s: f64) -> SlaveResult {
        status("fmi2DoStep", self.instance.do_step(time_s, step_s, true))
    }
    fn terminate(&mut self) -> SlaveResult {
        status("fmi2Terminate", Common::terminate(&mut self.instance))
    }
    fn log_lines(&self) -> Vec<String> {
        self.log.lines()
    }
}
