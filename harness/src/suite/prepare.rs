//! From a [`SuiteSpec`] to what a suite needs before anything runs: the files' digests, the
//! planned runs with their inputs, and how to call the child processes. Shared by
//! `multicruise suite` and `multicruise plan`, so that both plan the same runs.

use std::path::{Path, PathBuf};
use std::time::Duration;

use super::SuiteSpec;
use super::child::ChildCommand;
use super::error::SuiteError;
use super::inputs::{FileDigest, FmuInputs, RunInputs, SuiteInputs};
use super::plan::{self, PlannedRun};
use crate::errors::error_chain;

/// A suite ready to run: every planned run with its inputs (sorted by key).
#[derive(Debug, Clone)]
pub struct Prepared {
    pub inputs: SuiteInputs,
    pub runs: Vec<(PlannedRun, RunInputs)>,
    /// How to call `multicruise run` (the executable is this one).
    pub cmd: ChildCommand,
}

fn default_presets(maps: &[PathBuf]) -> PathBuf {
    let first = maps
        .first()
        .map(PathBuf::as_path)
        .unwrap_or_else(|| Path::new("maps"));
    if first.is_dir() {
        first.join("traffic.toml")
    } else {
        first
            .parent()
            .unwrap_or_else(|| Path::new("."))
            .join("traffic.toml")
    }
}

/// The digest of the traffic presets file. A default file that is absent is fine when no map
/// has background traffic (nothing reads it); otherwise the error names the file as an
/// absolute path, where the default came from and the option that names another.
fn presets_digest(
    path: &Path,
    given: bool,
    maps: &[plan::MapEntry],
    spec: &SuiteSpec,
) -> Result<FileDigest, SuiteError> {
    let needed = maps.iter().any(|m| m.background_traffic);
    match std::fs::read(path) {
        Ok(_) => FileDigest::of(path),
        Err(e) if !given && !needed && e.kind() == std::io::ErrorKind::NotFound => {
            Ok(FileDigest::absent(path))
        }
        Err(e) => {
            let shown = std::path::absolute(path).unwrap_or_else(|_| path.to_owned());
            let origin = if given {
                "given by --traffic-presets".to_owned()
            } else {
                let first = spec
                    .maps
                    .first()
                    .map_or_else(|| "maps".into(), |p| p.display().to_string());
                format!(
                    "the default: traffic.toml in the first --maps folder `{first}` (or beside \
                     the first map file); name another with --traffic-presets"
                )
            };
            Err(SuiteError::Parse {
                path: shown,
                message: format!("cannot read the traffic presets ({origin}): {e}"),
            })
        }
    }
}

/// The run time limit of `spec` (`None` = no limit).
pub fn timeout(run_timeout_s: f64) -> Option<Duration> {
    (run_timeout_s > 0.0)
        .then(|| Duration::try_from_secs_f64(run_timeout_s).ok())
        .flatten()
}

/// Reads and digests every file `spec` names and plans its runs. Fails on a missing or bad
/// file, no seeds, or no run left by the filters.
pub fn prepare(spec: &SuiteSpec) -> Result<Prepared, SuiteError> {
    if spec.seeds == 0 {
        return Err(SuiteError::NoSeeds);
    }
    let exe = std::env::current_exe().map_err(SuiteError::CurrentExe)?;
    let given_presets = spec.traffic_presets.clone();
    let presets_path = given_presets
        .clone()
        .unwrap_or_else(|| default_presets(&spec.maps));
    let maps = plan::find_maps(&spec.maps, Some(&presets_path))?;
    let traffic_presets = presets_digest(&presets_path, given_presets.is_some(), &maps, spec)?;
    let fmu_path = match spec.fmu.clone() {
        Some(p) => p,
        None => crate::fmu::locate::bundled_fmu().map_err(|e| SuiteError::Fmu {
            path: PathBuf::from("(bundled)"),
            message: error_chain(&e),
        })?,
    };
    let archive = crate::fmu::FmuArchive::open(&fmu_path).map_err(|e| SuiteError::Fmu {
        path: fmu_path.clone(),
        message: error_chain(&e),
    })?;
    let fmu = FmuInputs {
        file: FileDigest::of(&fmu_path)?,
        guid: archive.description.guid.clone(),
        model_name: archive.description.model_name.clone(),
        mapping: spec.fmu_map.as_deref().map(FileDigest::of).transpose()?,
        backend: spec.backend.as_str().into(),
    };
    let fuel_table = spec.fuel_table.as_deref().map(FileDigest::of).transpose()?;
    let planner_params = spec
        .planner_params
        .as_deref()
        .map(FileDigest::of)
        .transpose()?;
    let mut protocols: Vec<String> = spec
        .protocols
        .iter()
        .map(|p| p.as_str().to_owned())
        .collect();
    protocols.dedup();
    let mut traffic = spec.traffic.clone();
    traffic.dedup();

    let amplitudes = crate::lead_amplitude::sorted_unique(&spec.lead_amplitudes_mps);
    if !amplitudes.is_empty() {
        if let Some(m) = maps.iter().find(|m| !m.unsteady_lead) {
            return Err(SuiteError::NoUnsteadyLead {
                path: m.path.clone(),
            });
        }
    }
    let planned = plan::plan(
        &maps,
        &traffic,
        &amplitudes,
        &protocols,
        spec.seeds,
        &spec.only,
    );
    if planned.is_empty() {
        return Err(SuiteError::NothingToRun {
            only: spec.only.clone(),
        });
    }
    let inputs = SuiteInputs {
        harness_version: env!("CARGO_PKG_VERSION").into(),
        maps: maps
            .iter()
            .map(|m| FileDigest::of(&m.path))
            .collect::<Result<_, _>>()?,
        traffic_presets: traffic_presets.clone(),
        fmu: fmu.clone(),
        fuel_table: fuel_table.clone(),
        planner_params: planner_params.clone(),
        seeds: spec.seeds,
        traffic_levels: traffic.clone(),
        protocols: protocols.clone(),
        only: spec.only.clone(),
        lead_amplitudes_mps: amplitudes.clone(),
        shard: None,
        traffic_window: spec.traffic_window.stored(),
    };
    let runs = planned
        .into_iter()
        .map(|run| {
            let ri = RunInputs {
                harness_version: env!("CARGO_PKG_VERSION").into(),
                map: FileDigest::of(&run.map.path)?,
                traffic_presets: traffic_presets.clone(),
                traffic: run.key.traffic.clone(),
                protocol: run.key.protocol.clone(),
                seed: run.key.seed,
                lead_amplitude_mps: run.key.lead_amplitude_mps,
                fmu: fmu.clone(),
                fuel_table: fuel_table.clone(),
                planner_params: planner_params.clone(),
                record: spec.record,
                traffic_window: spec.traffic_window.stored(),
            };
            Ok((run, ri))
        })
        .collect::<Result<Vec<_>, SuiteError>>()?;
    let cmd = ChildCommand {
        exe,
        traffic_presets: presets_path,
        fmu: fmu_path,
        fmu_map: spec.fmu_map.clone(),
        backend: spec.backend.as_str().into(),
        fuel_table: spec.fuel_table.clone(),
        planner_params: spec.planner_params.clone(),
        timeout: timeout(spec.run_timeout_s),
        record: spec.record,
        traffic_window: spec.traffic_window,
    };
    Ok(Prepared { inputs, runs, cmd })
}
