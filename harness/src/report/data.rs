//! The report's input: every run folder of a suite (`DIR/runs/*/summary.json`) and, when the
//! suite wrote it, `DIR/results.json`.
//!
//! Only the run folders are required (the suite's results.json, when present, adds its
//! aggregates, its totals and the runs that crashed before writing a summary). Each run folder
//! holds a `summary.json` as written by [`crate::scenario::write_summary`], read back into the
//! same type, [`RunSummary`] (its fields missing from older summaries take their defaults). A
//! summary that cannot be read or parsed is kept as a [`RunEntry`] with the reason, so the
//! report lists it instead of silently dropping it.

use std::path::{Path, PathBuf};

use super::ReportError;
use crate::scenario::RunSummary;
use crate::suite::results::Results;

/// One run folder.
#[derive(Debug, Clone)]
pub struct RunEntry {
    /// The folder `DIR/runs/<name>/`.
    pub folder: PathBuf,
    /// The parsed summary, or why it could not be read.
    pub record: Result<RunSummary, String>,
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
            .map(|r| r.mcap.clone())
            .filter(|p| !p.as_os_str().is_empty())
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
    pub fn records(&self) -> impl Iterator<Item = (&RunEntry, &RunSummary)> {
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
                    serde_json::from_str::<RunSummary>(&text)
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
