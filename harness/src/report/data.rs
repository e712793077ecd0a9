//! The report's input: every run folder of a suite (`DIR/runs/*/summary.json`) and, when the
//! suite wrote it, `DIR/results.json`.
//!
//! Only the run folders are required (the suite's results.json, when present, adds its
//! aggregates, its totals and the runs that crashed before writing a summary). Each run folder
//! holds a `summary.json` as written by
//! [`crate::scenario::write_summary`]. A summary that cannot be read or parsed is kept as a
//! [`RunEntry`] with the reason, so the report lists it instead of silently dropping it.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::ReportError;
use crate::suite::results::Results;

/// The FMU identity of a run, as `summary.json` spells it.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Deserialize)]
pub struct FmuRecord {
    pub path: PathBuf,
    pub guid: String,
    pub model_name: String,
    /// `native` or `fmpy`.
    pub backend: String,
}

/// The figures of one run read back from its `summary.json` (the fields the report uses; see
/// [`crate::scenario::RunSummary`] for their meaning). Unknown fields are ignored so that newer
/// summaries still load.
#[derive(Debug, Clone, Deserialize)]
pub struct RunRecord {
    pub map: String,
    #[serde(default)]
    pub map_file: Option<PathBuf>,
    pub traffic: String,
    pub protocol: String,
    pub seed: u64,
    #[serde(default)]
    pub fmu: Option<FmuRecord>,
    #[serde(default)]
    pub fuel_table: String,
    pub status: String,
    #[serde(default)]
    pub error: Option<String>,
    /// Fuel burnt [g].
    pub fuel_g: f64,
    /// Fuel burnt, corrected for the change of kinetic energy over the run [g].
    pub fuel_g_ke_corrected: f64,
    /// Distance driven [m].
    pub distance_m: f64,
    /// Length of the map's route [m].
    #[serde(default)]
    pub route_length_m: f64,
    /// Time to reach the end of the route [s] (`None` if it was not reached).
    #[serde(default)]
    pub travel_time_s: Option<f64>,
    #[serde(default)]
    pub lane_changes: u32,
    #[serde(default)]
    pub mandatory_lane_changes: u32,
    #[serde(default)]
    pub aborted_lane_changes: u32,
    #[serde(default)]
    pub collisions: usize,
    /// Smallest gap to a vehicle ahead [m].
    #[serde(default)]
    pub min_gap_m: Option<f64>,
    /// Smallest time to collision [s].
    #[serde(default)]
    pub min_ttc_s: Option<f64>,
    #[serde(default)]
    pub fallback_ticks: u64,
    #[serde(default)]
    pub planner_ticks: u64,
    /// Simulated time [s].
    #[serde(default)]
    pub sim_time_s: f64,
    /// Wall-clock time of the run [s] (shown in the timing table only).
    #[serde(default)]
    pub wall_time_s: f64,
    /// Simulated seconds per wall-clock second.
    #[serde(default)]
    pub real_time_factor: f64,
    /// The run's MCAP file, relative to its folder.
    #[serde(default)]
    pub mcap: Option<PathBuf>,
}

impl RunRecord {
    /// Whether the run finished (status "ok").
    pub fn ok(&self) -> bool {
        self.status == "ok"
    }
}

/// One run folder.
#[derive(Debug, Clone)]
pub struct RunEntry {
    /// The folder `DIR/runs/<name>/`.
    pub folder: PathBuf,
    /// The parsed summary, or why it could not be read.
    pub record: Result<RunRecord, String>,
}

impl RunEntry {
    /// The folder's name (`<map>_<traffic>_<protocol>_s<seed>`).
    pub fn name(&self) -> String {
        self.folder
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    }

    /// The run's MCAP file.
    pub fn mcap_path(&self) -> PathBuf {
        let rel = self
            .record
            .as_ref()
            .ok()
            .and_then(|r| r.mcap.clone())
            .unwrap_or_else(|| PathBuf::from("run.mcap"));
        if rel.is_absolute() {
            rel
        } else {
            self.folder.join(rel)
        }
    }
}

/// Everything the report is made from.
#[derive(Debug, Clone)]
pub struct SuiteData {
    /// The suite folder.
    pub dir: PathBuf,
    /// Run folders in name order.
    pub runs: Vec<RunEntry>,
    /// The suite's `DIR/results.json`, if it wrote one and it reads (format
    /// [`crate::suite::results::FORMAT`]).
    pub results: Option<Results>,
    /// Why `DIR/results.json` could not be used, if it exists but does not read.
    pub results_json_problem: Option<String>,
}

impl SuiteData {
    /// Runs the suite recorded (results.json) that have no run folder with a summary.json here
    /// (e.g. a child that crashed before writing one): (id, error).
    pub fn runs_without_summary(&self) -> Vec<(String, String)> {
        let Some(res) = &self.results else {
            return Vec::new();
        };
        res.runs
            .iter()
            .filter(|r| !self.runs.iter().any(|e| e.name() == r.id))
            .map(|r| {
                let mut why = r
                    .error
                    .clone()
                    .unwrap_or_else(|| format!("status {}", r.status));
                if let Some(x) = &r.exit_status {
                    why.push_str(&format!(" ({x})"));
                }
                if let Some(last) = r.stderr_tail.last() {
                    why.push_str(&format!("; last stderr line: {last}"));
                }
                (
                    r.id.clone(),
                    format!("no summary.json; the suite recorded: {why}"),
                )
            })
            .collect()
    }

    /// The runs whose summary parsed.
    pub fn records(&self) -> impl Iterator<Item = (&RunEntry, &RunRecord)> {
        self.runs
            .iter()
            .filter_map(|e| e.record.as_ref().ok().map(|r| (e, r)))
    }
}

/// Reads the run folders of `dir` (`dir/runs/*/summary.json`) and `dir/results.json`.
pub fn load(dir: &Path) -> Result<SuiteData, ReportError> {
    if !dir.is_dir() {
        return Err(ReportError::NoDir {
            dir: dir.to_owned(),
        });
    }
    let runs_dir = dir.join("runs");
    let mut folders: Vec<PathBuf> = match std::fs::read_dir(&runs_dir) {
        Ok(rd) => rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.join("summary.json").is_file())
            .collect(),
        Err(_) => Vec::new(),
    };
    if folders.is_empty() {
        return Err(ReportError::NoRuns {
            dir: dir.to_owned(),
        });
    }
    folders.sort();
    let runs = folders
        .into_iter()
        .map(|folder| {
            let file = folder.join("summary.json");
            let record = std::fs::read_to_string(&file)
                .map_err(|e| format!("cannot read {}: {e}", file.display()))
                .and_then(|text| {
                    serde_json::from_str::<RunRecord>(&text)
                        .map_err(|e| format!("{}: not a run summary: {e}", file.display()))
                });
            RunEntry { folder, record }
        })
        .collect();
    let results_file = dir.join("results.json");
    let (results, results_json_problem) = if results_file.is_file() {
        match Results::read(&results_file) {
            Ok(r) => (Some(r), None),
            Err(e) => (None, Some(crate::errors::error_chain(&e))),
        }
    } else {
        (None, None)
    };
    Ok(SuiteData {
        dir: dir.to_owned(),
        runs,
        results,
        results_json_problem,
    })
}
