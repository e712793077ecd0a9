//! `multicruise fmu path | info | check`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Subcommand;

use super::CliError;
use super::args::{fmu_path, mapping};
use crate::fmu;

#[derive(Debug, Subcommand)]
pub enum FmuCommand {
    /// Print the path of the bundled, packaged VD&PT FMU.
    ///
    /// Order: $MULTICRUISE_FMU; <exe dir>/../fmu/vdpt.fmu (target/fmu/vdpt.fmu beside
    /// target/release/multicruise); target/fmu/vdpt.fmu upward from the current folder.
    /// Made by scripts/package-fmu.
    Path,
    /// List an FMU's FMI version, model name, GUID, interfaces, platforms and variables
    /// (causality, variability, type, unit, start).
    Info {
        /// The FMU. Default: the bundled one.
        fmu: Option<PathBuf>,
    },
    /// Validate an FMU and its mapping, one line per check; non-zero exit if any fails.
    ///
    /// Checks: the archive (zip-slip, links, sizes), the model description, a binary for this
    /// platform, FMPy's validate_fmu, FMPy and the harness reading the same value references,
    /// the mapping against the model description, and a 2 s smoke run on both backends that must
    /// give finite, bit-identical outputs.
    Check {
        /// The FMU. Default: the bundled one.
        fmu: Option<PathBuf>,
        /// Variable mapping TOML. Default: the bundled FMU's mapping.
        #[arg(long, value_name = "M.toml")]
        fmu_map: Option<PathBuf>,
    },
}

/// Runs `multicruise fmu …`.
pub fn run(cmd: FmuCommand) -> Result<ExitCode, CliError> {
    match cmd {
        FmuCommand::Path => {
            println!("{}", fmu::locate::bundled_fmu()?.display());
        }
        FmuCommand::Info { fmu } => {
            let path = fmu_path(fmu)?;
            let archive = fmu::FmuArchive::open(&path)?;
            print!("{}", crate::info::render(&archive));
        }
        FmuCommand::Check { fmu, fmu_map } => {
            let path = fmu_path(fmu)?;
            let mapping = mapping(fmu_map.as_deref())?;
            let report = crate::check::check(&path, &mapping);
            for line in &report.lines {
                println!("{line}");
            }
            if report.failed > 0 {
                return Err(CliError::CheckFailed {
                    failed: report.failed,
                    total: report.lines.len(),
                    path,
                });
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
