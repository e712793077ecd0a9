//! The suite beyond one machine: `multicruise plan` (write the plan, run nothing),
//! `multicruise run-one` (one run of a plan, on any worker) and `multicruise merge` (combine
//! run folders). `multicruise suite --shard K/N` is the fourth piece ([`super::suite`]).
//! Formats: [`crate::suite::plan_file`], [`crate::suite::record`], [`crate::suite::merge`].

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::CliError;
use super::suite::{SuitePlanArgs, print_summary};
use crate::suite::SuiteError;

/// Command-line arguments of `multicruise plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    #[command(flatten)]
    pub plan: SuitePlanArgs,
    /// Plan folder: plan.json, inputs/<digest>/<file> (a copy of every input), runs/ (empty).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Command-line arguments of `multicruise run-one`.
#[derive(Debug, Args)]
pub struct RunOneArgs {
    /// Plan folder (plan.json), made by `multicruise plan` or `multicruise suite`.
    #[arg(value_name = "PLAN_DIR")]
    pub plan_dir: PathBuf,
    /// Run id, `<map>_<traffic>_<protocol>_s<seed>` (see plan.json `runs[].id`). Not with
    /// --check or --list.
    #[arg(value_name = "ID", required_unless_present_any = ["check", "list"])]
    pub id: Option<String>,
    /// Folder the run goes into as ROOT/runs/ID/. Default: the plan folder.
    #[arg(long, value_name = "ROOT")]
    pub out_root: Option<PathBuf>,
    /// Run nothing: check that this machine has every file of the plan (by content digest) and,
    /// for the fmpy backend, the venv; print what it would use.
    #[arg(long, conflicts_with_all = ["list", "id"])]
    pub check: bool,
    /// Run nothing: print the plan's run ids, one a line.
    #[arg(long, conflicts_with = "id")]
    pub list: bool,
}

/// Command-line arguments of `multicruise merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Folders with runs/<id>/ to combine; the first holds the plan (plan.json). Runs whose
    /// fingerprint is not the plan's are refused.
    #[arg(value_name = "DIR", required = true, num_args = 1..)]
    pub dirs: Vec<PathBuf>,
    /// Where results.json, results.csv, aggregates.csv and the runs go. Default: the first DIR.
    #[arg(long, value_name = "OUT")]
    pub out: Option<PathBuf>,
}

/// `multicruise plan`.
pub fn plan(args: PlanArgs) -> Result<ExitCode, CliError> {
    let plan = crate::suite::write_plan(&args.plan.spec(None, None, &args.out))?;
    println!(
        "plan: {} runs, {} input files copied, fingerprint {}: {}",
        plan.runs.len(),
        plan.files.len(),
        plan.fingerprint,
        args.out.join(crate::suite::plan_file::PLAN_FILE).display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `multicruise run-one`: exits 1 if the run failed (its record says why).
pub fn run_one(args: RunOneArgs) -> Result<ExitCode, CliError> {
    if args.list {
        let plan = crate::suite::SuitePlan::read(&args.plan_dir)?;
        let mut out = std::io::stdout().lock();
        for r in &plan.runs {
            let _ = writeln!(out, "{}", r.id);
        }
        return Ok(ExitCode::SUCCESS);
    }
    if args.check {
        let (plan, found) = crate::suite::run_one::check(&args.plan_dir)?;
        for f in &found {
            println!("found {}", f.display());
        }
        println!(
            "ok: this machine can run the {} runs of plan {}",
            plan.runs.len(),
            plan.fingerprint
        );
        return Ok(ExitCode::SUCCESS);
    }
    let id = args.id.unwrap_or_default();
    let f = crate::suite::run_one(&args.plan_dir, &id, args.out_root.as_deref())?;
    let root = args.out_root.unwrap_or(args.plan_dir);
    let dir = root.join(&f.record.dir);
    if f.record.is_ok() {
        println!("{id}: ok ({:.1} s wall): {}", f.wall_time_s, dir.display());
        Ok(ExitCode::SUCCESS)
    } else {
        Err(SuiteError::RunsFailed {
            failed: 1,
            total: 1,
            results: dir.join(crate::suite::record::RECORD_FILE),
        }
        .into())
    }
}

/// `multicruise merge`: exits 1 if a planned run is missing or failed, after writing.
pub fn merge(args: MergeArgs) -> Result<ExitCode, CliError> {
    let out = args.out.clone().unwrap_or_else(|| args.dirs[0].clone());
    let (results, report) = crate::suite::merge(&args.dirs, &out)?;
    for r in &report.refused {
        eprintln!("REFUSED {} ({}): {}", r.id, r.dir.display(), r.reason);
    }
    print_summary(&results, &out);
    if !report.missing.is_empty() {
        return Err(SuiteError::Incomplete {
            missing: report.missing.len(),
            failed: results.failed_runs,
            total: results.runs_planned,
            ids: report.missing.join(", "),
            results: out.join("results.json"),
        }
        .into());
    }
    if results.failed_runs > 0 {
        return Err(SuiteError::RunsFailed {
            failed: results.failed_runs,
            total: results.runs.len(),
            results: out.join("results.json"),
        }
        .into());
    }
    Ok(ExitCode::SUCCESS)
}
