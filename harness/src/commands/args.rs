//! Arguments shared by several commands, and their conversion into the libraries' types.

use std::path::{Path, PathBuf};

use clap::Args;
use clap::builder::TypedValueParser as _;

use super::CliError;
use crate::fmu::{self, Backend, FmuError, Mapping};
use multicruise_planner::Protocol;

/// FMU selection shared by the commands.
#[derive(Debug, Args)]
pub struct FmuArgs {
    /// The vehicle FMU (FMI 2.0 or 3.0, Co-Simulation or Model Exchange). Default: the bundled VD&PT FMU (see
    /// `multicruise fmu path`).
    #[arg(long, value_name = "F.fmu")]
    pub fmu: Option<PathBuf>,
    /// Variable mapping TOML (harness signals → FMU variables, units, scales; format in
    /// harness/data/README.md). Default: the bundled FMU's mapping (harness/data/vdpt.map.toml).
    #[arg(long, value_name = "M.toml")]
    pub fmu_map: Option<PathBuf>,
    /// FMU runtime: native (in-process, the `fmi` crate) or fmpy (FMPy through embedded Python;
    /// bit-identical results).
    #[arg(long, value_parser = fmu::backend_value_parser(), default_value_t = Backend::Native)]
    pub backend: Backend,
}

impl FmuArgs {
    /// The FMU given, or the bundled one.
    pub fn fmu_path(&self) -> Result<PathBuf, CliError> {
        fmu_path(self.fmu.clone())
    }

    /// The mapping given, or the bundled FMU's.
    pub fn mapping(&self) -> Result<Mapping, CliError> {
        mapping(self.fmu_map.as_deref())
    }
}

/// The planner protocols on the command line: every [`Protocol::ALL`] by its name.
pub fn protocol_value_parser() -> impl clap::builder::TypedValueParser<Value = Protocol> {
    clap::builder::PossibleValuesParser::new(Protocol::ALL.map(Protocol::as_str)).map(|s| {
        s.parse::<Protocol>()
            .expect("a possible value is a protocol")
    })
}

/// `p`, or the bundled FMU.
pub fn fmu_path(p: Option<PathBuf>) -> Result<PathBuf, CliError> {
    match p {
        Some(p) => Ok(p),
        None => Ok(fmu::locate::bundled_fmu()?),
    }
}

/// The mapping in `p`, or the bundled FMU's.
pub fn mapping(p: Option<&Path>) -> Result<Mapping, CliError> {
    match p {
        Some(p) => Ok(Mapping::load(p).map_err(FmuError::from)?),
        None => Ok(fmu::bundled_mapping()),
    }
}
