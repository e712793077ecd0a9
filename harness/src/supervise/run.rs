//! The supervisor of `multicruise run` (see the [module design](super)).

use std::ffi::OsString;
use std::path::Path;

use crate::cli::{CliError, ProtocolArg, RunArgs};
use crate::scenario::{RunSummary, ScenarioSpec};

/// The scenario of `args` (paths as given; the worker makes them absolute).
pub fn spec_of(args: &RunArgs, fmu: std::path::PathBuf) -> ScenarioSpec {
    let presets = args.traffic_presets.clone().unwrap_or_else(|| {
        args.map
            .parent()
            .unwrap_or_else(|| Path::new("."))
            .join("traffic.toml")
    });
    ScenarioSpec {
        map: args.map.clone(),
        traffic_presets: presets,
        traffic: args.traffic.clone(),
        protocol: args.protocol.into(),
        seed: args.seed,
        fmu,
        fmu_map: args.fmu.fmu_map.clone(),
        backend: args.fmu.backend,
        fuel_table: args.fuel_table.clone(),
        planner_params: args.planner_params.clone(),
        cosim: crate::sim::CoSimParams::default(),
        out: args.out.clone(),
    }
}

/// The worker's command line: `run` with the same options, absolute paths, `--worker`.
fn worker_args(args: &RunArgs, out: &Path) -> Vec<OsString> {
    // Paths as given (the worker runs in the same folder and makes them absolute itself, but
    // its summary names them as the user did).
    let abs = |p: &Path| p.to_owned();
    let mut a: Vec<OsString> = vec!["run".into()];
    let mut push = |k: &str, v: OsString| {
        a.push(k.into());
        a.push(v);
    };
    push("--map", abs(&args.map).into());
    push("--traffic", args.traffic.clone().into());
    if let Some(p) = &args.traffic_presets {
        push("--traffic-presets", abs(p).into());
    }
    let protocol = match args.protocol {
        ProtocolArg::Multicruise => "multicruise",
        ProtocolArg::LaneFollowing => "lane-following",
    };
    push("--protocol", protocol.into());
    push("--seed", args.seed.to_string().into());
    if let Some(p) = &args.fmu.fmu {
        push("--fmu", abs(p).into());
    }
    if let Some(p) = &args.fmu.fmu_map {
        push("--fmu-map", abs(p).into());
    }
    push("--backend", args.fmu.backend.as_str().into());
    if let Some(p) = &args.fuel_table {
        push("--fuel-table", abs(p).into());
    }
    if let Some(p) = &args.planner_params {
        push("--planner-params", abs(p).into());
    }
    push("--out", out.into());
    a.push("--worker".into());
    a
}

/// The wall-clock limit: `--timeout-s` (0 = none) or the default from the route length.
fn timeout_s(args: &RunArgs) -> Option<f64> {
    if let Some(t) = args.timeout_s {
        return (t > 0.0).then_some(t);
    }
    let p = super::SuperviseParams::default();
    let km = multicruise_world::Map::load(&args.map).map_or(0.0, |m| m.length_m() / 1000.0);
    Some(p.run_timeout_base_s + p.run_timeout_s_per_km * km)
}

/// `multicruise run` as the supervisor: prepares the folder, runs the worker, and if the worker
/// could not write its summary, repairs run.mcap and writes a failed summary naming the cause.
pub fn supervise(args: &RunArgs) -> Result<(), CliError> {
    let (dir, mut lock) = super::prepare(&args.out, "run")?;
    let timeout = timeout_s(args);
    let spec = super::worker_spec(&dir, worker_args(args, &dir), timeout, &lock)?;
    let end = super::run_worker(&spec, &mut lock, "run")?;
    let at = super::beacon::read(&dir);
    super::clean_up(&dir);
    let summary_path = dir.join("summary.json");
    if summary_path.is_file() && !end.timed_out && !end.killed {
        // The worker finished its files and reported (stdout/stderr) by itself.
        return match end.status.code() {
            Some(0) => Ok(()),
            code => {
                drop(lock);
                std::process::exit(code.unwrap_or(1));
            }
        };
    }
    let (status, error) = super::cause::describe(&end, at, timeout);
    let mut summary = RunSummary::new(&spec_of(args, args.fmu.fmu.clone().unwrap_or_default()));
    summary.status = status.into();
    let mcap = dir.join("run.mcap");
    match super::repair::repair(&mcap, &error, at.map(|a| a.1).filter(|t| t.is_finite())) {
        Ok(s) => {
            summary.sim_time_s = at
                .map(|a| a.1)
                .filter(|t| t.is_finite())
                .unwrap_or(s.last_time_s);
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
        Err(e) => {
            summary.error = Some(format!("{error}; {}", crate::cli::error_chain(&e)));
        }
    }
    summary.wall_time_s = end.wall_time_s;
    crate::scenario::write_summary(&summary_path, &summary)?;
    Err(CliError::RunFailed {
        out: dir,
        error: summary.error.unwrap_or(error),
    })
}
