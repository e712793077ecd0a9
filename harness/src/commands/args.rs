//! Arguments shared by several commands, and their conversion into the libraries' types.

use crate::traffic_window::TrafficWindowMode;
use std::path::{Path, PathBuf};

use clap::Args;
use clap::builder::TypedValueParser as _;

use super::CliError;
use crate::fmu::{self, Backend, FmuError, Mapping};
use crate::sim::params::RecordLevel;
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

/// The recording levels on the command line, by name.
pub fn record_value_parser() -> impl clap::builder::TypedValueParser<Value = RecordLevel> {
    clap::builder::PossibleValuesParser::new(RecordLevel::ALL.map(RecordLevel::as_str)).map(|s| {
        s.parse::<RecordLevel>()
            .expect("a possible value is a level")
    })
}

/// The traffic window values on the command line, by name.
pub fn traffic_window_value_parser()
-> impl clap::builder::TypedValueParser<Value = TrafficWindowMode> {
    clap::builder::PossibleValuesParser::new(TrafficWindowMode::ALL.map(TrafficWindowMode::as_str))
        .map(|s| {
            s.parse::<TrafficWindowMode>()
                .expect("a possible value is a mode")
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

/// Whether `fmu` (given with `--fmu`) is another file than the bundled FMU, whose fuel table
/// the bundled one is. `None` (no `--fmu`) is the bundled FMU.
fn is_foreign_fmu(fmu: Option<&Path>) -> bool {
    let Some(f) = fmu else { return false };
    let Ok(bundled) = fmu::locate::bundled_fmu() else {
        return true;
    };
    let canon = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_owned());
    canon(f) != canon(&bundled)
}

/// The warning for `--fmu` without `--fuel-table`: the planner would plan the foreign vehicle
/// with the bundled sedan's fuel table. `None` when there is nothing to warn about.
pub fn bundled_fuel_table_warning(
    fmu: Option<&Path>,
    fmu_map: Option<&Path>,
    fuel_table: Option<&Path>,
) -> Option<String> {
    if fuel_table.is_some() || !is_foreign_fmu(fmu) {
        return None;
    }
    let f = fmu.map_or_else(String::new, |p| p.display().to_string());
    let m = fmu_map.map_or_else(|| "M.toml".into(), |p| p.display().to_string());
    Some(format!(
        "multicruise: warning: --fmu {f} without --fuel-table: the planner plans this vehicle \
         with the bundled sedan's fuel table (summary.json records fuel_table \"{}\"). \
         Calibrate its own: `multicruise calibrate --fmu {f} --fmu-map {m} --out T.csv`, then \
         pass `--fuel-table T.csv`.",
        crate::scenario::BUNDLED_FUEL_TABLE_NAME
    ))
}
