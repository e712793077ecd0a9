//! The suite's result files: `results.json` (the [`Results`] document), `results.csv` (one
//! row per run) and `aggregates.csv` (one row per map × traffic level), all written atomically
//! (temporary file in the same folder, then rename).
//!
//! The JSON layout is documented field by field on the types below and summarised in the
//! [module documentation of `suite`](super); [`FORMAT_VERSION`] changes whenever a field is
//! renamed or removed or its meaning changes (adding fields does not change it).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::aggregate::Aggregate;
use super::error::SuiteError;
use super::inputs::{RunInputs, SuiteInputs};
use crate::lead_amplitude::LeadAmplitude;

/// `format` field of results.json.
pub const FORMAT: &str = "multicruise-suite-results";
/// `format_version` field of results.json.
pub const FORMAT_VERSION: u32 = 1;

/// Identity of a run: map (file stem) × traffic preset × lead amplitude (sweeps only) ×
/// protocol × seed. Ordered (map, traffic, lead amplitude, protocol, seed) — the order of
/// `runs` in results.json (runs without an amplitude: (map, traffic, protocol, seed)).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct RunKey {
    /// Map file stem, e.g. `simple`, `map_a`.
    pub map: String,
    /// Traffic preset name, e.g. `moderate`, `heavy`.
    pub traffic: String,
    /// The unsteady lead's amplitude [m/s] of a sweep (`--lead-amplitudes-mps`); absent
    /// otherwise (and then left out of results.json, plan.json and the run id).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lead_amplitude_mps: Option<LeadAmplitude>,
    /// `multicruise`, `lane-following` or `lane-following-acc`.
    pub protocol: String,
    /// Seed of the traffic's random choices.
    pub seed: u64,
}

impl RunKey {
    /// The run's folder name and id: `<map>_<traffic>_<protocol>_s<seed>`, or in a sweep
    /// `<map>_<traffic>_<protocol>_a<A>mps_s<seed>` (e.g. `…_multicruise_a2mps_s1`).
    pub fn id(&self) -> String {
        let amplitude = self
            .lead_amplitude_mps
            .map_or_else(String::new, |a| format!("_{}", a.id_part()));
        format!(
            "{}_{}_{}{amplitude}_s{}",
            self.map, self.traffic, self.protocol, self.seed
        )
    }
}

/// The figures of one run, copied from its summary.json (units as there).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    /// Fuel burnt [g].
    pub fuel_g: f64,
    /// Fuel corrected for the change in kinetic energy between start and end [g].
    pub fuel_g_ke_corrected: f64,
    /// Fuel burnt [L].
    pub fuel_l: f64,
    /// Fuel economy [L/100 km].
    pub l_per_100km: f64,
    /// Distance driven [m].
    pub distance_m: f64,
    /// Time to the end of the route [s]; `null` if the run did not get there.
    pub travel_time_s: Option<f64>,
    /// Speed at the start and at the end [m/s].
    pub start_speed_mps: f64,
    pub end_speed_mps: f64,
    /// Completed lane changes (all), of which mandatory; aborted lane changes.
    pub lane_changes: u32,
    pub mandatory_lane_changes: u32,
    pub aborted_lane_changes: u32,
    /// Collisions of the ego.
    pub collisions: u64,
    /// Stop lines the ego crossed on red (such a run is failed); 0 in results of older
    /// versions.
    #[serde(default)]
    pub red_lights_run: u64,
    /// Smallest bumper-to-bumper gap to the vehicle ahead [m]; `null` if never one ahead.
    pub min_gap_m: Option<f64>,
    /// Smallest time to collision [s]; `null` if never closing in.
    pub min_ttc_s: Option<f64>,
    /// Planner ticks on the emergency fallback, of all planner ticks.
    pub fallback_ticks: u64,
    pub planner_ticks: u64,
    /// Simulated time [s].
    pub sim_time_s: f64,
    /// Energy the friction brakes dissipated [J]; `null` when the FMU's `brake_force` is not
    /// mapped (or in results of older versions).
    #[serde(default)]
    pub brake_energy_j: Option<f64>,
    /// Price of kinetic energy in `fuel_g_ke_corrected` [g/kJ] and its source (`fuel_table`
    /// or `fixed`); `null` in results of older versions.
    #[serde(default)]
    pub ke_price_g_per_kj: Option<f64>,
    #[serde(default)]
    pub ke_price_source: Option<String>,
    /// Fuel [g] and time [s] on the route's highway segments alone; `null` when the route has
    /// no highway segment the ego drove on (or in older results).
    #[serde(default)]
    pub highway_fuel_g: Option<f64>,
    #[serde(default)]
    pub highway_time_s: Option<f64>,
    /// Fuel, time and lane changes per segment kind (summary.json `by_segment_kind`).
    #[serde(default)]
    pub by_segment_kind: Option<crate::sim::by_kind::BySegmentKind>,
}

/// One run of the suite (the deterministic part: no wall-clock figure).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    #[serde(flatten)]
    pub key: RunKey,
    /// `<map>_<traffic>_<protocol>_s<seed>`: the folder under `runs/`.
    pub id: String,
    /// The run's folder relative to the suite folder: `runs/<id>`.
    pub dir: PathBuf,
    /// Map name from the map file (`name = …`).
    pub map_name: String,
    /// Whether the map has background traffic (if not, the traffic level is irrelevant).
    pub background_traffic: bool,
    /// `ok` or `failed`.
    pub status: String,
    /// Why the run failed: the summary's error, else the child's exit status and last stderr
    /// line. `null` when ok.
    pub error: Option<String>,
    /// How the child process ended: `exit code N` or `signal N (NAME)`; `null` when ok.
    pub exit_status: Option<String>,
    /// Last lines of the child's stderr (at most 10) for a failed run; empty when ok.
    pub stderr_tail: Vec<String>,
    /// Hex digest of [`RunInputs`] (see `inputs` in `runs/<id>/suite_inputs.json`).
    pub fingerprint: String,
    /// Figures from summary.json; `null` if the run wrote none (crash before the summary). A
    /// failed run's figures are those up to the failure and are left out of the aggregates.
    pub metrics: Option<RunMetrics>,
}

impl RunRecord {
    pub fn is_ok(&self) -> bool {
        self.status == "ok"
    }
}

/// Per-run timing of this invocation (not part of the comparison).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunTiming {
    pub id: String,
    /// Skipped: an earlier run with the same inputs finished ok.
    pub skipped: bool,
    /// Wall time of the child process [s] (0 when skipped).
    pub wall_time_s: f64,
    /// The run's own wall time from summary.json [s], if it wrote one.
    pub summary_wall_time_s: Option<f64>,
}

/// Timing of the suite invocation that wrote the file (wall clock; the only such section).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Parallel child processes.
    pub jobs: usize,
    /// Wall time of the suite so far [s].
    pub suite_wall_time_s: f64,
    /// Σ wall time of the child processes run by this invocation [s].
    pub sum_run_wall_time_s: f64,
    /// Σ run wall / (jobs × suite wall) [-]; 0 when nothing ran.
    pub parallel_efficiency: f64,
    /// Runs executed / skipped by this invocation.
    pub runs_executed: usize,
    pub runs_skipped: usize,
    /// Per run, in the order of `runs`.
    pub runs: Vec<RunTiming>,
}

/// results.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Results {
    /// Always [`FORMAT`].
    pub format: String,
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    /// The harness's package version.
    pub harness_version: String,
    /// What the suite ran with.
    pub inputs: SuiteInputs,
    /// Runs planned in total; `runs` has the finished ones so far.
    pub runs_planned: usize,
    /// Whether every planned run has finished (false in a file written mid-suite).
    pub complete: bool,
    /// Finished runs, sorted by (map, traffic, protocol, seed).
    pub runs: Vec<RunRecord>,
    /// Failed runs among `runs`.
    pub failed_runs: usize,
    /// Per map × traffic level, sorted by (map, traffic).
    pub aggregates: Vec<Aggregate>,
    /// Wall-clock figures of the invocation that wrote the file.
    pub timing: Timing,
}

impl Results {
    /// Reads and checks a results.json.
    pub fn read(path: &Path) -> Result<Self, SuiteError> {
        let text = std::fs::read_to_string(path).map_err(|source| SuiteError::Read {
            path: path.to_owned(),
            source,
        })?;
        let r: Results = serde_json::from_str(&text).map_err(|e| SuiteError::Parse {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        if r.format != FORMAT || r.format_version != FORMAT_VERSION {
            return Err(SuiteError::Parse {
                path: path.to_owned(),
                message: format!(
                    "format `{}` version {}; expected `{FORMAT}` version {FORMAT_VERSION}",
                    r.format, r.format_version
                ),
            });
        }
        Ok(r)
    }

    /// Writes results.json, results.csv and aggregates.csv into `dir`, each atomically.
    pub fn write_all(&self, dir: &Path) -> Result<(), SuiteError> {
        let json = serde_json::to_string_pretty(self).map_err(|e| SuiteError::Parse {
            path: dir.join("results.json"),
            message: e.to_string(),
        })?;
        write_atomic(&dir.join("results.json"), (json + "\n").as_bytes())?;
        write_atomic(&dir.join("results.csv"), &runs_csv(&self.runs))?;
        write_atomic(
            &dir.join("aggregates.csv"),
            &aggregates_csv(&self.aggregates),
        )?;
        Ok(())
    }
}

/// Per-run inputs stored beside a run's summary (`runs/<id>/suite_inputs.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredInputs {
    pub fingerprint: String,
    pub inputs: RunInputs,
}

/// Writes `bytes` to `path` atomically, mode 0644 (see [`crate::supervise::atomic`]), so that
/// a reader (or an interruption) never sees a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SuiteError> {
    Ok(crate::supervise::atomic::write_atomic(path, bytes)?)
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// Column names of results.csv.
pub const RUNS_CSV_HEADER: [&str; 37] = [
    "map",
    "traffic",
    "protocol",
    "seed",
    "status",
    "fuel_g",
    "fuel_g_ke_corrected",
    "fuel_l",
    "l_per_100km",
    "distance_m",
    "travel_time_s",
    "start_speed_mps",
    "end_speed_mps",
    "lane_changes",
    "mandatory_lane_changes",
    "aborted_lane_changes",
    "collisions",
    "red_lights_run",
    "min_gap_m",
    "min_ttc_s",
    "fallback_ticks",
    "planner_ticks",
    "brake_energy_j",
    "ke_price_g_per_kj",
    "ke_price_source",
    "highway_fuel_g",
    "highway_time_s",
    "arterial_discretionary_lane_changes",
    "arterial_mandatory_lane_changes",
    "on_ramp_discretionary_lane_changes",
    "on_ramp_mandatory_lane_changes",
    "highway_discretionary_lane_changes",
    "highway_mandatory_lane_changes",
    "off_ramp_discretionary_lane_changes",
    "off_ramp_mandatory_lane_changes",
    "error",
    "lead_amplitude_mps",
];

fn runs_csv(runs: &[RunRecord]) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    // Writing CSV into memory cannot fail.
    let _ = w.write_record(RUNS_CSV_HEADER);
    for r in runs {
        let mut row = vec![
            r.key.map.clone(),
            r.key.traffic.clone(),
            r.key.protocol.clone(),
            r.key.seed.to_string(),
            r.status.clone(),
        ];
        match &r.metrics {
            Some(m) => {
                row.extend([
                    m.fuel_g.to_string(),
                    m.fuel_g_ke_corrected.to_string(),
                    m.fuel_l.to_string(),
                    m.l_per_100km.to_string(),
                    m.distance_m.to_string(),
                    opt(m.travel_time_s),
                    m.start_speed_mps.to_string(),
                    m.end_speed_mps.to_string(),
                    m.lane_changes.to_string(),
                    m.mandatory_lane_changes.to_string(),
                    m.aborted_lane_changes.to_string(),
                    m.collisions.to_string(),
                    m.red_lights_run.to_string(),
                    opt(m.min_gap_m),
                    opt(m.min_ttc_s),
                    m.fallback_ticks.to_string(),
                    m.planner_ticks.to_string(),
                    opt(m.brake_energy_j),
                    opt(m.ke_price_g_per_kj),
                    m.ke_price_source.clone().unwrap_or_default(),
                    opt(m.highway_fuel_g),
                    opt(m.highway_time_s),
                ]);
                match &m.by_segment_kind {
                    Some(b) => row.extend(b.iter().flat_map(|(_, k)| {
                        [
                            k.discretionary_lane_changes.to_string(),
                            k.mandatory_lane_changes.to_string(),
                        ]
                    })),
                    None => row.extend(std::iter::repeat_n(String::new(), 8)),
                }
            }
            None => row.extend(std::iter::repeat_n(String::new(), 30)),
        }
        row.push(r.error.clone().unwrap_or_default());
        row.push(opt(r.key.lead_amplitude_mps.map(LeadAmplitude::mps)));
        let _ = w.write_record(&row);
    }
    w.into_inner().unwrap_or_default()
}

/// Column names of aggregates.csv (relative figures in %, times in s, gaps in m).
pub const AGGREGATES_CSV_HEADER: [&str; 40] = [
    "map",
    "traffic",
    "paired_seeds",
    "rel_fuel_pct_mean",
    "rel_fuel_pct_sd",
    "rel_fuel_pct_min",
    "rel_fuel_pct_max",
    "rel_fuel_ke_pct_mean",
    "rel_fuel_ke_pct_sd",
    "rel_fuel_ke_pct_min",
    "rel_fuel_ke_pct_max",
    "travel_time_diff_s_mean",
    "travel_time_diff_s_sd",
    "mc_fuel_g_mean",
    "lf_fuel_g_mean",
    "mc_travel_time_s_mean",
    "lf_travel_time_s_mean",
    "mc_lane_changes_mean",
    "lf_lane_changes_mean",
    "mc_mandatory_lane_changes_mean",
    "mc_aborted_lane_changes_mean",
    "collisions_sum",
    "red_lights_run_sum",
    "min_gap_m",
    "min_ttc_s",
    "fallback_ticks_sum",
    "ok_runs",
    "failed_runs",
    "mc_highway_fuel_g_mean",
    "lf_highway_fuel_g_mean",
    "vs_lf_rel_fuel_highway_pct_mean",
    "vs_lf_fuel_per_time_saved_g_per_s",
    "vs_lf_fuel_ke_per_time_saved_g_per_s",
    "vs_acc_rel_fuel_pct_mean",
    "vs_acc_rel_fuel_ke_pct_mean",
    "vs_acc_rel_fuel_highway_pct_mean",
    "vs_acc_travel_time_diff_s_mean",
    "vs_acc_fuel_per_time_saved_g_per_s",
    "vs_acc_fuel_ke_per_time_saved_g_per_s",
    "lead_amplitude_mps",
];

fn aggregates_csv(aggs: &[Aggregate]) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let _ = w.write_record(AGGREGATES_CSV_HEADER);
    for a in aggs {
        let mc = &a.multicruise;
        let lf = &a.lane_following;
        let vs =
            |b: multicruise_planner::Protocol| a.versus.iter().find(|v| v.baseline == b.as_str());
        let vlf = vs(multicruise_planner::Protocol::LaneFollowing);
        let vacc = vs(multicruise_planner::Protocol::LaneFollowingAcc);
        let row = [
            a.map.clone(),
            a.traffic.clone(),
            a.paired_seeds.len().to_string(),
            opt(a.rel_fuel_pct.mean),
            opt(a.rel_fuel_pct.sd),
            opt(a.rel_fuel_pct.min),
            opt(a.rel_fuel_pct.max),
            opt(a.rel_fuel_ke_pct.mean),
            opt(a.rel_fuel_ke_pct.sd),
            opt(a.rel_fuel_ke_pct.min),
            opt(a.rel_fuel_ke_pct.max),
            opt(a.travel_time_diff_s.mean),
            opt(a.travel_time_diff_s.sd),
            opt(mc.fuel_g_mean),
            opt(lf.fuel_g_mean),
            opt(mc.travel_time_s_mean),
            opt(lf.travel_time_s_mean),
            opt(mc.lane_changes_mean),
            opt(lf.lane_changes_mean),
            opt(mc.mandatory_lane_changes_mean),
            opt(mc.aborted_lane_changes_mean),
            a.collisions_sum.to_string(),
            a.red_lights_run_sum.to_string(),
            opt(a.min_gap_m),
            opt(a.min_ttc_s),
            a.fallback_ticks_sum.to_string(),
            a.ok_runs.to_string(),
            a.failed_runs.to_string(),
            opt(mc.highway_fuel_g_mean),
            opt(lf.highway_fuel_g_mean),
            opt(vlf.and_then(|v| v.rel_fuel_highway_pct.mean)),
            opt(vlf.and_then(|v| v.fuel_per_time_saved_g_per_s)),
            opt(vlf.and_then(|v| v.fuel_ke_per_time_saved_g_per_s)),
            opt(vacc.and_then(|v| v.rel_fuel_pct.mean)),
            opt(vacc.and_then(|v| v.rel_fuel_ke_pct.mean)),
            opt(vacc.and_then(|v| v.rel_fuel_highway_pct.mean)),
            opt(vacc.and_then(|v| v.travel_time_diff_s.mean)),
            opt(vacc.and_then(|v| v.fuel_per_time_saved_g_per_s)),
            opt(vacc.and_then(|v| v.fuel_ke_per_time_saved_g_per_s)),
            opt(a.lead_amplitude_mps.map(LeadAmplitude::mps)),
        ];
        let _ = w.write_record(row);
    }
    w.into_inner().unwrap_or_default()
}
