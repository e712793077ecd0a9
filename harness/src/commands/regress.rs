//! `multicruise regress`: the fuel-regression gate (rules in [`crate::regress`]).

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::CliError;
use crate::regress::{FuelMetric, RegressParams, check_threshold, compare_files, render_table};

/// Command-line arguments of `multicruise regress`.
#[derive(Debug, Args)]
pub struct RegressArgs {
    /// The baseline's results.json (from an earlier `multicruise suite`).
    #[arg(long, value_name = "OLD/results.json")]
    pub baseline: PathBuf,
    /// The suite folder to check (its results.json), or the results.json itself.
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// Largest allowed relative fuel increase per run [%].
    #[arg(long, default_value_t = RegressParams::default().fuel_tolerance_pct, value_name = "X")]
    pub tolerance_pct: f64,
    /// Largest allowed relative travel-time increase per run [%].
    #[arg(long, default_value_t = RegressParams::default().time_tolerance_pct, value_name = "X")]
    pub time_tolerance_pct: f64,
    /// Fuel figure compared: ke-corrected (fuel_g_ke_corrected) or raw (fuel_g).
    #[arg(long, value_enum, default_value_t = FuelMetricArg::KeCorrected)]
    pub fuel_metric: FuelMetricArg,
    /// Min-gap floor [m]: a run whose min gap falls below it regresses.
    #[arg(long, default_value_t = RegressParams::default().min_gap_floor_m, value_name = "M")]
    pub min_gap_floor_m: f64,
    /// Min-TTC floor [s]: a run whose min TTC falls below it regresses.
    #[arg(long, default_value_t = RegressParams::default().min_ttc_floor_s, value_name = "S")]
    pub min_ttc_floor_s: f64,
    /// Largest allowed relative drop of min gap / min TTC below their relevance limits [%].
    #[arg(long, default_value_t = RegressParams::default().safety_margin_pct, value_name = "X")]
    pub safety_margin_pct: f64,
    /// Largest plausible fuel drop per run [%]: a larger drop is flagged as a regression (a
    /// broken output, not an improvement).
    #[arg(long, default_value_t = RegressParams::default().max_fuel_drop_pct, value_name = "X")]
    pub max_fuel_drop_pct: f64,
    /// Accept results made with other inputs (FMU, mapping, fuel table, planner parameters,
    /// traffic presets, maps); without it such a change fails the gate.
    #[arg(long)]
    pub allow_input_change: bool,
    /// Write a JUnit XML report here (one testcase per run).
    #[arg(long, value_name = "FILE.xml")]
    pub junit: Option<PathBuf>,
}

/// The fuel figure on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FuelMetricArg {
    /// `fuel_g_ke_corrected` [g] (default).
    KeCorrected,
    /// `fuel_g` [g].
    Raw,
}

impl From<FuelMetricArg> for FuelMetric {
    fn from(m: FuelMetricArg) -> Self {
        match m {
            FuelMetricArg::KeCorrected => FuelMetric::KeCorrected,
            FuelMetricArg::Raw => FuelMetric::Raw,
        }
    }
}

impl RegressArgs {
    /// The thresholds, each checked to be a finite number ≥ 0.
    pub fn params(&self) -> Result<RegressParams, crate::regress::RegressError> {
        Ok(RegressParams {
            fuel_tolerance_pct: check_threshold("tolerance-pct", self.tolerance_pct)?,
            time_tolerance_pct: check_threshold("time-tolerance-pct", self.time_tolerance_pct)?,
            fuel_metric: self.fuel_metric.into(),
            min_gap_floor_m: check_threshold("min-gap-floor-m", self.min_gap_floor_m)?,
            min_ttc_floor_s: check_threshold("min-ttc-floor-s", self.min_ttc_floor_s)?,
            safety_margin_pct: check_threshold("safety-margin-pct", self.safety_margin_pct)?,
            max_fuel_drop_pct: check_threshold("max-fuel-drop-pct", self.max_fuel_drop_pct)?,
            allow_input_change: self.allow_input_change,
            ..RegressParams::default()
        })
    }
}

/// Runs `multicruise regress`: prints the table, writes the JUnit file; exit 1 if the gate
/// fails (an error, exit 2, when the results cannot be compared).
pub fn run(args: RegressArgs) -> Result<ExitCode, CliError> {
    let params = args.params()?;
    let c = compare_files(&args.baseline, &args.dir, &params)?;
    print!("{}", render_table(&c));
    let _ = std::io::stdout().flush();
    if let Some(path) = &args.junit {
        crate::regress::write_junit(&c, path)?;
    }
    Ok(if c.passes() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
