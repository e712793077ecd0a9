//! `multicruise report DIR`: one self-contained validation report, `DIR/report.html`, of a
//! suite's results (inline CSS and SVG; no external resources, renders offline).
//!
//! Input: the run folders `DIR/runs/*/summary.json` (required; as written by
//! `multicruise run`/`suite`, read into [`crate::scenario::RunSummary`]; Table I's map facts
//! come from their `route`, so no map file is read), their `run.mcap` files (for the simple
//! scenario's plots) and, if present, `DIR/results.json` (suite totals). Everything else — relative fuel per map ×
//! traffic paired by seed, its mean and spread — is computed here from the summaries, so the
//! report works from run folders alone. The paper's figures come from data/paper_results.json
//! (built in; `--paper` to use another copy).
//!
//! The report is deterministic: the same folder gives the same bytes. It holds no wall-clock
//! date; wall times appear only in the timing table.
//!
//! Sign convention: relative fuel = (fuel_MultiCruise − fuel_lane-following) / fuel_lane-following
//! · 100 %, negative = MultiCruise saves fuel; the paper's savings (positive) are shown negated.

pub mod data;
pub mod figure;
pub mod html;
pub mod markup;
pub mod paper;
pub mod plots;
pub mod sections;
pub mod series;
pub mod stats;
pub mod table;

use std::path::{Path, PathBuf};

/// What the report shows and how.
#[derive(Debug, Clone)]
pub struct ReportParams {
    /// Map name of the paper's simple scenario. Default `simple`.
    pub simple_map: String,
    /// Seed whose simple-scenario runs are plotted. Default 1 (else the smallest seed present).
    pub simple_seed: u64,
    /// Sample rate of the plotted curves [Hz]. Default 10 Hz.
    pub sample_rate_hz: f64,
    /// Plot geometry.
    pub plots: plots::PlotParams,
}

impl Default for ReportParams {
    fn default() -> Self {
        Self {
            simple_map: "simple".into(),
            simple_seed: 1,
            sample_rate_hz: 10.0,
            plots: plots::PlotParams::default(),
        }
    }
}

/// Errors of `multicruise report`.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(
        "{dir} is not a folder: expected a suite output folder with runs/<map>_<traffic>_<protocol>_s<seed>/summary.json"
    )]
    NoDir { dir: PathBuf },
    #[error(
        "{dir}: no runs found: expected run folders {dir}/runs/<map>_<traffic>_<protocol>_s<seed>/ each with a summary.json (as written by `multicruise suite --out {dir}` or `multicruise run --out`)"
    )]
    NoRuns { dir: PathBuf },
    #[error("cannot read {file}: {source}")]
    Read {
        file: PathBuf,
        source: std::io::Error,
    },
    #[error("{file}: not the paper's results format (see data/paper_results.json): {source}")]
    Paper {
        file: String,
        source: serde_json::Error,
    },
    #[error("--plot-rate-hz {0}: must be a number between 0.1 and 100 Hz")]
    PlotRate(f64),
    #[error("cannot write {file}: {source}")]
    Write {
        file: PathBuf,
        source: std::io::Error,
    },
}

/// What [`write_report`] wrote.
#[derive(Debug, Clone)]
pub struct ReportOutcome {
    /// The report file.
    pub file: PathBuf,
    /// Run folders read, and how many of them failed (or had no readable summary).
    pub runs: usize,
    pub failed_runs: usize,
}

/// Writes the report of the suite folder `dir` to `out` (default `dir/report.html`), with the
/// paper's figures from `paper` (default: the built-in copy).
pub fn write_report(
    dir: &Path,
    paper: Option<&Path>,
    out: Option<PathBuf>,
    params: &ReportParams,
) -> Result<ReportOutcome, ReportError> {
    if !(0.1..=100.0).contains(&params.sample_rate_hz) {
        return Err(ReportError::PlotRate(params.sample_rate_hz));
    }
    let paper = match paper {
        Some(p) => paper::PaperResults::load(p)?,
        None => paper::PaperResults::bundled()?,
    };
    let data = data::load(dir)?;
    let html = html::render(&data, &paper, params);
    let file = out.unwrap_or_else(|| dir.join("report.html"));
    std::fs::write(&file, html).map_err(|source| ReportError::Write {
        file: file.clone(),
        source,
    })?;
    let failed_runs = data
        .runs
        .iter()
        .filter(|e| e.record.as_ref().map_or(true, |r| !r.ok()))
        .count();
    Ok(ReportOutcome {
        file,
        runs: data.runs.len(),
        failed_runs,
    })
}
