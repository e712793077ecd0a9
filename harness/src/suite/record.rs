//! `runs/<id>/record.json`: a finished run's record as the suite put it into results.json, with
//! its wall times, written beside the run's summary by `multicruise suite` and
//! `multicruise run-one`, so that `multicruise merge` can combine run folders made anywhere.
//!
//! ```text
//! { "record": { … one entry of results.json `runs` … }, "wall_time_s": S,
//!   "summary_wall_time_s": S|null }
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::child::Finished;
use super::error::SuiteError;
use super::results::{RunRecord, write_atomic};

/// The record's file name in a run folder.
pub const RECORD_FILE: &str = "record.json";

/// record.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredRecord {
    pub record: RunRecord,
    /// Wall time of the child process [s].
    pub wall_time_s: f64,
    /// The run's own wall time from summary.json [s].
    pub summary_wall_time_s: Option<f64>,
}

impl StoredRecord {
    /// Reads `run_dir/record.json`.
    pub fn read(run_dir: &Path) -> Result<Self, SuiteError> {
        let path = run_dir.join(RECORD_FILE);
        let text = std::fs::read_to_string(&path).map_err(|source| SuiteError::Read {
            path: path.clone(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|e| SuiteError::Parse {
            path,
            message: e.to_string(),
        })
    }
}

/// Writes `suite_dir/<record.dir>/record.json` for a run that was executed.
pub fn write(suite_dir: &Path, f: &Finished) -> Result<(), SuiteError> {
    let stored = StoredRecord {
        record: f.record.clone(),
        wall_time_s: f.wall_time_s,
        summary_wall_time_s: f.summary_wall_time_s,
    };
    let path = suite_dir.join(&f.record.dir).join(RECORD_FILE);
    let json = serde_json::to_string_pretty(&stored).map_err(|e| SuiteError::Parse {
        path: path.clone(),
        message: e.to_string(),
    })?;
    write_atomic(&path, (json + "\n").as_bytes())
}

/// Removes a stale record before a run is executed again.
pub fn remove(suite_dir: &Path, id: &str) {
    let _ = std::fs::remove_file(suite_dir.join("runs").join(id).join(RECORD_FILE));
}
