//! The command line, on top of everything and imported by nothing: it owns every argument
//! struct, turns arguments into the libraries' plain specifications, shows progress, prints
//! an error once (`multicruise: error: …`) and returns the exit status.
//!
//! | command | module | library |
//! |---|---|---|
//! | `run` | [`run`] | [`crate::scenario`] over [`crate::sim`] |
//! | `suite` | [`suite`] | [`crate::suite`] |
//! | `plan`, `run-one`, `merge` | [`distributed`] | [`crate::suite::plan_file`], [`crate::suite::run_one`], [`crate::suite::merge`] |
//! | `report` | [`report`] | [`crate::report`] |
//! | `regress` | [`regress`] | [`crate::regress`] |
//! | `calibrate` | [`calibrate`] | [`crate::calibrate`] |
//! | `cycle` | [`cycle`] | [`crate::cycle`] |
//! | `fmu path / info / check` | [`fmu`] | [`crate::fmu`], [`crate::info`], [`crate::check`] |
//!
//! Exit status: 0 on success; 1 when a command fails (a failed run, failed suite runs, a
//! regression, a failed check); 2 when `regress` cannot compare and for usage errors (clap).

pub mod args;
pub mod calibrate;
pub mod cycle;
pub mod distributed;
pub mod fmu;
pub mod progress;
pub mod regress;
pub mod report;
pub mod run;
pub mod suite;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::cycle::CycleError;
use crate::errors::error_chain;
use crate::fmu::FmuError;
use crate::fmu::locate::LocateError;

/// MultiCruise vehicle-in-the-loop co-simulation harness.
#[derive(Debug, Parser)]
#[command(name = "multicruise", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one scenario: the ego with a planner and the vehicle FMU among scripted traffic on a map.
    ///
    /// The co-simulation master steps the FMU every 10 ms and traffic and planner every 100 ms
    /// until the ego's front bumper reaches the end of the route. Writes DIR/summary.json
    /// (fuel_g, fuel_l, l_per_100km, fuel_g_ke_corrected, travel_time_s, lane changes, safety
    /// figures, status "ok" or "failed" with the error) and DIR/run.mcap (/ego/state, /ego/plan,
    /// /ego/fmu, /traffic, /events, /scene as foxglove.SceneUpdate). A failed run still writes
    /// both, and the command then exits non-zero.
    Run(run::RunArgs),
    /// Run the paper's experiments: the simple scenario and Maps A–F × moderate/heavy × both
    /// protocols × seeds, in parallel, each run isolated in its own process.
    Suite(suite::SuiteArgs),
    /// Plan a suite without running anything: DIR/plan.json lists every run (id, inputs,
    /// fingerprint) and the content digests of the files it needs; DIR/inputs/ has a copy of
    /// each. Run it anywhere with `run-one`, `suite --shard` or `python -m multicruise_ray`.
    Plan(distributed::PlanArgs),
    /// Execute one run of a plan into ROOT/runs/ID/ (ROOT: --out-root, default the plan folder),
    /// as `suite` would; `--check` checks that this machine has everything the plan needs.
    RunOne(distributed::RunOneArgs),
    /// Combine run folders of one plan (from any number of workers) into results.json,
    /// results.csv and aggregates.csv; refuses runs whose fingerprint does not match the plan and
    /// reports missing and failed runs (exit 1).
    Merge(distributed::MergeArgs),
    /// Write DIR/report.html: a self-contained validation report of a suite's results.
    Report(report::ReportArgs),
    /// Compare a suite's results against a baseline results.json: exit 1 if any run's fuel got
    /// worse than the tolerance or any safety figure regressed, 2 if they cannot be compared.
    Regress(regress::RegressArgs),
    /// Measure the planner's fuel table F(v, a) [g/s] on a mapped FMU.
    ///
    /// Holds each speed of the grid (0–45 m/s by 1 m/s) on a road grade asin(a/g) for each
    /// equivalent acceleration a (−4…+3 m/s² by 0.25 m/s²), settles 4 s and measures the fuel
    /// burnt over 2 s; the v = 0 row is a launch from rest. Writes the CSV the planner loads
    /// (`speed_mps,accel_mps2,fuel_rate_gps`). The bundled table harness/data/fuel_table_vdpt.csv
    /// is this command's output on the bundled FMU.
    Calibrate(calibrate::CalibrateArgs),
    /// Drive a speed trace through the vehicle FMU and report fuel economy.
    ///
    /// The speed-following driver commands a_cmd(t) = dv_ref/dt + 1.0 s⁻¹·(v_ref(t) − v(t))
    /// (dv_ref/dt: central difference of the linearly interpolated trace) at a 10 ms
    /// communication step; the FMU's initial_speed parameter (if mapped) is set to the trace's
    /// first speed. Pedal-input FMUs (mapping interface = "pedal") get the harness's pedal
    /// driver. Writes DIR/summary.json (fuel_g, fuel_l at 0.745 kg/L, l_per_100km, mpg in US
    /// gallons, distance_m, speed errors in m/s, time outside the EPA ±2 mph / ±1 s band, warm
    /// idle fuel rate in g/s and L/h, …) and DIR/trace.csv (every mapped signal at every step,
    /// SI units in the column names, plus the reference speed).
    Cycle(cycle::CycleArgs),
    /// Inspect FMUs: where the bundled one is, what an FMU contains, whether it is usable.
    #[command(subcommand)]
    Fmu(fmu::FmuCommand),
}

/// Errors at the command-line layer: every library's error, printed once by [`main`].
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Fmu(#[from] FmuError),
    #[error(transparent)]
    Cycle(#[from] CycleError),
    #[error(transparent)]
    Locate(#[from] LocateError),
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    #[error(transparent)]
    Calibrate(#[from] crate::calibrate::CalibrateError),
    #[error(transparent)]
    Suite(#[from] crate::suite::SuiteError),
    #[error(transparent)]
    Report(#[from] crate::report::ReportError),
    #[error(transparent)]
    Regress(#[from] crate::regress::RegressError),
    #[error(transparent)]
    Supervise(#[from] crate::supervise::SuperviseError),
    #[error(
        "run failed (status, error and the figures of what ran are in {out}/summary.json): {error}"
    )]
    RunFailed { out: PathBuf, error: String },
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("fmu check: {failed} of {total} checks failed for {path}")]
    CheckFailed {
        failed: usize,
        total: usize,
        path: PathBuf,
    },
}

impl CliError {
    /// The exit status this error ends the process with.
    pub fn exit_code(&self) -> ExitCode {
        match self {
            // `regress`: the results cannot be compared.
            CliError::Regress(_) => ExitCode::from(2),
            _ => ExitCode::FAILURE,
        }
    }
}

/// Runs a parsed command line; `Ok` carries the status of a command that ended without an
/// error but must not exit 0 (a regression found by `regress`).
pub fn run(cli: Cli) -> Result<ExitCode, CliError> {
    match cli.command {
        Command::Run(args) => run::run(args),
        Command::Suite(args) => suite::run(args),
        Command::Plan(args) => distributed::plan(args),
        Command::RunOne(args) => distributed::run_one(args),
        Command::Merge(args) => distributed::merge(args),
        Command::Report(args) => report::run(args),
        Command::Regress(args) => regress::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Cycle(args) => cycle::run(args),
        Command::Fmu(cmd) => fmu::run(cmd),
    }
}

/// A usage error in the program's one error format: `multicruise: error: …` with clap's
/// explanation and usage after it; exit status 2. Help and version requests print as usual.
fn usage_error(e: clap::Error) -> ExitCode {
    if !e.use_stderr() {
        let _ = e.print();
        return ExitCode::SUCCESS;
    }
    let text = e.render().to_string();
    let text = text.trim_end();
    let body = text.strip_prefix("error: ").unwrap_or(text);
    let body = negative_value_hint(body);
    eprintln!("multicruise: error: {body}");
    ExitCode::from(2)
}

/// clap reads `--seeds -3` as a flag `-3` and suggests `-- -3`: say what the user meant.
fn negative_value_hint(body: &str) -> String {
    let first = body.lines().next().unwrap_or_default();
    let negative = first
        .strip_prefix("unexpected argument '-")
        .is_some_and(|rest| rest.starts_with(|c: char| c.is_ascii_digit() || c == '.'));
    if !negative {
        return body.to_owned();
    }
    let value = first.split('\'').nth(1).unwrap_or_default();
    let rest: Vec<&str> = body
        .lines()
        .skip(1)
        .filter(|l| !l.trim_start().starts_with("tip:"))
        .collect();
    format!(
        "negative value '{value}': every count, time, distance and tolerance option takes a \
         value ≥ 0 (see --help){}",
        rest.join("\n").trim_end().replace("\n\n\n", "\n\n")
    )
}

/// The whole program: parse, run, print an error once.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage_error(e),
    };
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("multicruise: error: {}", error_chain(&e));
            e.exit_code()
        }
    }
}
