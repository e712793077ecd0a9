//! `multicruise fmu path | info | check`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Subcommand;

use super::CliError;
use super::args::{fmu_path, mapping};
use crate::fmu::{self, FmuError};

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
    /// Validate an FMU (and its mapping, when given), one line per check (ok, WARN, FAIL,
    /// skip); non-zero exit only if an error (FAIL) is found.
    ///
    /// Errors (cannot run): the archive (zip-slip, links, sizes), the model description, the
    /// interface and a binary for this platform, the mapping against the model description, a
    /// 2 s smoke run on both backends that must give finite, bit-identical outputs that pass the run's plausibility checks (fuel rate ≥ 0, distance consistent with speed, …). Warnings
    /// (runs, not strictly conformant): FMPy's validate_fmu problems, a missing
    /// ModelStructure/InitialUnknowns, FMPy reading other variables than the runtime.
    Check {
        /// The FMU. Default: the bundled one.
        fmu: Option<PathBuf>,
        /// Variable mapping TOML to check. Default: none for a given FMU (the mapping check is
        /// skipped), the built-in mapping for the bundled FMU.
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
            let archive = fmu::FmuArchive::open(&path).map_err(FmuError::from)?;
            print!("{}", crate::info::render(&archive));
        }
        FmuCommand::Check { fmu, fmu_map } => {
            // The built-in mapping only for the bundled FMU; a foreign FMU needs --fmu-map.
            let bundled = fmu.is_none();
            let path = fmu_path(fmu)?;
            let mapping = match fmu_map {
                Some(p) => Some(mapping(Some(&p))?),
                None => bundled.then(fmu::bundled_mapping),
            };
            let report = crate::check::check(&path, mapping.as_ref());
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
