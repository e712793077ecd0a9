//! The plan that travels: `DIR/plan.json`, every run of a suite with its inputs and
//! fingerprint and the content digests of the files it needs, written by `multicruise plan`
//! (and by every `multicruise suite`), read by `multicruise run-one` and `multicruise merge`.
//!
//! # plan.json (format `multicruise-suite-plan`, version 1)
//!
//! ```text
//! { "format": "multicruise-suite-plan", "format_version": 1, "harness_version": "0.1.0",
//!   "fingerprint": hex,            digest of `inputs` and `runs`: the plan's identity
//!   "inputs": { … },               results.json `inputs` of the whole plan
//!   "run_timeout_s": S,            0 = none
//!   "files": [ { role: "map"|"traffic_presets"|"fmu"|"fmu_map"|"fuel_table"|"planner_params",
//!                path (as given), digest, absolute (at planning), stored: "inputs/<digest>/<name>"|null } ],
//!   "runs": [ { map, traffic, protocol, seed, id, map_name, background_traffic,
//!               fingerprint, inputs: { … runs/<id>/suite_inputs.json's inputs } } ] }
//! ```
//!
//! `multicruise plan` copies every file into `DIR/inputs/<digest>/<file name>` (`stored`), so
//! that the plan folder carries everything but the executable (and, for the `fmpy` backend, the
//! venv). A worker finds each file at, in this order: the stored copy in the plan folder, the
//! path as given (relative to its current folder), the absolute path at planning time; the
//! first whose content digest matches is used, and none matching is an error naming the file.
//! The run's fingerprint is that of the inputs as planned (paths as given), so that a run made
//! on any worker has the fingerprint a local suite gives it.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::child::ChildCommand;
use super::error::SuiteError;
use super::inputs::{FileDigest, RunInputs, SuiteInputs, fnv1a_hex};
use super::plan::{MapEntry, PlannedRun};
use super::prepare::{Prepared, timeout};
use super::results::{RunKey, write_atomic};

/// `format` of plan.json.
pub const PLAN_FORMAT: &str = "multicruise-suite-plan";
/// `format_version` of plan.json.
pub const PLAN_FORMAT_VERSION: u32 = 1;
/// The plan's file name in a suite or plan folder.
pub const PLAN_FILE: &str = "plan.json";

/// A file the plan's runs read.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFile {
    /// `map`, `traffic_presets`, `fmu`, `fmu_map`, `fuel_table` or `planner_params`.
    pub role: String,
    /// As given on the command line (the path in the fingerprints).
    pub path: PathBuf,
    /// Content digest (64-bit FNV-1a, hex).
    pub digest: String,
    /// Absolute path when planned (for workers on a shared filesystem in another folder).
    pub absolute: PathBuf,
    /// Copy inside the plan folder, relative to it; `null` if none was made.
    pub stored: Option<PathBuf>,
}

/// One run of the plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanEntry {
    #[serde(flatten)]
    pub key: RunKey,
    pub id: String,
    pub map_name: String,
    pub background_traffic: bool,
    /// [`RunInputs::fingerprint`] of `inputs`.
    pub fingerprint: String,
    pub inputs: RunInputs,
}

/// plan.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SuitePlan {
    pub format: String,
    pub format_version: u32,
    pub harness_version: String,
    /// Digest of `inputs` and `runs`: two plans with the same fingerprint plan the same runs.
    pub fingerprint: String,
    pub inputs: SuiteInputs,
    /// Wall-clock limit of one run [s]; 0 = none.
    pub run_timeout_s: f64,
    pub files: Vec<InputFile>,
    /// Sorted by key, as in results.json.
    pub runs: Vec<PlanEntry>,
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_owned())
}

impl SuitePlan {
    /// The plan of a prepared suite (no stored copies yet).
    pub fn new(prepared: &Prepared, run_timeout_s: f64) -> Self {
        let mut files: Vec<InputFile> = Vec::new();
        let mut add = |role: &str, f: &FileDigest| {
            if !files
                .iter()
                .any(|x| x.path == f.path && x.digest == f.digest)
            {
                files.push(InputFile {
                    role: role.into(),
                    path: f.path.clone(),
                    digest: f.digest.clone(),
                    absolute: absolute(&f.path),
                    stored: None,
                });
            }
        };
        let i = &prepared.inputs;
        for m in &i.maps {
            add("map", m);
        }
        // An absent default presets file (no map has traffic) is nothing to copy or check.
        if i.traffic_presets.digest != FileDigest::ABSENT {
            add("traffic_presets", &i.traffic_presets);
        }
        add("fmu", &i.fmu.file);
        if let Some(m) = &i.fmu.mapping {
            add("fmu_map", m);
        }
        if let Some(f) = &i.fuel_table {
            add("fuel_table", f);
        }
        if let Some(p) = &i.planner_params {
            add("planner_params", p);
        }
        let runs: Vec<PlanEntry> = prepared
            .runs
            .iter()
            .map(|(run, ri)| PlanEntry {
                key: run.key.clone(),
                id: run.key.id(),
                map_name: run.map.name.clone(),
                background_traffic: run.map.background_traffic,
                fingerprint: ri.fingerprint(),
                inputs: ri.clone(),
            })
            .collect();
        let fingerprint = plan_fingerprint(i, &runs);
        Self {
            format: PLAN_FORMAT.into(),
            format_version: PLAN_FORMAT_VERSION,
            harness_version: env!("CARGO_PKG_VERSION").into(),
            fingerprint,
            inputs: i.clone(),
            run_timeout_s,
            files,
            runs,
        }
    }

    /// Copies every input file into `dir/inputs/<digest>/<file name>` and records the copies.
    pub fn store_inputs(&mut self, dir: &Path) -> Result<(), SuiteError> {
        for f in &mut self.files {
            let name = f
                .path
                .file_name()
                .map(|n| n.to_owned())
                .unwrap_or_else(|| f.role.clone().into());
            let rel = Path::new("inputs").join(&f.digest).join(name);
            let dst = dir.join(&rel);
            let folder = dst.parent().unwrap_or(dir);
            std::fs::create_dir_all(folder).map_err(|source| SuiteError::Write {
                path: folder.to_owned(),
                source,
            })?;
            let bytes = std::fs::read(&f.path).map_err(|source| SuiteError::Read {
                path: f.path.clone(),
                source,
            })?;
            if fnv1a_hex(&bytes) != f.digest {
                return Err(SuiteError::InputChanged {
                    path: f.path.clone(),
                });
            }
            write_atomic(&dst, &bytes)?;
            f.stored = Some(rel);
        }
        Ok(())
    }

    /// Writes `dir/plan.json` atomically.
    pub fn write(&self, dir: &Path) -> Result<(), SuiteError> {
        std::fs::create_dir_all(dir).map_err(|source| SuiteError::Write {
            path: dir.to_owned(),
            source,
        })?;
        let path = dir.join(PLAN_FILE);
        let json = serde_json::to_string_pretty(self).map_err(|e| SuiteError::Parse {
            path: path.clone(),
            message: e.to_string(),
        })?;
        write_atomic(&path, (json + "\n").as_bytes())
    }

    /// Reads and checks `dir/plan.json`.
    pub fn read(dir: &Path) -> Result<Self, SuiteError> {
        let path = dir.join(PLAN_FILE);
        let text = std::fs::read_to_string(&path).map_err(|source| SuiteError::NoPlan {
            path: path.clone(),
            source,
        })?;
        let p: SuitePlan = serde_json::from_str(&text).map_err(|e| SuiteError::Parse {
            path: path.clone(),
            message: e.to_string(),
        })?;
        if p.format != PLAN_FORMAT || p.format_version != PLAN_FORMAT_VERSION {
            return Err(SuiteError::Parse {
                path,
                message: format!(
                    "format `{}` version {}; expected `{PLAN_FORMAT}` version {PLAN_FORMAT_VERSION}",
                    p.format, p.format_version
                ),
            });
        }
        let again = plan_fingerprint(&p.inputs, &p.runs);
        if again != p.fingerprint {
            return Err(SuiteError::Parse {
                path,
                message: format!(
                    "fingerprint {} does not match its inputs and runs ({again}): the file was edited",
                    p.fingerprint
                ),
            });
        }
        if let Some(r) = p
            .runs
            .iter()
            .find(|r| r.inputs.fingerprint() != r.fingerprint)
        {
            return Err(SuiteError::Parse {
                path,
                message: format!("run {}: fingerprint does not match its inputs", r.id),
            });
        }
        Ok(p)
    }

    /// The run with id `id`.
    pub fn entry(&self, id: &str, plan_dir: &Path) -> Result<&PlanEntry, SuiteError> {
        self.runs
            .iter()
            .find(|r| r.id == id)
            .ok_or_else(|| SuiteError::UnknownRun {
                id: id.to_owned(),
                plan: plan_dir.join(PLAN_FILE),
                example: self.runs.first().map(|r| r.id.clone()).unwrap_or_default(),
            })
    }

    /// Where this machine has `file` (see the module documentation), checked by digest.
    pub fn resolve(&self, plan_dir: &Path, file: &FileDigest) -> Result<PathBuf, SuiteError> {
        if file.digest == FileDigest::ABSENT {
            // Not needed by any run (see `FileDigest::absent`).
            return Ok(file.path.clone());
        }
        let known = self
            .files
            .iter()
            .find(|f| f.path == file.path && f.digest == file.digest);
        let mut candidates: Vec<PathBuf> = Vec::new();
        if let Some(s) = known.and_then(|f| f.stored.as_ref()) {
            candidates.push(plan_dir.join(s));
        }
        candidates.push(file.path.clone());
        if let Some(f) = known {
            candidates.push(f.absolute.clone());
        }
        let mut tried = Vec::new();
        for c in &candidates {
            match std::fs::read(c) {
                Ok(bytes) if fnv1a_hex(&bytes) == file.digest => return Ok(c.clone()),
                Ok(bytes) => tried.push(format!(
                    "{} (content digest {}, not {})",
                    c.display(),
                    fnv1a_hex(&bytes),
                    file.digest
                )),
                Err(e) => tried.push(format!("{} ({e})", c.display())),
            }
        }
        Err(SuiteError::InputMissing {
            role: known.map_or_else(|| "input".to_owned(), |f| f.role.clone()),
            path: file.path.clone(),
            digest: file.digest.clone(),
            tried: tried.join("; "),
        })
    }

    /// Every file of the plan resolved on this machine (a worker's check before it runs).
    pub fn check_files(&self, plan_dir: &Path) -> Result<Vec<PathBuf>, SuiteError> {
        self.files
            .iter()
            .map(|f| {
                self.resolve(
                    plan_dir,
                    &FileDigest {
                        path: f.path.clone(),
                        digest: f.digest.clone(),
                    },
                )
            })
            .collect()
    }

    /// The child command and planned run of `entry` with this machine's file paths; `exe` is
    /// the executable that runs it.
    pub fn localise(
        &self,
        plan_dir: &Path,
        entry: &PlanEntry,
        exe: PathBuf,
    ) -> Result<(ChildCommand, PlannedRun), SuiteError> {
        let ri = &entry.inputs;
        let opt = |f: &Option<FileDigest>| -> Result<Option<PathBuf>, SuiteError> {
            f.as_ref().map(|f| self.resolve(plan_dir, f)).transpose()
        };
        let cmd = ChildCommand {
            exe,
            traffic_presets: self.resolve(plan_dir, &ri.traffic_presets)?,
            fmu: self.resolve(plan_dir, &ri.fmu.file)?,
            fmu_map: opt(&ri.fmu.mapping)?,
            backend: ri.fmu.backend.clone(),
            fuel_table: opt(&ri.fuel_table)?,
            planner_params: opt(&ri.planner_params)?,
            timeout: timeout(self.run_timeout_s),
            record: ri.record,
            traffic_window: crate::traffic_window::TrafficWindowMode::of(ri.traffic_window),
        };
        let run = PlannedRun {
            key: entry.key.clone(),
            map: MapEntry {
                path: self.resolve(plan_dir, &ri.map)?,
                stem: entry.key.map.clone(),
                name: entry.map_name.clone(),
                background_traffic: entry.background_traffic,
                unsteady_lead: entry.key.lead_amplitude_mps.is_some(),
            },
        };
        Ok((cmd, run))
    }
}

fn plan_fingerprint(inputs: &SuiteInputs, runs: &[PlanEntry]) -> String {
    let text = serde_json::to_string(&(inputs, runs)).unwrap_or_default();
    fnv1a_hex(text.as_bytes())
}
