//! `multicruise calibrate`: the planner's fuel table of a mapped FMU.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::args::FmuArgs;
use super::{CliError, progress};
use crate::calibrate::{CalibrationParams, calibrate};
use crate::fmu::{self, FmuError};

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    #[command(flatten)]
    pub fmu: FmuArgs,
    /// Output CSV.
    #[arg(long, value_name = "fuel_table.csv")]
    pub out: PathBuf,
}

/// Runs `multicruise calibrate`.
pub fn run(args: CalibrateArgs) -> Result<ExitCode, CliError> {
    let path = args.fmu.fmu_path()?;
    let mapping = args.fmu.mapping()?;
    let archive = fmu::FmuArchive::open(&path).map_err(FmuError::from)?;
    archive.runnable_interface().map_err(FmuError::from)?;
    let resolved = mapping
        .resolve(&archive.description, &path)
        .map_err(FmuError::from)?;
    let params = CalibrationParams::default();
    let bar = progress::bar(
        0,
        "{spinner} calibrate [{bar:40}] {pos}/{len} speeds ({eta} left)",
        String::new(),
    );
    let cal = calibrate(
        &archive,
        &resolved,
        args.fmu.backend,
        &params,
        &mut |done, total| {
            if let Some(b) = &bar {
                b.set_length(total as u64);
                b.set_position(done as u64);
            }
        },
    )?;
    progress::finish(bar);
    std::fs::write(&args.out, cal.to_csv(&params)).map_err(|source| CliError::Write {
        path: args.out.clone(),
        source,
    })?;
    println!(
        "fuel table {} x {} written to {} ({} saturated points)",
        cal.table.speeds_mps().len(),
        cal.table.accels_mps2().len(),
        args.out.display(),
        cal.saturated_points
    );
    Ok(ExitCode::SUCCESS)
}
