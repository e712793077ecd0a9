//! `multicruise run`: one scenario.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;

use super::args::{FmuArgs, ProtocolArg};
use super::{CliError, progress};
use crate::scenario::{ScenarioSpec, run_scenario};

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
    /// Output folder (created): summary.json and run.mcap.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Runs `multicruise run`.
pub fn run(args: RunArgs) -> Result<ExitCode, CliError> {
    let presets = args.traffic_presets.clone().unwrap_or_else(|| {
        args.map
            .parent()
            .unwrap_or_else(|| Path::new("."))
            .join("traffic.toml")
    });
    let spec = ScenarioSpec {
        map: args.map.clone(),
        traffic_presets: presets,
        traffic: args.traffic.clone(),
        protocol: args.protocol.into(),
        seed: args.seed,
        fmu: args.fmu.fmu_path()?,
        fmu_map: args.fmu.fmu_map,
        backend: args.fmu.backend,
        fuel_table: args.fuel_table,
        planner_params: args.planner_params,
        cosim: crate::sim::CoSimParams::default(),
        out: args.out.clone(),
    };
    let bar = progress::permille("run", args.map.display().to_string());
    let summary = run_scenario(&spec, &mut |s, total| {
        progress::set_fraction(&bar, s, total)
    })?;
    progress::finish(bar);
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
        None => Ok(ExitCode::SUCCESS),
        Some(error) => Err(CliError::RunFailed {
            out: args.out,
            error,
        }),
    }
}
