//! The command line: `multicruise run`, `calibrate`, `cycle` and `fmu path|info|check`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand};

use crate::cycle::CycleError;
use crate::fmu::locate::LocateError;
use crate::fmu::{self, Backend, FmuError, Mapping};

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
    Run(RunArgs),
    /// Run the paper's experiments: the simple scenario and Maps A–F × moderate/heavy × both
    /// protocols × seeds, in parallel, each run isolated in its own process.
    Suite(crate::suite::SuiteArgs),
    /// Write DIR/report.html: a self-contained validation report of a suite's results.
    Report(crate::report::ReportArgs),
    /// Compare a suite's results against a baseline results.json: exit 1 if any run's fuel got
    /// worse than the tolerance or any safety figure regressed.
    Regress(crate::regress::RegressArgs),
    /// Measure the planner's fuel table F(v, a) [g/s] on a mapped FMU.
    ///
    /// Holds each speed of the grid (0–45 m/s by 1 m/s) on a road grade asin(a/g) for each
    /// equivalent acceleration a (−4…+3 m/s² by 0.25 m/s²), settles 4 s and measures the fuel
    /// burnt over 2 s; the v = 0 row is a launch from rest. Writes the CSV the planner loads
    /// (`speed_mps,accel_mps2,fuel_rate_gps`). The bundled table harness/data/fuel_table_vdpt.csv
    /// is this command's output on the bundled FMU.
    Calibrate(CalibrateArgs),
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
    Cycle(CycleArgs),
    /// Inspect FMUs: where the bundled one is, what an FMU contains, whether it is usable.
    #[command(subcommand)]
    Fmu(FmuCommand),
}

/// FMU selection shared by the commands.
#[derive(Debug, Args)]
pub struct FmuArgs {
    /// The vehicle FMU (FMI 2.0 Co-Simulation). Default: the bundled VD&PT FMU (see
    /// `multicruise fmu path`).
    #[arg(long, value_name = "F.fmu")]
    pub fmu: Option<PathBuf>,
    /// Variable mapping TOML (harness signals → FMU variables, units, scales; format in
    /// harness/data/README.md). Default: the bundled FMU's mapping (harness/data/vdpt.map.toml).
    #[arg(long, value_name = "M.toml")]
    pub fmu_map: Option<PathBuf>,
    /// FMU runtime: native (in-process, the `fmi` crate) or fmpy (FMPy through embedded Python;
    /// bit-identical results).
    #[arg(long, value_enum, default_value_t = Backend::Native)]
    pub backend: Backend,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Map file (TOML; format in maps/README.md), e.g. maps/simple.toml.
    #[arg(long, value_name = "MAP.toml")]
    pub map: PathBuf,
    /// Traffic preset name from the presets file (moderate: 100 m per vehicle per lane on the
    /// highway; heavy: 50 m). Ignored on maps without background traffic.
    #[arg(long, default_value = "moderate")]
    pub traffic: String,
    /// Traffic presets file. Default: traffic.toml beside the map.
    #[arg(long, value_name = "T.toml")]
    pub traffic_presets: Option<PathBuf>,
    /// Planner: multicruise (eco-lane selection) or lane-following (the baseline).
    #[arg(long, value_enum, default_value_t = ProtocolArg::Multicruise)]
    pub protocol: ProtocolArg,
    /// Seed of every random choice of the traffic.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[command(flatten)]
    pub fmu: FmuArgs,
    /// Planner fuel table CSV (from `multicruise calibrate`). Default: the bundled table.
    #[arg(long, value_name = "F.csv")]
    pub fuel_table: Option<PathBuf>,
    /// Planner parameter overrides (TOML, any subset of the planner's parameters, e.g.
    /// `[lane_selection]\ncost_threshold_g = 1e9`).
    #[arg(long, value_name = "P.toml")]
    pub planner_params: Option<PathBuf>,
    /// Output folder (created, locked while the run writes): summary.json and run.mcap.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Wall-clock limit [s]; a run still going then (a hung FMU) is killed and fails with a
    /// finished MCAP and summary. 0 = none. Default: 300 s + 60 s per km of route.
    #[arg(long, value_name = "S")]
    pub timeout_s: Option<f64>,
    /// Internal: run as the supervised worker process (see harness/src/supervise).
    #[arg(long, hide = true)]
    pub worker: bool,
}

/// The planner protocol on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ProtocolArg {
    Multicruise,
    LaneFollowing,
}

impl From<ProtocolArg> for multicruise_planner::Protocol {
    fn from(p: ProtocolArg) -> Self {
        match p {
            ProtocolArg::Multicruise => multicruise_planner::Protocol::MultiCruise,
            ProtocolArg::LaneFollowing => multicruise_planner::Protocol::LaneFollowing,
        }
    }
}

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    #[command(flatten)]
    pub fmu: FmuArgs,
    /// Output CSV.
    #[arg(long, value_name = "fuel_table.csv")]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct CycleArgs {
    /// Speed trace CSV with header `time_s,speed_mps` (s, m/s), e.g. data/cycles/udds.csv.
    #[arg(long, value_name = "T.csv")]
    pub trace: PathBuf,
    #[command(flatten)]
    pub fmu: FmuArgs,
    /// Output folder (created, locked while the cycle writes): summary.json and trace.csv.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Wall-clock limit [s]; a cycle still going then (a hung FMU) is killed and fails. 0 =
    /// none. Default: 300 s + 1 s per simulated second of the trace.
    #[arg(long, value_name = "S")]
    pub timeout_s: Option<f64>,
    /// Internal: run as the supervised worker process (see harness/src/supervise).
    #[arg(long, hide = true)]
    pub worker: bool,
}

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

/// Errors at the command-line layer.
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
    #[error("run failed ({out}/summary.json has the figures up to the failure): {error}")]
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

/// `e` and its sources on one line, each once.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        let m = c.to_string();
        if !s.contains(&m) {
            s.push_str(": ");
            s.push_str(&m);
        }
        cur = c.source();
    }
    s.replace('\n', " ")
}

fn fmu_path(p: Option<PathBuf>) -> Result<PathBuf, CliError> {
    match p {
        Some(p) => Ok(p),
        None => Ok(fmu::locate::bundled_fmu()?),
    }
}

fn mapping(p: Option<&Path>) -> Result<Mapping, CliError> {
    match p {
        Some(p) => Ok(Mapping::load(p).map_err(FmuError::from)?),
        None => Ok(Mapping::bundled()),
    }
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Run(args) if args.worker => run_scenario(args),
        Command::Run(args) => crate::supervise::run::supervise(&args),
        Command::Suite(args) => Ok(crate::suite::main(args)?),
        Command::Report(args) => Ok(crate::report::main(args)?),
        Command::Regress(args) => Ok(crate::regress::main(args)?),
        Command::Calibrate(args) => calibrate(args),
        Command::Cycle(args) if args.worker => crate::supervise::cycle::worker(args),
        Command::Cycle(args) => crate::supervise::cycle::supervise(&args),
        Command::Fmu(FmuCommand::Path) => {
            println!("{}", fmu::locate::bundled_fmu()?.display());
            Ok(())
        }
        Command::Fmu(FmuCommand::Info { fmu }) => {
            let path = fmu_path(fmu)?;
            let archive = fmu::FmuArchive::open(&path)?;
            print!("{}", crate::info::render(&archive));
            Ok(())
        }
        Command::Fmu(FmuCommand::Check { fmu, fmu_map }) => {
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
            Ok(())
        }
    }
}

fn progress_bar(len: u64, template: &str, msg: String) -> Option<indicatif::ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new(len);
        bar.set_style(
            indicatif::ProgressStyle::with_template(template)
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar.set_message(msg);
        bar
    })
}

fn run_scenario(args: RunArgs) -> Result<(), CliError> {
    crate::supervise::become_worker(&args.out).map_err(|source| CliError::Write {
        path: args.out.clone(),
        source,
    })?;
    let spec = crate::supervise::run::spec_of(&args, fmu_path(args.fmu.fmu.clone())?);
    let bar = progress_bar(
        1000,
        "{spinner} run {msg} [{bar:40}] {percent}% ({elapsed} / {eta} left)",
        args.map.display().to_string(),
    );
    let summary = crate::scenario::run_scenario(&spec, &mut |s, total| {
        if let Some(b) = &bar {
            b.set_position((1000.0 * s / total.max(1.0)).clamp(0.0, 1000.0) as u64);
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    println!(
        "{} {} {} seed {}: {} — fuel {:.1} g ({:.2} L/100 km), {:.0} m in {} s, {} lane changes, {} collisions",
        summary.map,
        summary.traffic,
        summary.protocol,
        summary.seed,
        summary.status,
        summary.fuel_g,
        summary.l_per_100km,
        summary.distance_m,
        summary
            .travel_time_s
            .map_or("—".into(), |t| format!("{t:.1}")),
        summary.lane_changes,
        summary.collisions,
    );
    match summary.error {
        None => Ok(()),
        Some(error) => Err(CliError::RunFailed {
            out: args.out,
            error,
        }),
    }
}

fn calibrate(args: CalibrateArgs) -> Result<(), CliError> {
    let path = fmu_path(args.fmu.fmu)?;
    let mapping = mapping(args.fmu.fmu_map.as_deref())?;
    let archive = fmu::FmuArchive::open(&path)?;
    archive.require_cosimulation_binary()?;
    let resolved = mapping
        .resolve(&archive.description, &path)
        .map_err(FmuError::from)?;
    let params = crate::calibrate::CalibrationParams::default();
    let bar = progress_bar(
        0,
        "{spinner} calibrate [{bar:40}] {pos}/{len} speeds ({eta} left)",
        String::new(),
    );
    let cal = crate::calibrate::calibrate(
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
    if let Some(b) = bar {
        b.finish_and_clear();
    }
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
    Ok(())
}
