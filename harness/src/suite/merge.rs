//! `multicruise merge DIR…`: combines run folders made by any number of workers (shards of a
//! batch job, Ray tasks, several local suites) into one results.json / results.csv /
//! aggregates.csv.
//!
//! The first DIR holds the plan (`plan.json`); every other DIR that holds one must hold the
//! same plan (same fingerprint), else nothing is merged. For each planned run, the run folders
//! `DIR/runs/<id>/record.json` are looked at in the order the DIRs are given: a record whose
//! fingerprint is not the plan's (another input, another harness version) is refused and
//! reported; of the rest the first ok one is taken, else the first failed one; a run found
//! nowhere is missing. The chosen folders are copied into `OUT/runs/` (OUT = `--out`, default
//! the first DIR) unless already there.
//!
//! The merged results.json is what `multicruise suite` writes for the same plan, byte for byte
//! up to `timing`, whose fields mean here: `jobs` = the number of DIRs, `suite_wall_time_s` =
//! the merge's own time, `sum_run_wall_time_s` = Σ of the runs' recorded wall times,
//! `parallel_efficiency` = 0, `runs_executed` = runs merged, `runs_skipped` = 0.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::aggregate;
use super::error::SuiteError;
use super::plan_file::SuitePlan;
use super::record::{RECORD_FILE, StoredRecord};
use super::results::{self, Results, RunTiming, Timing};

/// A run folder that was not merged, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Refused {
    pub id: String,
    pub dir: PathBuf,
    pub reason: String,
}

/// What a merge found besides the results.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MergeReport {
    /// Planned runs found in no DIR.
    pub missing: Vec<String>,
    /// Run folders left out (wrong fingerprint, unreadable record).
    pub refused: Vec<Refused>,
}

fn same_dir(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// Copies the folder `src` to `dst` (replacing it) through a temporary sibling and a rename.
fn copy_run_dir(src: &Path, dst: &Path) -> Result<(), SuiteError> {
    let parent = dst.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(|source| SuiteError::Write {
        path: parent.to_owned(),
        source,
    })?;
    let tmp = tempfile::Builder::new()
        .prefix(".merge-")
        .tempdir_in(parent)
        .map_err(|source| SuiteError::Write {
            path: parent.to_owned(),
            source,
        })?;
    let rd = std::fs::read_dir(src).map_err(|source| SuiteError::Read {
        path: src.to_owned(),
        source,
    })?;
    for e in rd {
        let e = e.map_err(|source| SuiteError::Read {
            path: src.to_owned(),
            source,
        })?;
        if e.path().is_file() {
            let to = tmp.path().join(e.file_name());
            std::fs::copy(e.path(), &to)
                .map_err(|source| SuiteError::Write { path: to, source })?;
        }
    }
    if dst.exists() {
        std::fs::remove_dir_all(dst).map_err(|source| SuiteError::Write {
            path: dst.to_owned(),
            source,
        })?;
    }
    let kept = tmp.keep();
    std::fs::rename(&kept, dst).map_err(|source| SuiteError::Write {
        path: dst.to_owned(),
        source,
    })
}

/// Merges the run folders of `dirs` (the first holds the plan) into `out`; writes
/// results.json, results.csv and aggregates.csv there.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<(Results, MergeReport), SuiteError> {
    let started = Instant::now();
    let first = dirs.first().ok_or_else(|| SuiteError::NoPlan {
        path: PathBuf::from("plan.json"),
        source: std::io::Error::new(std::io::ErrorKind::NotFound, "no folder given"),
    })?;
    let plan = SuitePlan::read(first)?;
    for d in &dirs[1..] {
        if d.join(super::plan_file::PLAN_FILE).is_file() {
            let other = SuitePlan::read(d)?;
            if other.fingerprint != plan.fingerprint {
                return Err(SuiteError::PlanMismatch {
                    first: first.clone(),
                    first_fingerprint: plan.fingerprint.clone(),
                    other: d.clone(),
                    other_fingerprint: other.fingerprint,
                });
            }
        }
    }
    if !same_dir(first, out) {
        plan.write(out)?;
    }
    let mut report = MergeReport::default();
    let mut chosen: Vec<(StoredRecord, PathBuf)> = Vec::new();
    for entry in &plan.runs {
        let mut failed: Option<(StoredRecord, PathBuf)> = None;
        let mut ok: Option<(StoredRecord, PathBuf)> = None;
        for d in dirs {
            let run_dir = d.join("runs").join(&entry.id);
            if !run_dir.join(RECORD_FILE).is_file() {
                continue;
            }
            let stored = match StoredRecord::read(&run_dir) {
                Ok(s) => s,
                Err(e) => {
                    report.refused.push(Refused {
                        id: entry.id.clone(),
                        dir: run_dir,
                        reason: crate::errors::error_chain(&e),
                    });
                    continue;
                }
            };
            if stored.record.fingerprint != entry.fingerprint || stored.record.id != entry.id {
                report.refused.push(Refused {
                    id: entry.id.clone(),
                    dir: run_dir,
                    reason: format!(
                        "fingerprint {} of run `{}`, but the plan has {} for `{}`: made with other inputs",
                        stored.record.fingerprint, stored.record.id, entry.fingerprint, entry.id
                    ),
                });
                continue;
            }
            if stored.record.is_ok() {
                ok = Some((stored, run_dir));
                break;
            }
            failed.get_or_insert((stored, run_dir));
        }
        match ok.or(failed) {
            Some(c) => chosen.push(c),
            None => report.missing.push(entry.id.clone()),
        }
    }
    for (stored, src) in &chosen {
        let dst = out.join(&stored.record.dir);
        if !same_dir(src, &dst) {
            copy_run_dir(src, &dst)?;
        }
    }
    let runs: Vec<_> = chosen.iter().map(|(s, _)| s.record.clone()).collect();
    let results = Results {
        format: results::FORMAT.into(),
        format_version: results::FORMAT_VERSION,
        harness_version: env!("CARGO_PKG_VERSION").into(),
        inputs: plan.inputs.clone(),
        runs_planned: plan.runs.len(),
        complete: report.missing.is_empty(),
        failed_runs: runs.iter().filter(|r| !r.is_ok()).count(),
        aggregates: aggregate::aggregate(&runs),
        timing: Timing {
            jobs: dirs.len(),
            suite_wall_time_s: started.elapsed().as_secs_f64(),
            sum_run_wall_time_s: chosen.iter().map(|(s, _)| s.wall_time_s).sum(),
            parallel_efficiency: 0.0,
            runs_executed: chosen.len(),
            runs_skipped: 0,
            runs: chosen
                .iter()
                .map(|(s, _)| RunTiming {
                    id: s.record.id.clone(),
                    skipped: false,
                    wall_time_s: s.wall_time_s,
                    summary_wall_time_s: s.summary_wall_time_s,
                })
                .collect(),
        },
        runs,
    };
    results.write_all(out)?;
    Ok((results, report))
}
