//! `multicruise run`: one scenario.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use multicruise_planner::Protocol;

use super::args::{
    FmuArgs, protocol_value_parser, record_value_parser, traffic_window_value_parser,
};
use super::{CliError, progress};
use crate::errors::error_chain;
use crate::scenario::{RunSummary, ScenarioSpec, run_scenario, write_summary};
use crate::sim::params::RecordLevel;
use crate::supervise;
use crate::traffic_window::TrafficWindowMode;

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
    /// Planner: multicruise (eco-lane selection over Eco-Cruise), lane-following (Eco-Cruise in
    /// the current lane) or lane-following-acc (a production-style ACC in the current lane).
    #[arg(long, value_parser = protocol_value_parser(), default_value_t = Protocol::MultiCruise)]
    pub protocol: Protocol,
    /// Seed of every random choice of the traffic.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Set the speed-oscillation amplitude of the map's unsteady scripted lead [m/s], 0 (a
    /// steady lead) to 10, e.g. 0, 2, 4 on maps/disturbed/simple_unsteady.toml. Only for maps
    /// whose [[scripted]] vehicle has `oscillation = { … }`. Default: as the map file says.
    #[arg(long, value_name = "A", value_parser = crate::lead_amplitude::parse)]
    pub lead_amplitude_mps: Option<crate::lead_amplitude::LeadAmplitude>,
    #[command(flatten)]
    pub fmu: FmuArgs,
    /// Planner fuel table CSV (from `multicruise calibrate`). Default: the bundled table, the
    /// bundled sedan's; with another `--fmu` a warning says so (summary.json: fuel_table
    /// "bundled (sedan: …)") and names the `multicruise calibrate` command that makes its own.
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
    /// What run.mcap records: minimal (ego state and FMU outputs at 1 Hz, plan every 5 s,
    /// events; no traffic or scene), default (ego at 5 Hz, plan and traffic near the ego every
    /// 5 s, 3D scene within 100 m at 2 Hz; under 5 MB per simulated hour on map A), full (every
    /// FMU step, every planner tick, all traffic at 1 Hz, scene at 10 Hz). summary.json is the
    /// same at every level.
    #[arg(long, value_name = "LEVEL", default_value_t = RecordLevel::Default, value_parser = record_value_parser())]
    pub record: RecordLevel,
    /// Traffic window: on = background traffic is simulated only from 500 m behind to 2000 m
    /// ahead of the ego (vehicles leave at the window's edges and are placed there at the
    /// preset's density; sources and on-ramps outside it do nothing; scripted vehicles always
    /// run), off = on the whole route. A windowed run says so in summary.json
    /// (`traffic_window`) and in its fingerprint, so suites never mix the two.
    #[arg(long, value_name = "on|off", default_value_t = TrafficWindowMode::Off, value_parser = traffic_window_value_parser())]
    pub traffic_window: TrafficWindowMode,
    /// Internal: run as the supervised worker process (see harness/src/supervise).
    #[arg(long, hide = true)]
    pub worker: bool,
}

impl RunArgs {
    /// The scenario of these arguments with the FMU `fmu` (paths as given; the worker makes
    /// them absolute).
    pub fn spec(&self, fmu: PathBuf) -> ScenarioSpec {
        let presets = self.traffic_presets.clone().unwrap_or_else(|| {
            self.map
                .parent()
                .unwrap_or_else(|| Path::new("."))
                .join("traffic.toml")
        });
        ScenarioSpec {
            map: self.map.clone(),
            traffic_presets: presets,
            traffic: self.traffic.clone(),
            protocol: self.protocol,
            seed: self.seed,
            lead_amplitude_mps: self.lead_amplitude_mps,
            traffic_window: self.traffic_window.window(),
            fmu,
            fmu_map: self.fmu.fmu_map.clone(),
            backend: self.fmu.backend,
            fuel_table: self.fuel_table.clone(),
            planner_params: self.planner_params.clone(),
            cosim: crate::sim::CoSimParams {
                record: self.record,
                ..Default::default()
            },
            out: self.out.clone(),
        }
    }

    /// The worker's command line: `run` with the same options into `out`, `--worker`. Paths
    /// as given: the worker runs in the same folder, and its summary names them as the user did.
    fn worker_args(&self, out: &Path) -> Vec<OsString> {
        let mut a: Vec<OsString> = vec!["run".into()];
        let mut push = |k: &str, v: OsString| {
            a.push(k.into());
            a.push(v);
        };
        push("--map", self.map.clone().into());
        push("--traffic", self.traffic.clone().into());
        if let Some(p) = &self.traffic_presets {
            push("--traffic-presets", p.clone().into());
        }
        push("--protocol", self.protocol.as_str().into());
        push("--seed", self.seed.to_string().into());
        if let Some(a) = self.lead_amplitude_mps {
            push("--lead-amplitude-mps", a.to_string().into());
        }
        if let Some(p) = &self.fmu.fmu {
            push("--fmu", p.clone().into());
        }
        if let Some(p) = &self.fmu.fmu_map {
            push("--fmu-map", p.clone().into());
        }
        push("--backend", self.fmu.backend.as_str().into());
        if let Some(p) = &self.fuel_table {
            push("--fuel-table", p.clone().into());
        }
        if let Some(p) = &self.planner_params {
            push("--planner-params", p.clone().into());
        }
        push("--out", out.into());
        push("--record", self.record.as_str().into());
        push("--traffic-window", self.traffic_window.as_str().into());
        a.push("--worker".into());
        a
    }

    /// The wall-clock limit: `--timeout-s` (0 = none) or the default from the route length.
    fn timeout_s(&self) -> Option<f64> {
        if let Some(t) = self.timeout_s {
            return (t > 0.0).then_some(t);
        }
        let p = supervise::SuperviseParams::default();
        let km = multicruise_world::Map::load(&self.map).map_or(0.0, |m| m.length_m() / 1000.0);
        Some(p.run_timeout_base_s + p.run_timeout_s_per_km * km)
    }
}

/// Runs `multicruise run`: the supervisor, or with `--worker` the run itself.
pub fn run(args: RunArgs) -> Result<ExitCode, CliError> {
    if args.worker {
        worker(args)
    } else {
        supervise_run(&args)
    }
}

/// The run itself, in the supervised worker process.
fn worker(args: RunArgs) -> Result<ExitCode, CliError> {
    supervise::become_worker(&args.out).map_err(|source| CliError::Write {
        path: args.out.clone(),
        source,
    })?;
    let spec = args.spec(args.fmu.fmu_path()?);
    let bar = progress::permille("run", args.map.display().to_string());
    let summary = run_scenario(&spec, &mut |s, total| {
        progress::set_fraction(&bar, s, total)
    })?;
    progress::finish(bar);
    println!(
        "{} {} {} seed {}: {} — fuel {:.1} g ({:.2} L/100 km), {:.0} m in {} s, {} lane changes, {} collisions, {} red lights run",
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
        summary.red_lights_run,
    );
    match summary.error {
        None => Ok(ExitCode::SUCCESS),
        Some(error) => Err(CliError::RunFailed {
            out: args.out,
            error,
        }),
    }
}

/// `multicruise run` as the supervisor (see [`crate::supervise`]): prepares the folder, runs
/// the worker, and if the worker could not write its summary, repairs run.mcap and writes a
/// failed summary naming the cause.
fn supervise_run(args: &RunArgs) -> Result<ExitCode, CliError> {
    if let Some(w) = super::args::bundled_fuel_table_warning(
        args.fmu.fmu.as_deref(),
        args.fmu.fmu_map.as_deref(),
        args.fuel_table.as_deref(),
    ) {
        eprintln!("{w}");
    }
    let (dir, mut lock) = supervise::prepare(&args.out, "run")?;
    let timeout = args.timeout_s();
    let spec = supervise::worker_spec(&dir, args.worker_args(&dir), timeout, &lock)?;
    let end = supervise::run_worker(&spec, &mut lock, "run")?;
    let at = supervise::beacon::read(&dir);
    supervise::clean_up(&dir);
    let summary_path = dir.join("summary.json");
    if summary_path.is_file() && !end.timed_out && !end.killed {
        // The worker finished its files and reported (stdout, stderr) by itself.
        return Ok(worker_exit_code(&end));
    }
    let (status, error) = supervise::cause::describe(&end, at, timeout);
    let mut summary = RunSummary::new(&args.spec(args.fmu.fmu.clone().unwrap_or_default()));
    summary.status = status.into();
    summary.fmu_map = args
        .fmu
        .fmu_map
        .as_deref()
        .and_then(crate::scenario::MappingFile::of);
    let at_s = at.map(|a| a.1).filter(|t| t.is_finite());
    match supervise::repair::repair(&dir.join("run.mcap"), &error, at_s) {
        Ok(s) => {
            summary.sim_time_s = at_s.unwrap_or(s.last_time_s);
            if let Ok(map) = multicruise_world::Map::load(&args.map) {
                summary.map = map.name.clone();
                summary.route_length_m = map.length_m();
                if let Some(st) = &s.last_ego_state {
                    let f = |k: &str| st.get(k).and_then(serde_json::Value::as_f64);
                    if let Some(sm) = f("s_m") {
                        summary.distance_m = sm - map.ego_start.s_m;
                    }
                    summary.end_speed_mps = f("v_mps").unwrap_or(0.0);
                }
                summary.start_speed_mps = map.ego_start.speed_mps;
            }
            summary.mcap_message_counts = s.counts;
            summary.error = Some(error.clone());
        }
        Err(e) => summary.error = Some(format!("{error}; {}", error_chain(&e))),
    }
    summary.wall_time_s = end.wall_time_s;
    write_summary(&summary_path, &summary)?;
    Err(CliError::RunFailed {
        out: dir,
        error: summary.error.unwrap_or(error),
    })
}

/// The exit status of a worker that reported by itself (its error is already printed).
pub fn worker_exit_code(end: &supervise::worker::WorkerEnd) -> ExitCode {
    match end.status.code() {
        Some(0) => ExitCode::SUCCESS,
        Some(c) => ExitCode::from(u8::try_from(c).unwrap_or(1)),
        None => ExitCode::FAILURE,
    }
}
