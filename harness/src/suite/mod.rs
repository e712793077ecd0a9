//! `multicruise suite`: the paper's experiments — every map × traffic level × protocol × seed —
//! in parallel, each run isolated in its own child process.
//!
//! # Runs
//!
//! `--maps` (default `maps/`) names folders and map files; a folder contributes every `*.toml`
//! except the traffic presets, sorted (see [`plan`]). Every map is run × traffic levels
//! (`--traffic`, default moderate,heavy) × protocols (`--protocols`, default both) × seeds
//! 1..=`--seeds` (default 3); a map without background traffic (the simple scenario) is run with
//! the first traffic level only, since the level changes nothing there. `--only GLOB…` keeps
//! runs whose id matches a pattern (`*`, `?`).
//!
//! Each run is `<this executable> run … --out DIR/runs/<map>_<traffic>_<protocol>_s<seed>`
//! (summary.json, run.mcap, run.log with the child's output, suite_inputs.json), `--jobs` at a
//! time (default: the available cores). A crashing FMU, a panic or an error fails that run
//! only: it is recorded (status `failed`, the error, the exit status, the last stderr lines)
//! and the suite carries on. After every finished run the suite rewrites, atomically,
//! DIR/results.json, DIR/results.csv and DIR/aggregates.csv, so an interrupted suite keeps what
//! it finished. A rerun of the same command skips every run whose summary.json says ok and
//! whose stored inputs (runs/<id>/suite_inputs.json, see [`inputs`]) equal the current ones.
//! The command exits non-zero if any run failed, after writing everything.
//!
//! # results.json (format `multicruise-suite-results`, version 1)
//!
//! ```text
//! {
//!   "format": "multicruise-suite-results", "format_version": 1, "harness_version": "0.1.0",
//!   "inputs": { harness_version, maps: [{path, digest}], traffic_presets: {path, digest},
//!               fmu: {file: {path, digest}, guid, model_name, mapping: {path, digest}|null,
//!                     backend: "native"|"fmpy"},
//!               fuel_table: {path, digest}|null, planner_params: {path, digest}|null,
//!               seeds, traffic_levels: [..], protocols: [..], only: [..] },
//!   "runs_planned": N, "complete": true|false,
//!   "runs": [ sorted by (map, traffic, protocol, seed)
//!     { map, traffic, protocol, seed, id: "<map>_<traffic>_<protocol>_s<seed>",
//!       dir: "runs/<id>", map_name, background_traffic, status: "ok"|"failed",
//!       error: str|null, exit_status: "exit code N"|"signal N (NAME)"|null,
//!       stderr_tail: [str], fingerprint: hex,
//!       metrics: { fuel_g, fuel_g_ke_corrected, fuel_l, l_per_100km, distance_m,
//!                  travel_time_s|null, start_speed_mps, end_speed_mps, lane_changes,
//!                  mandatory_lane_changes, aborted_lane_changes, collisions,
//!                  min_gap_m|null, min_ttc_s|null, fallback_ticks, planner_ticks,
//!                  sim_time_s } | null } ],
//!   "failed_runs": n,
//!   "aggregates": [ sorted by (map, traffic)
//!     { map, traffic, paired_seeds: [seed],
//!       rel_fuel_pct, rel_fuel_ke_pct, travel_time_diff_s:
//!           { per_seed: [..], mean, sd, min, max }   (null when no paired seed; sd needs 2),
//!       multicruise, lane_following:
//!           { ok_runs, failed_runs, fuel_g_mean, fuel_g_ke_corrected_mean,
//!             travel_time_s_mean, lane_changes_mean, mandatory_lane_changes_mean,
//!             aborted_lane_changes_mean, collisions_sum, min_gap_m, min_ttc_s,
//!             fallback_ticks_sum },
//!       collisions_sum, min_gap_m, min_ttc_s, fallback_ticks_sum, ok_runs, failed_runs } ],
//!   "timing": { jobs, suite_wall_time_s, sum_run_wall_time_s, parallel_efficiency,
//!               runs_executed, runs_skipped,
//!               runs: [{ id, skipped, wall_time_s, summary_wall_time_s|null }] }
//! }
//! ```
//! Units: g, L, m, s, m/s, %, as the names say. rel_fuel = (fuel_MultiCruise −
//! fuel_lane-following) / fuel_lane-following · 100 % per seed, negative = MultiCruise saves
//! fuel; travel_time_diff = t_MultiCruise − t_lane-following [s]; see [`aggregate`]. Everything
//! but `timing` is deterministic: the same inputs give the same bytes, whether runs were
//! executed or reused. results.csv has one row per run ([`results::RUNS_CSV_HEADER`]),
//! aggregates.csv one per map × traffic ([`results::AGGREGATES_CSV_HEADER`]).

pub mod aggregate;
pub mod child;
pub mod error;
pub mod inputs;
pub mod plan;
pub mod progress;
pub mod results;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

pub use error::SuiteError;

use crate::cli::{FmuArgs, ProtocolArg};
use child::{ChildCommand, Finished};
use inputs::{FileDigest, FmuInputs, RunInputs, SuiteInputs};
use results::{Results, RunKey, RunTiming, Timing};

/// Command-line arguments of `multicruise suite`.
#[derive(Debug, clap::Args)]
pub struct SuiteArgs {
    /// Map folders and/or map files. A folder contributes every *.toml in it except the traffic
    /// presets (traffic.toml), sorted by name.
    #[arg(long, value_name = "PATH", num_args = 1.., default_value = "maps")]
    pub maps: Vec<PathBuf>,
    /// Seeds 1..=N per map × traffic × protocol.
    #[arg(long, default_value_t = 3, value_name = "N")]
    pub seeds: u64,
    /// Runs in parallel (child processes). Default: the available cores.
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Traffic levels (preset names), comma-separated. Maps without background traffic run with
    /// the first one only.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "moderate,heavy",
        value_name = "LEVEL,…"
    )]
    pub traffic: Vec<String>,
    /// Protocols, comma-separated.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "multicruise,lane-following",
        value_name = "P,…"
    )]
    pub protocols: Vec<ProtocolArg>,
    /// Keep only runs whose id `<map>_<traffic>_<protocol>_s<seed>` matches one of these
    /// shell-style patterns (`*`, `?`), e.g. `--only 'map_a_*' 'simple_*'`.
    #[arg(long, value_name = "GLOB", num_args = 1..)]
    pub only: Vec<String>,
    /// Wall-clock limit of one run [s]; a run still going then (a hung FMU) is killed and
    /// recorded as failed. 0 = no limit.
    #[arg(long, default_value_t = 3600.0, value_name = "S")]
    pub run_timeout_s: f64,
    /// Traffic presets file. Default: traffic.toml in the first --maps folder (or beside the
    /// first map file).
    #[arg(long, value_name = "T.toml")]
    pub traffic_presets: Option<PathBuf>,
    #[command(flatten)]
    pub fmu: FmuArgs,
    /// Planner fuel table CSV for every run. Default: the bundled table.
    #[arg(long, value_name = "F.csv")]
    pub fuel_table: Option<PathBuf>,
    /// Planner parameter overrides (TOML) for every run.
    #[arg(long, value_name = "P.toml")]
    pub planner_params: Option<PathBuf>,
    /// Output folder: runs/<id>/, results.json, results.csv, aggregates.csv.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

fn protocol_name(p: ProtocolArg) -> &'static str {
    match p {
        ProtocolArg::Multicruise => "multicruise",
        ProtocolArg::LaneFollowing => "lane-following",
    }
}

fn default_presets(maps: &[PathBuf]) -> PathBuf {
    let first = maps
        .first()
        .map(PathBuf::as_path)
        .unwrap_or_else(|| Path::new("maps"));
    if first.is_dir() {
        first.join("traffic.toml")
    } else {
        first
            .parent()
            .unwrap_or_else(|| Path::new("."))
            .join("traffic.toml")
    }
}

/// The suite's state: every finished run so far, and what is needed to write the results.
struct State {
    out: PathBuf,
    inputs: SuiteInputs,
    planned: usize,
    jobs: usize,
    started: Instant,
    finished: BTreeMap<RunKey, Finished>,
}

impl State {
    fn results(&self) -> Results {
        let runs: Vec<_> = self.finished.values().map(|f| f.record.clone()).collect();
        let sum_run: f64 = self.finished.values().map(|f| f.wall_time_s).sum();
        let suite_wall = self.started.elapsed().as_secs_f64();
        let executed = self.finished.values().filter(|f| !f.skipped).count();
        let efficiency = if suite_wall > 0.0 && executed > 0 {
            sum_run / (self.jobs as f64 * suite_wall)
        } else {
            0.0
        };
        Results {
            format: results::FORMAT.into(),
            format_version: results::FORMAT_VERSION,
            harness_version: env!("CARGO_PKG_VERSION").into(),
            inputs: self.inputs.clone(),
            runs_planned: self.planned,
            complete: self.finished.len() == self.planned,
            failed_runs: runs.iter().filter(|r| !r.is_ok()).count(),
            aggregates: aggregate::aggregate(&runs),
            timing: Timing {
                jobs: self.jobs,
                suite_wall_time_s: suite_wall,
                sum_run_wall_time_s: sum_run,
                parallel_efficiency: efficiency,
                runs_executed: executed,
                runs_skipped: self.finished.len() - executed,
                runs: self
                    .finished
                    .values()
                    .map(|f| RunTiming {
                        id: f.record.id.clone(),
                        skipped: f.skipped,
                        wall_time_s: f.wall_time_s,
                        summary_wall_time_s: f.summary_wall_time_s,
                    })
                    .collect(),
            },
            runs,
        }
    }

    fn write(&self) -> Result<Results, SuiteError> {
        let r = self.results();
        r.write_all(&self.out)?;
        Ok(r)
    }
}

/// Runs `multicruise suite`.
pub fn main(args: SuiteArgs) -> Result<(), SuiteError> {
    let started = Instant::now();
    if args.seeds == 0 {
        return Err(SuiteError::NoSeeds);
    }
    let jobs = match args.jobs {
        Some(0) => return Err(SuiteError::NoJobs),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, usize::from),
    };
    let exe = std::env::current_exe().map_err(SuiteError::CurrentExe)?;
    let presets_path = args
        .traffic_presets
        .clone()
        .unwrap_or_else(|| default_presets(&args.maps));
    let traffic_presets = FileDigest::of(&presets_path)?;
    let maps = plan::find_maps(&args.maps, Some(&presets_path))?;

    let fmu_path = match args.fmu.fmu.clone() {
        Some(p) => p,
        None => crate::fmu::locate::bundled_fmu().map_err(|e| SuiteError::Fmu {
            path: PathBuf::from("(bundled)"),
            message: crate::cli::error_chain(&e),
        })?,
    };
    let archive = crate::fmu::FmuArchive::open(&fmu_path).map_err(|e| SuiteError::Fmu {
        path: fmu_path.clone(),
        message: crate::cli::error_chain(&e),
    })?;
    let fmu = FmuInputs {
        file: FileDigest::of(&fmu_path)?,
        guid: archive.description.guid.clone(),
        model_name: archive.description.model_name.clone(),
        mapping: args
            .fmu
            .fmu_map
            .as_deref()
            .map(FileDigest::of)
            .transpose()?,
        backend: args.fmu.backend.as_str().into(),
    };
    let fuel_table = args.fuel_table.as_deref().map(FileDigest::of).transpose()?;
    let planner_params = args
        .planner_params
        .as_deref()
        .map(FileDigest::of)
        .transpose()?;
    let mut protocols: Vec<String> = args
        .protocols
        .iter()
        .map(|p| protocol_name(*p).to_owned())
        .collect();
    protocols.dedup();
    let mut traffic = args.traffic.clone();
    traffic.dedup();

    let planned = plan::plan(&maps, &traffic, &protocols, args.seeds, &args.only);
    if planned.is_empty() {
        return Err(SuiteError::NothingToRun {
            only: args.only.clone(),
        });
    }
    std::fs::create_dir_all(args.out.join("runs")).map_err(|source| SuiteError::Write {
        path: args.out.join("runs"),
        source,
    })?;
    // One suite per folder: a second one gets an error naming the holder's pid.
    let _lock = crate::supervise::lock::FolderLock::acquire(&args.out, "suite")?;
    let inputs = SuiteInputs {
        harness_version: env!("CARGO_PKG_VERSION").into(),
        maps: maps
            .iter()
            .map(|m| FileDigest::of(&m.path))
            .collect::<Result<_, _>>()?,
        traffic_presets: traffic_presets.clone(),
        fmu: fmu.clone(),
        fuel_table: fuel_table.clone(),
        planner_params: planner_params.clone(),
        seeds: args.seeds,
        traffic_levels: traffic.clone(),
        protocols: protocols.clone(),
        only: args.only.clone(),
    };
    let run_inputs = |run: &plan::PlannedRun| -> Result<RunInputs, SuiteError> {
        Ok(RunInputs {
            harness_version: env!("CARGO_PKG_VERSION").into(),
            map: FileDigest::of(&run.map.path)?,
            traffic_presets: traffic_presets.clone(),
            traffic: run.key.traffic.clone(),
            protocol: run.key.protocol.clone(),
            seed: run.key.seed,
            fmu: fmu.clone(),
            fuel_table: fuel_table.clone(),
            planner_params: planner_params.clone(),
        })
    };

    let mut state = State {
        out: args.out.clone(),
        inputs,
        planned: planned.len(),
        jobs,
        started,
        finished: BTreeMap::new(),
    };
    let mut progress = progress::Progress::new(planned.len());
    let mut todo = Vec::new();
    for run in &planned {
        let ri = run_inputs(run)?;
        match child::reuse(&args.out, run, &ri) {
            Some(f) => {
                progress.finished(&f);
                state.finished.insert(run.key.clone(), f);
            }
            None => todo.push((run.clone(), ri)),
        }
    }
    state.write()?;

    let cmd = ChildCommand {
        exe,
        traffic_presets: presets_path,
        fmu: fmu_path,
        fmu_map: args.fmu.fmu_map.clone(),
        backend: args.fmu.backend.as_str().into(),
        fuel_table: args.fuel_table.clone(),
        planner_params: args.planner_params.clone(),
        timeout: (args.run_timeout_s > 0.0)
            .then(|| Duration::try_from_secs_f64(args.run_timeout_s).ok())
            .flatten(),
    };
    let next = AtomicUsize::new(0);
    let (tx, rx) = std::sync::mpsc::channel::<Finished>();
    let mut write_error = None;
    std::thread::scope(|s| {
        for _ in 0..jobs.min(todo.len()) {
            let tx = tx.clone();
            let (todo, next, cmd, out) = (&todo, &next, &cmd, &args.out);
            s.spawn(move || {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some((run, ri)) = todo.get(i) else { break };
                    if tx.send(child::execute(cmd, out, run, ri)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        for f in rx {
            progress.finished(&f);
            state.finished.insert(f.record.key.clone(), f);
            if let Err(e) = state.write() {
                // Keep running: the next write may succeed; report the first failure at the end.
                write_error.get_or_insert(e);
            }
        }
    });
    progress.finish();
    if let Some(e) = write_error {
        return Err(e);
    }
    let results = state.write()?;
    print_summary(&results, &args.out);
    if results.failed_runs > 0 {
        return Err(SuiteError::RunsFailed {
            failed: results.failed_runs,
            total: results.runs.len(),
            results: args.out.join("results.json"),
        });
    }
    Ok(())
}

fn fmt_opt(v: Option<f64>, prec: usize) -> String {
    v.map_or("—".into(), |x| format!("{x:.prec$}"))
}

fn print_summary(r: &Results, out: &Path) {
    let t = &r.timing;
    println!(
        "suite: {} runs ({} executed, {} skipped, {} failed) in {:.1} s wall on {} jobs; Σ run wall {:.1} s, \
         parallel efficiency {:.2}",
        r.runs.len(),
        t.runs_executed,
        t.runs_skipped,
        r.failed_runs,
        t.suite_wall_time_s,
        t.jobs,
        t.sum_run_wall_time_s,
        t.parallel_efficiency
    );
    println!(
        "{:<14} {:<9} {:>5} {:>16} {:>16} {:>8} {:>9} {:>5} {:>8} {:>8} {:>6}",
        "map",
        "traffic",
        "seeds",
        "fuel Δ% (sd)",
        "KE-corr Δ% (sd)",
        "Δt s",
        "LC mc/lf",
        "coll",
        "gap m",
        "TTC s",
        "failed"
    );
    for a in &r.aggregates {
        let spread =
            |s: &aggregate::Spread| format!("{} ({})", fmt_opt(s.mean, 2), fmt_opt(s.sd, 2));
        println!(
            "{:<14} {:<9} {:>5} {:>16} {:>16} {:>8} {:>9} {:>5} {:>8} {:>8} {:>6}",
            a.map,
            a.traffic,
            a.paired_seeds.len(),
            spread(&a.rel_fuel_pct),
            spread(&a.rel_fuel_ke_pct),
            fmt_opt(a.travel_time_diff_s.mean, 1),
            format!(
                "{}/{}",
                fmt_opt(a.multicruise.lane_changes_mean, 1),
                fmt_opt(a.lane_following.lane_changes_mean, 1)
            ),
            a.collisions_sum,
            fmt_opt(a.min_gap_m, 1),
            fmt_opt(a.min_ttc_s, 1),
            a.failed_runs
        );
    }
    for run in r.runs.iter().filter(|x| !x.is_ok()) {
        println!(
            "FAILED {}: {}",
            run.id,
            run.error.as_deref().unwrap_or("unknown error")
        );
    }
    println!("results: {}", out.join("results.json").display());
}
