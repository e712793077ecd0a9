//! `multicruise suite`: the paper's experiments, each run in its own child process.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;

use super::CliError;
use super::args::{
    FmuArgs, protocol_value_parser, record_value_parser, traffic_window_value_parser,
};
use super::progress::SuiteBar;
use crate::sim::params::RecordLevel;
use crate::suite::results::Results;
use crate::suite::{Shard, SuiteError, SuiteSpec};
use crate::traffic_window::TrafficWindowMode;
use multicruise_planner::Protocol;

/// What a suite runs: the options `multicruise suite` and `multicruise plan` share (the runs,
/// the files and results.json are described in [`crate::suite`]).
#[derive(Debug, Args)]
pub struct SuitePlanArgs {
    /// Map folders and/or map files. A folder contributes every *.toml in it except the traffic
    /// presets (traffic.toml), sorted by name.
    #[arg(long, value_name = "PATH", num_args = 1.., default_value = "maps")]
    pub maps: Vec<PathBuf>,
    /// Seeds 1..=N per map × traffic × protocol.
    #[arg(long, default_value_t = 3, value_name = "N")]
    pub seeds: u64,
    /// Traffic levels (preset names), comma-separated. Maps without background traffic run with
    /// the first one only.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "moderate,heavy",
        value_name = "LEVEL,…"
    )]
    pub traffic: Vec<String>,
    /// The unsteady-lead sweep: amplitudes [m/s] of the scripted lead's speed oscillation,
    /// comma-separated, each 0 (steady) to 10, e.g. `0,2,4` with
    /// `--maps maps/disturbed/simple_unsteady.toml`. Every map × traffic × protocol × seed is
    /// run once per amplitude (run ids `…_<protocol>_a<A>mps_s<seed>`; aggregates per
    /// amplitude). Every map must have a scripted vehicle with `oscillation = { … }`.
    /// Default: no sweep.
    #[arg(
        long,
        value_delimiter = ',',
        value_parser = crate::lead_amplitude::parse,
        value_name = "A,…"
    )]
    pub lead_amplitudes_mps: Vec<crate::lead_amplitude::LeadAmplitude>,
    /// Protocols, comma-separated: multicruise (eco-lane selection over Eco-Cruise),
    /// lane-following (Eco-Cruise in the current lane), lane-following-acc (a production-style
    /// ACC in the current lane). Relative fuel is MultiCruise against each baseline run.
    #[arg(
        long,
        value_parser = protocol_value_parser(),
        value_delimiter = ',',
        default_values_t = Protocol::DEFAULT_SUITE.to_vec(),
        value_name = "P,…"
    )]
    pub protocols: Vec<Protocol>,
    /// Keep only runs whose id `<map>_<traffic>_<protocol>_s<seed>` (in a sweep
    /// `<map>_<traffic>_<protocol>_a<A>mps_s<seed>`) matches one of these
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
    /// Planner fuel table CSV for every run (from `multicruise calibrate`). Default: the
    /// bundled table, the bundled sedan's; with another `--fmu` a warning says so and names
    /// the `multicruise calibrate` command that makes its own.
    #[arg(long, value_name = "F.csv")]
    pub fuel_table: Option<PathBuf>,
    /// Planner parameter overrides (TOML) for every run.
    #[arg(long, value_name = "P.toml")]
    pub planner_params: Option<PathBuf>,
    /// What each run.mcap records: minimal, default or full (see `multicruise run --help`).
    #[arg(long, value_name = "LEVEL", default_value_t = RecordLevel::Default, value_parser = record_value_parser())]
    pub record: RecordLevel,
    /// Traffic window of every run: on = background traffic is simulated only from 500 m behind to 2000 m
    /// ahead of the ego (vehicles leave at the window's edges and are placed there at the
    /// preset's density; sources and on-ramps outside it do nothing; scripted vehicles always
    /// run), off = on the whole route. A windowed run says so in summary.json
    /// (`traffic_window`) and in its fingerprint, so suites never mix the two.
    #[arg(long, value_name = "on|off", default_value_t = TrafficWindowMode::Off, value_parser = traffic_window_value_parser())]
    pub traffic_window: TrafficWindowMode,
}

/// Command-line arguments of `multicruise suite`.
#[derive(Debug, Args)]
pub struct SuiteArgs {
    #[command(flatten)]
    pub plan: SuitePlanArgs,
    /// Runs in parallel (child processes). Default: the available cores.
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Run only share K of N of the plan (1 ≤ K ≤ N; round-robin over the sorted runs), for
    /// batch schedulers: e.g. `--shard $SLURM_ARRAY_TASK_ID/8`. Combine the shards' folders
    /// with `multicruise merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Output folder: plan.json, runs/<id>/, results.json, results.csv, aggregates.csv.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

impl SuitePlanArgs {
    /// The library's specification of these arguments.
    pub fn spec(&self, jobs: Option<usize>, shard: Option<Shard>, out: &Path) -> SuiteSpec {
        SuiteSpec {
            maps: self.maps.clone(),
            seeds: self.seeds,
            jobs,
            traffic: self.traffic.clone(),
            lead_amplitudes_mps: self.lead_amplitudes_mps.clone(),
            protocols: self.protocols.clone(),
            only: self.only.clone(),
            run_timeout_s: self.run_timeout_s,
            traffic_presets: self.traffic_presets.clone(),
            fmu: self.fmu.fmu.clone(),
            fmu_map: self.fmu.fmu_map.clone(),
            backend: self.fmu.backend,
            fuel_table: self.fuel_table.clone(),
            planner_params: self.planner_params.clone(),
            shard,
            out: out.to_owned(),
            record: self.record,
            traffic_window: self.traffic_window,
        }
    }
}

impl SuiteArgs {
    /// The library's specification of these arguments.
    pub fn spec(&self) -> SuiteSpec {
        self.plan.spec(self.jobs, self.shard, &self.out)
    }
}

/// Runs `multicruise suite`: prints the aggregates, and fails if any run failed.
pub fn run(args: SuiteArgs) -> Result<ExitCode, CliError> {
    let p = &args.plan;
    if let Some(w) = super::args::bundled_fuel_table_warning(
        p.fmu.fmu.as_deref(),
        p.fmu.fmu_map.as_deref(),
        p.fuel_table.as_deref(),
    ) {
        eprintln!("{w}");
    }
    let mut bar = SuiteBar::default();
    let result = crate::suite::run(&args.spec(), &mut bar);
    bar.finish();
    let results = result?;
    print_summary(&results, &args.out);
    if results.failed_runs > 0 {
        return Err(SuiteError::RunsFailed {
            failed: results.failed_runs,
            total: results.runs.len(),
            results: args.out.join("results.json"),
        }
        .into());
    }
    Ok(ExitCode::SUCCESS)
}

fn fmt_opt(v: Option<f64>, prec: usize) -> String {
    v.map_or("—".into(), |x| format!("{x:.prec$}"))
}

pub fn print_summary(r: &Results, out: &Path) {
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
            |s: &crate::stats::Spread| format!("{} ({})", fmt_opt(s.mean, 2), fmt_opt(s.sd, 2));
        println!(
            "{:<14} {:<9} {:>5} {:>16} {:>16} {:>8} {:>9} {:>5} {:>8} {:>8} {:>6}",
            a.lead_amplitude_mps
                .map_or_else(|| a.map.clone(), |x| format!("{} ±{x}", a.map)),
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
