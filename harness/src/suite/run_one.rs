//! `multicruise run-one PLAN_DIR ID`: one run of a plan, on whichever machine has the plan
//! folder (or the files it names), into `ROOT/runs/ID/` (ROOT = `--out-root`, default the
//! plan folder): summary.json, run.mcap, run.log, suite_inputs.json and record.json, exactly
//! as `multicruise suite` makes them. The run's fingerprint is the plan's; the files are found
//! by content digest as [`super::plan_file`] describes. `--check` only checks that this machine
//! can run the plan: every file found with the right digest, and the venv for the `fmpy`
//! backend.

use std::path::{Path, PathBuf};

use super::child::{self, Finished};
use super::error::SuiteError;
use super::plan_file::SuitePlan;
use super::record;

/// Executes run `id` of the plan in `plan_dir` into `out_root/runs/<id>` (`None`: the plan
/// folder). A run that fails is an `Ok` whose record says so; `Err` means it could not start.
pub fn run_one(plan_dir: &Path, id: &str, out_root: Option<&Path>) -> Result<Finished, SuiteError> {
    let plan = SuitePlan::read(plan_dir)?;
    let entry = plan.entry(id, plan_dir)?;
    let exe = std::env::current_exe().map_err(SuiteError::CurrentExe)?;
    let (cmd, run) = plan.localise(plan_dir, entry, exe)?;
    let root = out_root.unwrap_or(plan_dir);
    record::remove(root, id);
    let f = child::execute(&cmd, root, &run, &entry.inputs);
    record::write(root, &f)?;
    Ok(f)
}

/// What this machine would use for the plan in `plan_dir`: every file, and the venv if the
/// backend is `fmpy`. Fails with the first thing missing.
pub fn check(plan_dir: &Path) -> Result<(SuitePlan, Vec<PathBuf>), SuiteError> {
    let plan = SuitePlan::read(plan_dir)?;
    let mut found = plan.check_files(plan_dir)?;
    if plan.inputs.fmu.backend == crate::fmu::Backend::Fmpy.as_str() {
        let venv = crate::fmu::venv::find_venv().map_err(|e| SuiteError::Venv {
            message: crate::errors::error_chain(&e),
        })?;
        found.push(venv);
    }
    Ok((plan, found))
}
