//! `multicruise fmu check`: validates an FMU and its mapping, one line per check.

use std::path::Path;

use crate::cli::error_chain;
use crate::fmu::{
    self, Backend, FmuArchive, InterfaceKind, Mapping, ModelStart, Signal, VehicleModel,
};

/// Smoke run length, s, at the 10 ms communication step.
pub const SMOKE_TIME_S: f64 = 2.0;
const SMOKE_STEP_S: f64 = 0.01;

/// The result of `fmu check`.
#[derive(Debug, Clone, Default)]
pub struct CheckReport {
    /// `ok   name: detail`, `FAIL name: detail` or `skip name: reason`.
    pub lines: Vec<String>,
    pub failed: usize,
}

impl CheckReport {
    fn ok(&mut self, name: &str, detail: impl std::fmt::Display) {
        self.lines.push(format!("ok   {name}: {detail}"));
    }
    fn fail(&mut self, name: &str, detail: impl std::fmt::Display) {
        self.failed += 1;
        self.lines.push(format!("FAIL {name}: {detail}"));
    }
    fn skip(&mut self, name: &str, why: &str) {
        self.lines.push(format!("skip {name}: {why}"));
    }
}

/// Every output (SI) at every step of a short run with a gentle constant demand.
fn smoke(
    archive: &FmuArchive,
    mapping: &fmu::ResolvedMapping,
    backend: Backend,
) -> Result<Vec<f64>, fmu::FmuError> {
    let mut m =
        fmu::FmuModel::instantiate(archive, mapping.clone(), backend, &ModelStart::default())?;
    let outputs: Vec<Signal> = mapping
        .of_direction(fmu::signal::Direction::Output)
        .map(|s| s.signal)
        .collect();
    let steps = (SMOKE_TIME_S / SMOKE_STEP_S).round() as u64;
    let mut values = Vec::new();
    for k in 0..steps {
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
    }
    m.terminate()?;
    Ok(values)
}

/// Runs every check on the FMU at `path` with `mapping`.
pub fn check(path: &Path, mapping: &Mapping) -> CheckReport {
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
                    "FMI {}, model {:?}, GUID {}, {} variables",
                    md.fmi_version_text,
                    md.model_name,
                    md.guid,
                    md.variables.len()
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
        Ok(p) => r.fail("fmpy validate_fmu", p.join("; ").replace('\n', " ")),
        Err(e) => r.fail("fmpy validate_fmu", error_chain(&e)),
    }
    match fmu::fmpy::variable_refs(path) {
        Ok(refs) => {
            let ours: Vec<(String, u32)> = archive
                .description
                .variables
                .iter()
                .map(|v| (v.name.clone(), v.value_reference))
                .collect();
            if ours == refs {
                r.ok(
                    "fmpy model description",
                    format!(
                        "FMPy reads the same {} names and value references",
                        refs.len()
                    ),
                );
            } else {
                r.fail(
                    "fmpy model description",
                    "FMPy and the harness read different variables or value references",
                );
            }
        }
        Err(e) => r.fail("fmpy model description", error_chain(&e)),
    }
    let resolved = match mapping.resolve(&archive.description, path) {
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
    };
    let (Some(resolved), true) = (resolved, binary_ok) else {
        r.skip("smoke run", "needs a loadable binary and a valid mapping");
        return r;
    };
    let mut runs = Vec::new();
    for backend in [Backend::Native, Backend::Fmpy] {
        let name = format!("smoke run ({})", backend.as_str());
        match smoke(&archive, &resolved, backend) {
            Ok(v) => {
                r.ok(
                    &name,
                    format!(
                        "{SMOKE_TIME_S} s at {} ms, {} finite output values",
                        SMOKE_STEP_S * 1000.0,
                        v.len()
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
