//! `multicruise suite`: the paper's experiments — every map × traffic level × protocol × seed —
//! in parallel, each run isolated in its own child process.
//!
//! # Runs
//!
//! `--maps` (default `maps/`) names folders and map files; a folder contributes every `*.toml`
//! except the traffic presets, sorted (see [`plan`]). Every map is run × traffic levels
//! (`--traffic`, default moderate,heavy) × lead amplitudes (`--lead-amplitudes-mps`, the
//! unsteady-lead sweep, default none; every map must then have an oscillating scripted lead)
//! × protocols (`--protocols`, default all three) × seeds
//! 1..=`--seeds` (default 3); a map without background traffic (the simple scenario) is run with
//! the first traffic level only, since the level changes nothing there. `--only GLOB…` keeps
//! runs whose id matches a pattern (`*`, `?`).
//!
//! Each run is `<this executable> run … --out DIR/runs/<map>_<traffic>_<protocol>_s<seed>`
//! (in a sweep `…_<protocol>_a<A>mps_s<seed>`, with `run --lead-amplitude-mps A`)
//! (summary.json, run.mcap, run.log with the child's output, suite_inputs.json, record.json), `--jobs` at a
//! time (default: the available cores). A crashing FMU, a panic or an error fails that run
//! only: it is recorded (status `failed`, the error, the exit status, the last stderr lines)
//! and the suite carries on. After every finished run the suite rewrites, atomically,
//! DIR/results.json, DIR/results.csv and DIR/aggregates.csv, so an interrupted suite keeps what
//! it finished. A rerun of the same command skips every run whose summary.json says ok and
//! whose stored inputs (runs/<id>/suite_inputs.json, see [`inputs`]) equal the current ones.
//! The command exits non-zero if any run failed, after writing everything.
//!
//! # Beyond one machine
//!
//! Every suite writes DIR/plan.json ([`plan_file`]: each run's id, inputs and fingerprint, and
//! the digests of the files it needs) and, beside each run's summary, runs/<id>/record.json
//! ([`record`]: the run's entry of results.json and its wall times). Four commands build on
//! them (docs/distributed.md has Slurm, Kubernetes and Ray examples):
//! - `multicruise plan … --out DIR` plans without running and copies every input file into
//!   DIR/inputs/ ([`write_plan`]);
//! - `multicruise run-one DIR ID [--out-root ROOT]` executes one run of the plan into
//!   ROOT/runs/ID/ on any machine ([`run_one`]);
//! - `multicruise suite … --shard K/N` runs share K of N of the plan ([`shard`]);
//! - `multicruise merge DIR…` combines run folders of one plan ([`merge`]), refusing runs of
//!   other fingerprints and reporting missing and failed ones.
//!
//! The merged results.json equals, byte for byte up to `timing`, that of a local suite of the
//! same plan (same command line, same working folder): the records hold no wall-clock figure and
//! no path of the worker, except in a failed run's `error` and `stderr_tail`, which quote the
//! worker's paths (its copy of the FMU, its run folder).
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
//!               seeds, traffic_levels: [..], protocols: [..], only: [..],
//!               lead_amplitudes_mps: [..] (only in a sweep's file),
//!               shard: "K/N" (only in a `--shard` suite's file),
//!               traffic_window: { ahead_m, behind_m, edge_sample_m } (only with
//!                   `--traffic-window on`) },
//!   "runs_planned": N, "complete": true|false,
//!   "runs": [ sorted by (map, traffic, protocol, seed)
//!     { map, traffic, lead_amplitude_mps (only in a sweep), protocol, seed,
//!       id: "<map>_<traffic>_<protocol>_s<seed>" (a sweep: "…_<protocol>_a<A>mps_s<seed>"),
//!       dir: "runs/<id>", map_name, background_traffic, status: "ok"|"failed",
//!       error: str|null, exit_status: "exit code N"|"signal N (NAME)"|null,
//!       stderr_tail: [str], fingerprint: hex,
//!       metrics: { fuel_g, fuel_g_ke_corrected, fuel_l, l_per_100km, distance_m,
//!                  travel_time_s|null, start_speed_mps, end_speed_mps, lane_changes,
//!                  mandatory_lane_changes, aborted_lane_changes, collisions,
//!                  red_lights_run, min_gap_m|null, min_ttc_s|null, fallback_ticks,
//!                  planner_ticks, sim_time_s, brake_energy_j|null,
//!                  ke_price_g_per_kj|null, ke_price_source: "fuel_table"|"fixed"|null,
//!                  highway_fuel_g|null, highway_time_s|null,
//!                  by_segment_kind: { arterial, on_ramp, highway, off_ramp:
//!                      { fuel_g, time_s, discretionary_lane_changes,
//!                        mandatory_lane_changes } }|null } | null } ],
//!   "failed_runs": n,
//!   "aggregates": [ sorted by (map, traffic, lead amplitude)
//!     { map, traffic, lead_amplitude_mps (only in a sweep), paired_seeds: [seed],
//!       rel_fuel_pct, rel_fuel_ke_pct, travel_time_diff_s:
//!           { per_seed: [..], mean, sd, min, max }   (null when no paired seed; sd needs 2),
//!       multicruise, lane_following:
//!           { ok_runs, failed_runs, fuel_g_mean, fuel_g_ke_corrected_mean,
//!             travel_time_s_mean, lane_changes_mean, mandatory_lane_changes_mean,
//!             aborted_lane_changes_mean, highway_fuel_g_mean, highway_time_s_mean,
//!             lane_changes_by_kind_mean: { <kind>: { discretionary, mandatory } },
//!             collisions_sum, red_lights_run_sum (over all runs, failed included),
//!             min_gap_m, min_ttc_s, fallback_ticks_sum },
//!       protocols: { <protocol>: as above },
//!       versus: [ one per baseline that ran (lane-following, lane-following-acc):
//!           { baseline, paired_seeds, rel_fuel_pct, rel_fuel_ke_pct, travel_time_diff_s,
//!             rel_fuel_highway_pct, highway_time_diff_s, fuel_diff_g, fuel_ke_diff_g:
//!                 spreads as above,
//!             fuel_per_time_saved_g_per_s|null, fuel_ke_per_time_saved_g_per_s|null } ],
//!       collisions_sum, red_lights_run_sum, min_gap_m, min_ttc_s, fallback_ticks_sum,
//!       ok_runs, failed_runs } ],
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
pub mod merge;
pub mod plan;
pub mod plan_file;
pub mod prepare;
pub mod record;
pub mod results;
pub mod run_one;
pub mod shard;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

pub use error::SuiteError;

use crate::fmu::Backend;
pub use child::Finished;
use inputs::SuiteInputs;
pub use merge::{MergeReport, merge};
use multicruise_planner::Protocol;
pub use plan_file::SuitePlan;
use results::{Results, RunKey, RunTiming, Timing};
pub use run_one::run_one;
pub use shard::Shard;

/// What `multicruise suite` runs (see the module documentation for each field's meaning).
#[derive(Debug, Clone)]
pub struct SuiteSpec {
    /// Map folders and/or map files.
    pub maps: Vec<PathBuf>,
    /// Seeds 1..=N per map × traffic × protocol.
    pub seeds: u64,
    /// Runs in parallel (child processes); `None` = the available cores.
    pub jobs: Option<usize>,
    /// Traffic levels (preset names).
    pub traffic: Vec<String>,
    /// The unsteady lead's amplitudes [m/s] of a sweep (`--lead-amplitudes-mps`); empty = no
    /// sweep (each map as its file says). Every map must have an unsteady scripted lead.
    pub lead_amplitudes_mps: Vec<crate::lead_amplitude::LeadAmplitude>,
    pub protocols: Vec<Protocol>,
    /// Shell-style patterns (`*`, `?`) a run id must match one of (none = every run).
    pub only: Vec<String>,
    /// Wall-clock limit of one run [s]; 0 = none.
    pub run_timeout_s: f64,
    /// Traffic presets file; `None` = traffic.toml in the first maps folder (or beside the
    /// first map file).
    pub traffic_presets: Option<PathBuf>,
    /// The vehicle FMU; `None` = the bundled one.
    pub fmu: Option<PathBuf>,
    pub fmu_map: Option<PathBuf>,
    pub backend: Backend,
    pub fuel_table: Option<PathBuf>,
    pub planner_params: Option<PathBuf>,
    /// Run only this share of the plan ([`shard`]); `None` = all of it.
    pub shard: Option<Shard>,
    /// Output folder: plan.json, runs/<id>/, results.json, results.csv, aggregates.csv.
    pub out: PathBuf,
    /// What each run's MCAP records.
    pub record: crate::sim::params::RecordLevel,
    /// Whether each run's traffic is windowed (`--traffic-window`).
    pub traffic_window: crate::traffic_window::TrafficWindowMode,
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

/// Told how a suite advances (the command layer shows it as a progress bar or lines).
pub trait SuiteProgress {
    /// Before anything runs: how many runs are planned.
    fn planned(&mut self, runs: usize);
    /// A run finished, or was reused from an earlier suite (`f.skipped`).
    fn finished(&mut self, f: &Finished);
}

/// Checks the arguments that need no file read: `run_timeout_s` finite and >= 0, and every
/// `--maps` entry present (before anything is derived from them, e.g. the default presets
/// file beside the first one).
pub fn validate(spec: &SuiteSpec) -> Result<(), SuiteError> {
    if !(spec.run_timeout_s.is_finite() && spec.run_timeout_s >= 0.0) {
        return Err(SuiteError::BadRunTimeout {
            value: spec.run_timeout_s,
        });
    }
    if let Some(missing) = spec.maps.iter().find(|p| !p.exists()) {
        return Err(SuiteError::MapsNotFound {
            path: missing.clone(),
        });
    }
    Ok(())
}

/// `multicruise plan`: plans the suite `spec` describes without running anything, and writes
/// `spec.out/plan.json` with a copy of every input file under `spec.out/inputs/`
/// ([`plan_file`]). `spec.jobs` and `spec.shard` are ignored.
pub fn write_plan(spec: &SuiteSpec) -> Result<SuitePlan, SuiteError> {
    validate(spec)?;
    let prepared = prepare::prepare(spec)?;
    let mut plan = SuitePlan::new(&prepared, spec.run_timeout_s);
    plan.store_inputs(&spec.out)?;
    std::fs::create_dir_all(spec.out.join("runs")).map_err(|source| SuiteError::Write {
        path: spec.out.join("runs"),
        source,
    })?;
    plan.write(&spec.out)?;
    Ok(plan)
}

/// Writes `out/plan.json` unless it already holds this plan (perhaps with stored inputs).
fn keep_or_write_plan(plan: &SuitePlan, out: &Path) -> Result<(), SuiteError> {
    match SuitePlan::read(out) {
        Ok(old) if old.fingerprint == plan.fingerprint => Ok(()),
        _ => plan.write(out),
    }
}

/// Runs the suite `args` describes (its `--shard` share only, if given), telling `progress`
/// as it goes. Returns the results as written to `args.out`; failed runs are in them (the
/// command exits non-zero when `failed_runs > 0`, see [`SuiteError::RunsFailed`]).
pub fn run(args: &SuiteSpec, progress: &mut dyn SuiteProgress) -> Result<Results, SuiteError> {
    let started = Instant::now();
    validate(args)?;
    let jobs = match args.jobs {
        Some(0) => return Err(SuiteError::NoJobs),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, usize::from),
    };
    let prepared = prepare::prepare(args)?;
    std::fs::create_dir_all(args.out.join("runs")).map_err(|source| SuiteError::Write {
        path: args.out.join("runs"),
        source,
    })?;
    // One suite per folder: a second one gets an error naming the holder's pid.
    let _lock = crate::supervise::lock::FolderLock::acquire(&args.out, "suite")?;
    keep_or_write_plan(&SuitePlan::new(&prepared, args.run_timeout_s), &args.out)?;
    let mut inputs = prepared.inputs;
    inputs.shard = args.shard.map(|s| s.to_string());
    let planned: Vec<_> = prepared
        .runs
        .into_iter()
        .enumerate()
        .filter(|(i, _)| args.shard.is_none_or(|s| s.takes(*i)))
        .map(|(_, r)| r)
        .collect();
    let cmd = prepared.cmd;

    let mut state = State {
        out: args.out.clone(),
        inputs,
        planned: planned.len(),
        jobs,
        started,
        finished: BTreeMap::new(),
    };
    progress.planned(planned.len());
    let mut todo = Vec::new();
    for (run, ri) in &planned {
        match child::reuse(&args.out, run, ri) {
            Some(f) => {
                if !args
                    .out
                    .join(&f.record.dir)
                    .join(record::RECORD_FILE)
                    .is_file()
                {
                    record::write(&args.out, &f)?;
                }
                progress.finished(&f);
                state.finished.insert(run.key.clone(), f);
            }
            None => {
                record::remove(&args.out, &run.key.id());
                todo.push((run.clone(), ri.clone()));
            }
        }
    }
    state.write()?;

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
            let recorded = record::write(&args.out, &f);
            state.finished.insert(f.record.key.clone(), f);
            // Keep running: the next write may succeed; report the first failure at the end.
            if let Err(e) = recorded.and_then(|()| state.write().map(|_| ())) {
                write_error.get_or_insert(e);
            }
        }
    });
    if let Some(e) = write_error {
        return Err(e);
    }
    state.write()
}
