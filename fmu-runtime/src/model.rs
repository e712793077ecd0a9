//! The stepped vehicle model a master drives: SI inputs and outputs by signal, whatever the
//! backend, FMI version and interface, and however the FMU names and scales its variables.

use std::path::PathBuf;

use super::archive::{FmuArchive, InterfaceType, RunnableInterface};
use super::description::VarType;
use super::error::{FmuError, RuntimeError};
use super::integrator::{IntegratorParams, MeSlave};
use super::mapping::{ParamValue, ResolvedMapping, ResolvedSignal};
use super::signal::{Direction, Signal};
use super::slave::{FmuSlave, MeInstance, SlaveError};

/// Which runtime loads the FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// In-process through the `fmi` crate (default).
    #[default]
    Native,
    /// FMPy 0.3.32 embedded through pyo3 (the reference implementation; cargo feature `fmpy`).
    Fmpy,
}

impl Backend {
    /// Every backend, in the order of `--help` lists.
    pub const ALL: [Backend; 2] = [Backend::Native, Backend::Fmpy];

    pub fn as_str(self) -> &'static str {
        match self {
            Backend::Native => "native",
            Backend::Fmpy => "fmpy",
        }
    }

    /// One line on what the backend is, for `--help`.
    pub fn help(self) -> &'static str {
        match self {
            Backend::Native => "in-process through the `fmi` crate (default)",
            Backend::Fmpy => "FMPy 0.3.32 embedded through pyo3 (the reference implementation)",
        }
    }
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// An unknown backend name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown backend {0:?} (allowed: native, fmpy)")]
pub struct UnknownBackend(pub String);

impl std::str::FromStr for Backend {
    type Err = UnknownBackend;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Backend::ALL
            .into_iter()
            .find(|b| b.as_str() == s)
            .ok_or_else(|| UnknownBackend(s.to_owned()))
    }
}

/// Runtime options beyond the start conditions.
#[derive(Debug, Clone, Copy, Default)]
pub struct RuntimeOptions {
    /// The interface to run; `None`: Co-Simulation when offered, else Model Exchange.
    pub interface: Option<InterfaceType>,
    /// The Model Exchange integrator's settings.
    pub integrator: IntegratorParams,
}

/// Identification of a loaded FMU, as recorded in results.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FmuIdentity {
    pub path: PathBuf,
    pub guid: String,
    pub model_name: String,
    pub backend: Backend,
}

/// A stepped vehicle model (Co-Simulation semantics; a Model Exchange FMU is integrated by the
/// runtime, see [`crate::integrator`]).
///
/// Inputs set with [`set_input`](Self::set_input) are held until changed; outputs read with
/// [`output`](Self::output) are those after the last [`do_step`](Self::do_step) (or after
/// initialisation), all in harness SI units (see [`Signal::si_unit`]).
pub trait VehicleModel {
    /// Sets an input signal (SI), applied at the next `do_step`.
    fn set_input(&mut self, signal: Signal, si_value: f64) -> Result<(), FmuError>;
    /// Advances from `time_s` by `step_s` (seconds).
    fn do_step(&mut self, time_s: f64, step_s: f64) -> Result<(), FmuError>;
    /// The latest value of an output signal (SI).
    fn output(&self, signal: Signal) -> Result<f64, FmuError>;
    /// Whether the mapping binds `signal`.
    fn has(&self, signal: Signal) -> bool;
    /// Ends the simulation (`Terminate`); the instance is freed on drop.
    fn terminate(&mut self) -> Result<(), FmuError>;
    /// Path, GUID, model name, backend.
    fn identity(&self) -> &FmuIdentity;
    /// The mapping in use.
    fn mapping(&self) -> &ResolvedMapping;
}

/// Start conditions of a model instance.
#[derive(Debug, Clone, Default)]
pub struct ModelStart {
    /// Simulation start time, s.
    pub start_time_s: f64,
    /// Parameter signals to set (SI), e.g. [`Signal::InitialSpeed`]; ignored when unmapped.
    pub parameter_signals: Vec<(Signal, f64)>,
}

/// An FMU behind a backend, bound by a mapping.
pub struct FmuModel {
    slave: Box<dyn FmuSlave>,
    identity: FmuIdentity,
    interface: RunnableInterface,
    mapping: ResolvedMapping,
    input_vrs: Vec<u32>,
    input_signals: Vec<Signal>,
    /// FMU-side input values, aligned with `input_vrs`.
    input_values: Vec<f64>,
    real_out: Vec<ResolvedSignal>,
    real_out_vrs: Vec<u32>,
    real_buf: Vec<f64>,
    int_out: Vec<ResolvedSignal>,
    int_out_vrs: Vec<u32>,
    int_buf: Vec<i32>,
    /// SI outputs by `Signal as usize`.
    outputs: [Option<f64>; Signal::ALL.len()],
}

impl std::fmt::Debug for FmuModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuModel")
            .field("identity", &self.identity)
            .finish_non_exhaustive()
    }
}

impl FmuModel {
    /// Instantiates the FMU of `archive` with `backend`, sets the mapping's parameters and
    /// `start.parameter_signals`, initialises it and reads the initial outputs.
    pub fn instantiate(
        archive: &FmuArchive,
        mapping: ResolvedMapping,
        backend: Backend,
        start: &ModelStart,
    ) -> Result<Self, FmuError> {
        Self::instantiate_with(archive, mapping, backend, start, &RuntimeOptions::default())
    }

    /// As [`instantiate`](Self::instantiate), with explicit [`RuntimeOptions`].
    pub fn instantiate_with(
        archive: &FmuArchive,
        mapping: ResolvedMapping,
        backend: Backend,
        start: &ModelStart,
        options: &RuntimeOptions,
    ) -> Result<Self, FmuError> {
        let interface = archive.interface_of(options.interface)?;
        let slave = instantiate_slave(archive, &interface, backend, options)?;
        let identity = FmuIdentity {
            path: archive.path.clone(),
            guid: archive.description.guid.clone(),
            model_name: archive.description.model_name.clone(),
            backend,
        };
        let inputs: Vec<&ResolvedSignal> = mapping.of_direction(Direction::Input).collect();
        let (int_out, real_out): (Vec<ResolvedSignal>, Vec<ResolvedSignal>) = mapping
            .of_direction(Direction::Output)
            .cloned()
            .partition(|s| s.var_type != VarType::Real);
        let mut model = Self {
            slave,
            identity,
            interface,
            input_vrs: inputs.iter().map(|s| s.value_reference).collect(),
            input_signals: inputs.iter().map(|s| s.signal).collect(),
            input_values: inputs.iter().map(|s| s.from_si(0.0)).collect(),
            real_out_vrs: real_out.iter().map(|s| s.value_reference).collect(),
            real_buf: vec![0.0; real_out.len()],
            int_out_vrs: int_out.iter().map(|s| s.value_reference).collect(),
            int_buf: vec![0; int_out.len()],
            real_out,
            int_out,
            outputs: [None; Signal::ALL.len()],
            mapping,
        };
        let t0 = start.start_time_s;
        // Parameters: mapping start values, then parameter signals (they win).
        for p in model.mapping.parameters.clone() {
            let vr = [p.value_reference];
            let r = match p.value {
                ParamValue::Real(v) => model.slave.set_real(&vr, &[v]),
                ParamValue::Integer(v) => model.slave.set_integer(&vr, &[v]),
                ParamValue::Boolean(v) => model.slave.set_boolean(&vr, &[v]),
            };
            r.map_err(|e| model.fail(e, t0))?;
        }
        for &(signal, si) in &start.parameter_signals {
            if signal.direction() != Direction::Parameter {
                continue;
            }
            if let Some(s) = model.mapping.get(signal).cloned() {
                model
                    .slave
                    .set_real(&[s.value_reference], &[s.from_si(si)])
                    .map_err(|e| model.fail(e, t0))?;
            }
        }
        model
            .slave
            .enter_initialization(t0)
            .map_err(|e| model.fail(e, t0))?;
        model.push_inputs(t0)?;
        model
            .slave
            .exit_initialization()
            .map_err(|e| model.fail(e, t0))?;
        model.pull_outputs(t0)?;
        Ok(model)
    }

    /// Reads Real (FMI 3.0: Float64) variables by value reference, in FMU units, bypassing the
    /// mapping (for checks that need no mapping, e.g. a smoke run over every output).
    pub fn read_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), FmuError> {
        let r = self.slave.get_real(vrs, out);
        r.map_err(|e| self.fail(e, f64::NAN))
    }

    /// The FMI version, interface and model identifier being run.
    pub fn interface(&self) -> &RunnableInterface {
        &self.interface
    }

    fn fail(&self, e: SlaveError, time_s: f64) -> FmuError {
        match e {
            SlaveError::Status { call, status } => FmuError::Runtime(RuntimeError::CallFailed {
                path: self.identity.path.clone(),
                call: call.to_owned(),
                time_s,
                status,
                log: self.slave.log_lines(),
            }),
            SlaveError::Other(e) => e,
        }
    }

    fn push_inputs(&mut self, time_s: f64) -> Result<(), FmuError> {
        if self.input_vrs.is_empty() {
            return Ok(());
        }
        let r = self.slave.set_real(&self.input_vrs, &self.input_values);
        r.map_err(|e| self.fail(e, time_s))
    }

    fn pull_outputs(&mut self, time_s: f64) -> Result<(), FmuError> {
        if !self.real_out_vrs.is_empty() {
            let r = self.slave.get_real(&self.real_out_vrs, &mut self.real_buf);
            r.map_err(|e| self.fail(e, time_s))?;
        }
        if !self.int_out_vrs.is_empty() {
            let r = self.slave.get_integer(&self.int_out_vrs, &mut self.int_buf);
            r.map_err(|e| self.fail(e, time_s))?;
        }
        let reals = self.real_out.iter().zip(self.real_buf.iter().copied());
        let ints = self
            .int_out
            .iter()
            .zip(self.int_buf.iter().map(|&i| f64::from(i)));
        for (s, raw) in reals.chain(ints) {
            let si = s.to_si(raw);
            if !si.is_finite() {
                return Err(FmuError::Runtime(RuntimeError::NonFinite {
                    path: self.identity.path.clone(),
                    signal: s.signal.name().to_owned(),
                    variable: s.variable.clone(),
                    value: raw,
                    time_s,
                }));
            }
            self.outputs[s.signal as usize] = Some(si);
        }
        Ok(())
    }
}

impl VehicleModel for FmuModel {
    fn set_input(&mut self, signal: Signal, si_value: f64) -> Result<(), FmuError> {
        let Some(i) = self.input_signals.iter().position(|&s| s == signal) else {
            return Err(FmuError::Runtime(RuntimeError::Unmapped {
                path: self.identity.path.clone(),
                signal: signal.name().to_owned(),
            }));
        };
        let s = self
            .mapping
            .get(signal)
            .expect("input signals come from the mapping");
        self.input_values[i] = s.from_si(si_value);
        Ok(())
    }

    fn do_step(&mut self, time_s: f64, step_s: f64) -> Result<(), FmuError> {
        self.push_inputs(time_s)?;
        let r = self.slave.do_step(time_s, step_s);
        r.map_err(|e| self.fail(e, time_s))?;
        self.pull_outputs(time_s + step_s)
    }

    fn output(&self, signal: Signal) -> Result<f64, FmuError> {
        self.outputs[signal as usize].ok_or_else(|| {
            FmuError::Runtime(RuntimeError::Unmapped {
                path: self.identity.path.clone(),
                signal: signal.name().to_owned(),
            })
        })
    }

    fn has(&self, signal: Signal) -> bool {
        self.mapping.get(signal).is_some()
    }

    fn terminate(&mut self) -> Result<(), FmuError> {
        let r = self.slave.terminate();
        r.map_err(|e| self.fail(e, f64::NAN))
    }

    fn identity(&self) -> &FmuIdentity {
        &self.identity
    }

    fn mapping(&self) -> &ResolvedMapping {
        &self.mapping
    }
}

/// The backend's instance for `iface`, a Model Exchange one wrapped in the runtime's integrator.
fn instantiate_slave(
    archive: &FmuArchive,
    iface: &RunnableInterface,
    backend: Backend,
    options: &RuntimeOptions,
) -> Result<Box<dyn FmuSlave>, FmuError> {
    let me = |inner: Box<dyn MeInstance>| -> Box<dyn FmuSlave> {
        let md = &archive.description;
        let needs_cis = md
            .model_exchange
            .as_ref()
            .is_some_and(|i| i.needs_completed_integrator_step);
        Box::new(MeSlave::new(
            inner,
            &archive.path,
            md.model_structure.continuous_states,
            md.model_structure.event_indicators,
            needs_cis,
            options.integrator,
        ))
    };
    match backend {
        Backend::Native => Ok(match super::native::instantiate(archive, iface)? {
            super::native::NativeInstance::Cs(s) => s,
            super::native::NativeInstance::Me(m) => me(m),
        }),
        #[cfg(feature = "fmpy")]
        Backend::Fmpy => {
            let s = super::fmpy::FmpySlave::instantiate(archive, iface)?;
            Ok(match iface.kind {
                InterfaceType::CoSimulation => Box::new(s),
                InterfaceType::ModelExchange => me(Box::new(s)),
            })
        }
        #[cfg(not(feature = "fmpy"))]
        Backend::Fmpy => Err(FmuError::BackendUnavailable),
    }
}
