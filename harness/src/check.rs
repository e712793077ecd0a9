//! `multicruise fmu check`: validates an FMU (and, when given, its mapping), one line per check,
//! each with a severity:
//! - `ok`: passed;
//! - `WARN`: the FMU runs, but is not strictly conformant (e.g. FMPy's `validate_fmu` problems
//!   such as a missing `ModelStructure/InitialUnknowns`, which pythonfmu FMUs lack);
//! - `FAIL`: an error: the FMU cannot be run (archive, interface, binary, mapping, smoke run,
//!   backends disagreeing);
//! - `skip`: not checked, with the reason.
//!
//! The exit code follows errors only. The smoke run (load, initialise, 2 s of 10 ms steps on
//! both backends, every Real output read back) needs no mapping; a mapping is checked only when
//! one is given (`--fmu-map`, or the bundled FMU with its built-in mapping).

use std::path::Path;

use crate::errors::error_chain;
use crate::fmu::description::{Causality, VarType};
use crate::fmu::{
    self, Backend, FmuArchive, InterfaceKind, Mapping, ModelStart, Signal, VehicleModel,
};

/// Smoke run length, s, at the 10 ms communication step.
pub const SMOKE_TIME_S: f64 = 2.0;
const SMOKE_STEP_S: f64 = 0.01;

/// The result of `fmu check`.
#[derive(Debug, Clone, Default)]
pub struct CheckReport {
    /// `ok   name: detail`, `WARN name: detail`, `FAIL name: detail` or `skip name: reason`.
    pub lines: Vec<String>,
    /// Errors (the FMU cannot be run): the exit code follows these only.
    pub failed: usize,
    /// Warnings (runs, but not strictly conformant).
    pub warnings: usize,
}

impl CheckReport {
    fn ok(&mut self, name: &str, detail: impl std::fmt::Display) {
        self.lines.push(format!("ok   {name}: {detail}"));
    }
    fn warn(&mut self, name: &str, detail: impl std::fmt::Display) {
        self.warnings += 1;
        self.lines.push(format!("WARN {name}: {detail}"));
    }
    fn fail(&mut self, name: &str, detail: impl std::fmt::Display) {
        self.failed += 1;
        self.lines.push(format!("FAIL {name}: {detail}"));
    }
    fn skip(&mut self, name: &str, why: &str) {
        self.lines.push(format!("skip {name}: {why}"));
    }
}

/// Every mapped output (SI) at every step of a short run with a gentle constant demand.
fn smoke_mapped(
    archive: &FmuArchive,
    mapping: &fmu::ResolvedMapping,
    backend: Backend,
) -> Result<Vec<f64>, SmokeError> {
    let mut m =
        fmu::FmuModel::instantiate(archive, mapping.clone(), backend, &ModelStart::default())?;
    let outputs: Vec<Signal> = mapping
        .of_direction(fmu::signal::Direction::Output)
        .map(|s| s.signal)
        .collect();
    let steps = (SMOKE_TIME_S / SMOKE_STEP_S).round() as u64;
    let mut values = Vec::new();
    let limits = crate::sim::invariants::PlausibilityParams::default();
    for k in 0..steps {
        let before = StepState::of(&m, mapping)?;
        match mapping.interface {
            InterfaceKind::Acceleration => m.set_input(Signal::AccelDemand, 0.5)?,
            InterfaceKind::Pedal => {
                m.set_input(Signal::AcceleratorPedal, 0.2)?;
                m.set_input(Signal::BrakePedal, 0.0)?;
            }
        }
        m.do_step(k as f64 * SMOKE_STEP_S, SMOKE_STEP_S)?;
        for &s in &outputs {
            values.push(m.output(s)?);
        }
        let after = StepState::of(&m, mapping)?;
        let step = crate::sim::invariants::StepOutputs {
            time_s: (k + 1) as f64 * SMOKE_STEP_S,
            h_s: SMOKE_STEP_S,
            v0_mps: before.v_mps,
            v1_mps: after.v_mps,
            fuel_rate_gps: after.fuel_rate_gps,
            fuel_mass_g: before.fuel_mass_g.zip(after.fuel_mass_g),
            distance_m: before.distance_m.zip(after.distance_m),
        };
        let name = |s: Signal| match mapping.get(s) {
            Some(r) => format!("{} ({})", r.variable, s.name()),
            None => s.name().to_owned(),
        };
        crate::sim::invariants::check_step(&step, &limits, &name)?;
    }
    m.terminate()?;
    Ok(values)
}

/// Why a smoke run failed: the FMU itself, or an output that broke a plausibility check of a
/// run (`crate::sim::invariants::check_step`: fuel rate ≥ 0, distance consistent with speed …).
#[derive(Debug, thiserror::Error)]
enum SmokeError {
    #[error(transparent)]
    Fmu(#[from] fmu::FmuError),
    #[error(transparent)]
    Implausible(#[from] crate::sim::invariants::Violation),
}

/// The mapped outputs a step's plausibility is judged on (0 / `None` when unmapped).
struct StepState {
    v_mps: f64,
    fuel_rate_gps: f64,
    fuel_mass_g: Option<f64>,
    distance_m: Option<f64>,
}

impl StepState {
    fn of(m: &fmu::FmuModel, mapping: &fmu::ResolvedMapping) -> Result<Self, fmu::FmuError> {
        let opt = |s: Signal| -> Result<Option<f64>, fmu::FmuError> {
            Ok(if mapping.get(s).is_some() {
                Some(m.output(s)?)
            } else {
                None
            })
        };
        Ok(StepState {
            v_mps: opt(Signal::VehicleSpeed)?.unwrap_or(0.0),
            fuel_rate_gps: opt(Signal::FuelRate)?.unwrap_or(0.0),
            fuel_mass_g: opt(Signal::FuelMass)?,
            distance_m: opt(Signal::Distance)?,
        })
    }
}

/// Every Real (Float64) output at every step of a short run with inputs at their start values.
fn smoke_unmapped(archive: &FmuArchive, backend: Backend) -> Result<Vec<f64>, fmu::FmuError> {
    let empty = fmu::ResolvedMapping {
        origin: "(no mapping)".into(),
        interface: InterfaceKind::Acceleration,
        signals: Vec::new(),
        parameters: Vec::new(),
    };
    let mut m = fmu::FmuModel::instantiate(archive, empty, backend, &ModelStart::default())?;
    let vrs: Vec<u32> = archive
        .description
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output && v.var_type == VarType::Real)
        .filter(|v| v.type_name != "Float32")
        .map(|v| v.value_reference)
        .collect();
    let mut buf = vec![0.0; vrs.len()];
    let steps = (SMOKE_TIME_S / SMOKE_STEP_S).round() as u64;
    let mut values = Vec::new();
    for k in 0..steps {
        m.do_step(k as f64 * SMOKE_STEP_S, SMOKE_STEP_S)?;
        if !vrs.is_empty() {
            m.read_reals(&vrs, &mut buf)?;
        }
        values.extend_from_slice(&buf);
    }
    m.terminate()?;
    Ok(values)
}

/// Where FMPy's and the runtime's variable lists differ, naming variables and value references.
fn variable_differences(ours: &[(String, u32)], fmpy: &[(String, u32)]) -> String {
    let mut parts = Vec::new();
    for (name, vr) in ours {
        match fmpy.iter().find(|(n, _)| n == name) {
            None => parts.push(format!("{name:?} (vr {vr}) only in the runtime's reading")),
            Some((_, v)) if v != vr => parts.push(format!(
                "{name:?}: value reference {vr} (runtime) vs {v} (FMPy)"
            )),
            Some(_) => {}
        }
    }
    for (name, vr) in fmpy {
        if !ours.iter().any(|(n, _)| n == name) {
            parts.push(format!("{name:?} (vr {vr}) only in FMPy's reading"));
        }
    }
    if parts.is_empty() {
        "the same variables in a different order".into()
    } else {
        parts.join("; ")
    }
}

/// Runs every check on the FMU at `path`; the mapping is checked only when given.
pub fn check(path: &Path, mapping: Option<&Mapping>) -> CheckReport {
    let mut r = CheckReport::default();
    let archive = match FmuArchive::open(path) {
        Ok(a) => {
            r.ok(
                "archive",
                format!(
                    "{} entries, {} bytes uncompressed, all paths inside the archive",
                    a.entries.len(),
                    a.uncompressed_bytes
                ),
            );
            let md = &a.description;
            r.ok(
                "model description",
                format!(
                    "FMI {}, model {:?}, GUID {}, {} variables, offers {}",
                    md.fmi_version_text,
                    md.model_name,
                    md.guid,
                    md.variables.len(),
                    md.interfaces_text()
                ),
            );
            a
        }
        Err(e) => {
            r.fail("archive and model description", error_chain(&e));
            for name in ["binary", "fmpy validate_fmu", "mapping", "smoke run"] {
                r.skip(name, "the archive could not be read");
            }
            return r;
        }
    };
    let ms = &archive.description.model_structure;
    if !ms.present {
        r.warn(
            "model structure",
            "no <ModelStructure> (the FMU runs, but the standard requires it)",
        );
    } else if !ms.has_initial_unknowns {
        r.warn(
            "model structure",
            "no InitialUnknowns in <ModelStructure> (the FMU runs; strict importers may refuse it)",
        );
    }
    let binary_ok = match archive.runnable_interface() {
        Ok(i) => {
            r.ok(
                "binary",
                format!(
                    "{} {} for {}",
                    i.kind.as_str(),
                    i.model_identifier,
                    FmuArchive::host_platform(archive.description.fmi_version)
                ),
            );
            true
        }
        Err(e) => {
            r.fail("binary", error_chain(&e));
            false
        }
    };
    match fmu::fmpy::validate_fmu(path) {
        Ok(p) if p.is_empty() => r.ok("fmpy validate_fmu", "no problems"),
        Ok(p) => r.warn(
            "fmpy validate_fmu",
            format!(
                "{} (not strictly conformant; the smoke run decides whether it runs)",
                p.join("; ").replace('\n', " ")
            ),
        ),
        Err(e) => r.fail("fmpy validate_fmu", error_chain(&e)),
    }
    match fmu::fmpy::variable_refs(path) {
        Ok(refs) => {
            // FMPy lists an FMI 3.0 <Alias> as a variable of its own, with the same vr.
            let ours: Vec<(String, u32)> = archive
                .description
                .variables
                .iter()
                .flat_map(|v| {
                    std::iter::once(v.name.clone())
                        .chain(v.aliases.iter().cloned())
                        .map(|n| (n, v.value_reference))
                })
                .collect();
            let sorted = |l: &[(String, u32)]| {
                let mut l = l.to_vec();
                l.sort();
                l
            };
            if sorted(&ours) == sorted(&refs) {
                r.ok(
                    "fmpy model description",
                    format!(
                        "FMPy reads the same {} names and value references",
                        refs.len()
                    ),
                );
            } else {
                r.warn(
                    "fmpy model description",
                    format!(
                        "FMPy and the runtime read different variables: {}",
                        variable_differences(&ours, &refs)
                    ),
                );
            }
        }
        Err(e) => r.fail("fmpy model description", error_chain(&e)),
    }
    let resolved = match mapping {
        None => {
            r.skip(
                "mapping",
                "no --fmu-map given (a foreign FMU is not checked against the bundled mapping)",
            );
            None
        }
        Some(mapping) => match mapping.resolve(&archive.description, path) {
            Ok(m) => {
                r.ok(
                    "mapping",
                    format!(
                        "{} ({} interface): {} signals, {} parameters bound",
                        m.origin,
                        match m.interface {
                            InterfaceKind::Acceleration => "acceleration",
                            InterfaceKind::Pedal => "pedal",
                        },
                        m.signals.len(),
                        m.parameters.len()
                    ),
                );
                Some(m)
            }
            Err(e) => {
                r.fail("mapping", error_chain(&e));
                None
            }
        },
    };
    if !binary_ok {
        r.skip("smoke run", "needs a loadable binary");
        return r;
    }
    if mapping.is_some() && resolved.is_none() {
        r.skip("smoke run", "needs a valid mapping (when one is given)");
        return r;
    }
    let mut runs = Vec::new();
    for backend in Backend::ALL {
        let name = format!("smoke run ({})", backend.as_str());
        let result = match &resolved {
            Some(m) => smoke_mapped(&archive, m, backend),
            None => smoke_unmapped(&archive, backend).map_err(SmokeError::from),
        };
        match result {
            Ok(v) => {
                r.ok(
                    &name,
                    format!(
                        "load, initialise, {SMOKE_TIME_S} s at {} ms, {} finite output values{}",
                        SMOKE_STEP_S * 1000.0,
                        v.len(),
                        if resolved.is_some() {
                            " (mapped signals)"
                        } else {
                            " (every Real output, no mapping)"
                        }
                    ),
                );
                runs.push(v);
            }
            Err(e) => r.fail(&name, error_chain(&e)),
        }
    }
    if let [a, b] = runs.as_slice() {
        let same = a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        if same {
            r.ok(
                "backends agree",
                "native and fmpy outputs are bit-identical",
            );
        } else {
            r.fail("backends agree", "native and fmpy outputs differ");
        }
    }
    r
}
