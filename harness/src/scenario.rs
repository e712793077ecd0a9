//! One scenario run (`multicruise run`): map × traffic × protocol × seed with an FMU, written
//! to `DIR/run.mcap` and `DIR/summary.json`. Nothing is lost: a run that fails still writes its
//! summary (status "failed" with the error) and a finished MCAP file.

use std::path::{Path, PathBuf};

use multicruise_planner::{FuelTable, PlannerParams, Protocol, build_planner};
use multicruise_world::{Map, SegmentKind, TrafficPreset, TrafficPresets, World};
use serde::{Deserialize, Serialize};

use crate::fmu::pedal_driver::PedalDriverParams;
use crate::fmu::{self, Backend, FmuIdentity, Mapping, ModelStart, Signal, VehicleModel};
use crate::lead_amplitude::LeadAmplitude;
use crate::recorder::Recorder;
use crate::sim::by_kind::BySegmentKind;
use crate::sim::{CoSimParams, CoSimulation, RunFigures};
use crate::stats::energy::{
    KePriceSource, ke_corrected_fuel_g, ke_price, ke_price_from_table_g_per_j,
    kinetic_energy_change_j,
};
use crate::stats::units;

/// The bundled fuel table F(v, a), calibrated from the bundled FMU by `multicruise calibrate`.
pub const BUNDLED_FUEL_TABLE: &str = include_str!("../data/fuel_table_vdpt.csv");

/// What to run.
#[derive(Debug, Clone)]
pub struct ScenarioSpec {
    pub map: PathBuf,
    pub traffic_presets: PathBuf,
    pub traffic: String,
    pub protocol: Protocol,
    pub seed: u64,
    /// The unsteady lead's amplitude (`--lead-amplitude-mps`); `None` = as the map file says.
    pub lead_amplitude_mps: Option<LeadAmplitude>,
    /// The traffic window (`--traffic-window on`); `None` = the whole route's traffic.
    pub traffic_window: Option<multicruise_world::TrafficWindow>,
    pub fmu: PathBuf,
    pub fmu_map: Option<PathBuf>,
    pub backend: Backend,
    /// Fuel table CSV; `None` = the bundled one.
    pub fuel_table: Option<PathBuf>,
    /// Planner parameter overrides (TOML, any subset of [`PlannerParams`]).
    pub planner_params: Option<PathBuf>,
    pub cosim: CoSimParams,
    pub out: PathBuf,
}

/// `summary.json` (docs/design.md §7), written by [`write_summary`] and read back by
/// `multicruise report` (unknown fields are ignored; fields marked `default` may be missing in
/// summaries of older versions).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunSummary {
    pub map: String,
    #[serde(default)]
    pub map_file: PathBuf,
    pub traffic: String,
    pub protocol: Protocol,
    pub seed: u64,
    /// The unsteady lead's amplitude [m/s] a sweep set (`--lead-amplitude-mps`); absent when
    /// the map's own amplitude was used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lead_amplitude_mps: Option<LeadAmplitude>,
    /// The traffic window of a windowed run (`--traffic-window on`): extents \[m\]; absent
    /// when the whole route's traffic was simulated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub traffic_window: Option<multicruise_world::TrafficWindow>,
    #[serde(default)]
    pub fmu: Option<FmuIdentity>,
    /// The variable mapping used: path as given and content digest (64-bit FNV-1a, as in
    /// results.json); `None` = the bundled FMU's mapping (harness/data/vdpt.map.toml), and in
    /// older summaries.
    #[serde(default)]
    pub fmu_map: Option<MappingFile>,
    #[serde(default)]
    pub fuel_table: String,
    pub status: String,
    #[serde(default)]
    pub error: Option<String>,
    pub fuel_g: f64,
    #[serde(default)]
    pub fuel_l: f64,
    #[serde(default)]
    pub fuel_rate_integral_g: f64,
    /// Energy the friction brakes dissipated [J], when the FMU's `brake_force` is mapped.
    #[serde(default)]
    pub brake_energy_j: Option<f64>,
    /// What run.mcap recorded (`--record`).
    #[serde(default)]
    pub record_level: crate::sim::params::RecordLevel,
    pub fuel_g_ke_corrected: f64,
    /// The price of kinetic energy in `fuel_g_ke_corrected` [g/kJ] and where it came from
    /// (`fuel_table`: derived from the run's fuel table over its start and end speeds;
    /// `fixed`: `CoSimParams::ke_fuel_g_per_j`). `None` in older summaries.
    #[serde(default)]
    pub ke_price_g_per_kj: Option<f64>,
    #[serde(default)]
    pub ke_price_source: Option<KePriceSource>,
    /// Vehicle mass of the kinetic-energy correction [kg] (the FMU's `mass` parameter where it
    /// declares one, else `CoSimParams::ke_mass_kg`). `None` in older summaries.
    #[serde(default)]
    pub ke_mass_kg: Option<f64>,
    /// Fuel [g], time [s] and completed lane changes per segment kind of the map (arterial,
    /// on_ramp, highway, off_ramp; [`crate::sim::by_kind`]). `None` in older summaries.
    #[serde(default)]
    pub by_segment_kind: Option<BySegmentKind>,
    pub distance_m: f64,
    #[serde(default)]
    pub route_length_m: f64,
    /// Facts of the map's route (`None` if the map did not load, and in older summaries).
    #[serde(default)]
    pub route: Option<RouteFacts>,
    #[serde(default)]
    pub travel_time_s: Option<f64>,
    #[serde(default)]
    pub l_per_100km: f64,
    #[serde(default)]
    pub mpg: f64,
    #[serde(default)]
    pub start_speed_mps: f64,
    #[serde(default)]
    pub end_speed_mps: f64,
    #[serde(default)]
    pub lane_changes: u32,
    #[serde(default)]
    pub mandatory_lane_changes: u32,
    #[serde(default)]
    pub aborted_lane_changes: u32,
    #[serde(default)]
    pub min_time_between_lane_changes_s: Option<f64>,
    #[serde(default)]
    pub collisions: usize,
    #[serde(default)]
    pub collision_events: Vec<crate::sim::safety::Collision>,
    /// Stop lines crossed on red (a run with any is failed, with the first as its error).
    #[serde(default)]
    pub red_lights_run: u32,
    #[serde(default)]
    pub min_gap_m: Option<f64>,
    #[serde(default)]
    pub min_ttc_s: Option<f64>,
    #[serde(default)]
    pub fallback_ticks: u64,
    #[serde(default)]
    pub planner_ticks: u64,
    #[serde(default)]
    pub sim_time_s: f64,
    #[serde(default)]
    pub wall_time_s: f64,
    #[serde(default)]
    pub real_time_factor: f64,
    /// The run's MCAP file, relative to the run folder (empty in summaries that lack it).
    #[serde(default)]
    pub mcap: PathBuf,
    #[serde(default)]
    pub mcap_message_counts: std::collections::BTreeMap<String, u64>,
}

impl RunSummary {
    /// Whether the run finished (status "ok").
    pub fn ok(&self) -> bool {
        self.status == "ok"
    }
}

/// A mapping file a run used: path as given and content digest.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct MappingFile {
    pub path: PathBuf,
    /// 64-bit FNV-1a of the file's bytes ([`crate::digest::fnv1a_hex`]).
    pub digest: String,
}

impl MappingFile {
    /// The file at `path` (as given) with its digest; `None` if it cannot be read.
    pub fn of(path: &Path) -> Option<Self> {
        std::fs::read(path).ok().map(|bytes| Self {
            path: path.to_owned(),
            digest: crate::digest::fnv1a_hex(&bytes),
        })
    }
}

/// What the summary records as the fuel table when none is given: the bundled table, which is
/// the sedan's (the bundled FMU's), whatever FMU the run uses.
pub const BUNDLED_FUEL_TABLE_NAME: &str = "bundled (sedan: harness/data/fuel_table_vdpt.csv)";

/// Facts of a map's route, recorded in each summary so that the report needs no map file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RouteFacts {
    /// Length of the route [m].
    pub length_m: f64,
    /// Length of its highway segments [m].
    pub highway_m: f64,
    /// Highest speed limit of its highway segments [m/s] (`None` without highway).
    pub highway_speed_limit_mps: Option<f64>,
    /// Number of signalised intersections [–].
    pub signals: usize,
}

impl RouteFacts {
    /// The facts of `map`'s route.
    pub fn of(map: &Map) -> Self {
        let highway_speed_limit_mps = map
            .segments
            .iter()
            .filter(|s| s.kind == SegmentKind::Highway)
            .map(|s| s.speed_limit_mps)
            .reduce(f64::max);
        Self {
            length_m: map.length_m(),
            highway_m: map.length_of_kind_m(SegmentKind::Highway),
            highway_speed_limit_mps,
            signals: map.signals.len(),
        }
    }
}

/// Errors that stop a scenario before it can run, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error(transparent)]
    Map(#[from] multicruise_world::MapError),
    #[error("{file}: {source}")]
    Preset {
        file: PathBuf,
        source: multicruise_world::traffic::UnknownPreset,
    },
    #[error(transparent)]
    Fmu(#[from] fmu::FmuError),
    #[error("cannot read {file}: {source}")]
    Read {
        file: PathBuf,
        source: std::io::Error,
    },
    #[error("{file}: {source}")]
    FuelTable {
        file: String,
        source: multicruise_planner::FuelTableError,
    },
    #[error("{file}: {message}")]
    PlannerParams { file: PathBuf, message: String },
    #[error("--lead-amplitude-mps: {file}: {source}")]
    LeadAmplitude {
        file: PathBuf,
        source: multicruise_world::MapOverrideError,
    },
    #[error("cannot write {file}: {source}")]
    Write {
        file: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Record(#[from] crate::recorder::RecordError),
    #[error("{source}{}", run_error.as_ref().map_or(String::new(), |e| format!(" (the run itself had failed: {e})")))]
    Summary {
        source: crate::supervise::atomic::WriteError,
        run_error: Option<String>,
    },
}

fn read(file: &Path) -> Result<String, ScenarioError> {
    std::fs::read_to_string(file).map_err(|source| ScenarioError::Read {
        file: file.to_owned(),
        source,
    })
}

/// Loads the fuel table: `path` or the bundled one.
pub fn load_fuel_table(path: Option<&Path>) -> Result<(FuelTable, String), ScenarioError> {
    match path {
        Some(p) => {
            let text = read(p)?;
            let t = FuelTable::from_csv_str(&text).map_err(|source| ScenarioError::FuelTable {
                file: p.display().to_string(),
                source,
            })?;
            Ok((t, p.display().to_string()))
        }
        None => {
            let t = FuelTable::from_csv_str(BUNDLED_FUEL_TABLE).map_err(|source| {
                ScenarioError::FuelTable {
                    file: "bundled harness/data/fuel_table_vdpt.csv".into(),
                    source,
                }
            })?;
            Ok((t, BUNDLED_FUEL_TABLE_NAME.into()))
        }
    }
}

/// Planner parameters: defaults, overridden by the TOML file if given (unknown keys rejected).
pub fn load_planner_params(path: Option<&Path>) -> Result<PlannerParams, ScenarioError> {
    let Some(p) = path else {
        return Ok(PlannerParams::default());
    };
    let text = read(p)?;
    // Overrides merge over the defaults' TOML form, so a file may name any subset of fields.
    let mut base = toml::Table::try_from(PlannerParams::default()).map_err(|e| {
        ScenarioError::PlannerParams {
            file: p.to_owned(),
            message: e.to_string(),
        }
    })?;
    let over: toml::Table = toml::from_str(&text).map_err(|e| ScenarioError::PlannerParams {
        file: p.to_owned(),
        message: e.to_string(),
    })?;
    merge(&mut base, over, "", p)?;
    base.try_into()
        .map_err(|e: toml::de::Error| ScenarioError::PlannerParams {
            file: p.to_owned(),
            message: e.to_string(),
        })
}

fn merge(
    base: &mut toml::Table,
    over: toml::Table,
    prefix: &str,
    file: &Path,
) -> Result<(), ScenarioError> {
    for (k, v) in over {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o, &path, file)?,
            (Some(slot), v) => *slot = v,
            (None, _) => {
                let known: Vec<&str> = base.keys().map(String::as_str).collect();
                return Err(ScenarioError::PlannerParams {
                    file: file.to_owned(),
                    message: format!(
                        "unknown planner parameter `{path}`; allowed here: {}",
                        known.join(", ")
                    ),
                });
            }
        }
    }
    Ok(())
}

impl RunSummary {
    /// The summary of a run of `spec` that has not produced anything yet: status "failed",
    /// every figure zero. The worker fills it in; a supervisor writes it for a worker that died.
    pub fn new(spec: &ScenarioSpec) -> Self {
        RunSummary {
            map: spec
                .map
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            map_file: spec.map.clone(),
            traffic: spec.traffic.clone(),
            protocol: spec.protocol,
            seed: spec.seed,
            lead_amplitude_mps: spec.lead_amplitude_mps,
            traffic_window: spec.traffic_window,
            fmu: None,
            fmu_map: None,
            fuel_table: String::new(),
            status: "failed".into(),
            error: None,
            fuel_g: 0.0,
            fuel_l: 0.0,
            fuel_rate_integral_g: 0.0,
            brake_energy_j: None,
            record_level: spec.cosim.record,
            fuel_g_ke_corrected: 0.0,
            ke_price_g_per_kj: None,
            ke_price_source: None,
            ke_mass_kg: None,
            by_segment_kind: None,
            distance_m: 0.0,
            route_length_m: 0.0,
            route: None,
            travel_time_s: None,
            l_per_100km: 0.0,
            mpg: 0.0,
            start_speed_mps: 0.0,
            end_speed_mps: 0.0,
            lane_changes: 0,
            mandatory_lane_changes: 0,
            aborted_lane_changes: 0,
            min_time_between_lane_changes_s: None,
            collisions: 0,
            collision_events: Vec::new(),
            red_lights_run: 0,
            min_gap_m: None,
            min_ttc_s: None,
            fallback_ticks: 0,
            planner_ticks: 0,
            sim_time_s: 0.0,
            wall_time_s: 0.0,
            real_time_factor: 0.0,
            mcap: PathBuf::from("run.mcap"),
            mcap_message_counts: Default::default(),
        }
    }
}

/// Summary status of a run stopped by SIGINT/SIGTERM.
pub const STATUS_INTERRUPTED: &str = "interrupted";

/// `spec` with every path made absolute against the current folder, so that nothing depends
/// on the working directory later (FMPy changes it while loading a binary and does not change
/// it back when the load fails).
pub fn absolute_spec(spec: &ScenarioSpec) -> ScenarioSpec {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_owned());
    ScenarioSpec {
        map: abs(&spec.map),
        traffic_presets: abs(&spec.traffic_presets),
        fmu: abs(&spec.fmu),
        fmu_map: spec.fmu_map.as_deref().map(abs),
        fuel_table: spec.fuel_table.as_deref().map(abs),
        planner_params: spec.planner_params.as_deref().map(abs),
        out: abs(&spec.out),
        ..spec.clone()
    }
}

/// Removes a previous run's `file` so that it cannot be mistaken for this run's.
pub fn remove_stale(file: &Path) -> Result<(), ScenarioError> {
    match std::fs::remove_file(file) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(source) => Err(ScenarioError::Write {
            file: file.to_owned(),
            source,
        }),
    }
}

/// Runs one scenario and writes its summary and MCAP into `spec.out`. Returns the summary
/// (status "failed" on any run-time error, "interrupted" after SIGINT/SIGTERM); `Err` only when
/// the output cannot be written, and then the error also names the run's own error, if any.
///
/// Order: the previous summary.json is removed first; run.mcap is finished and fsynced; then
/// summary.json is written atomically, so a summary with status "ok" implies a complete MCAP.
pub fn run_scenario(
    spec: &ScenarioSpec,
    progress: &mut dyn FnMut(f64, f64),
) -> Result<RunSummary, ScenarioError> {
    // The summary names the files as given; everything else uses absolute paths.
    let mut summary = RunSummary::new(spec);
    let given_fmu_map = spec.fmu_map.clone();
    let spec = &absolute_spec(spec);
    std::fs::create_dir_all(&spec.out).map_err(|source| ScenarioError::Write {
        file: spec.out.clone(),
        source,
    })?;
    let summary_path = spec.out.join("summary.json");
    remove_stale(&summary_path)?;
    let beacon = crate::supervise::beacon();
    if let Some(b) = beacon {
        b.set(crate::supervise::beacon::Phase::Setup, 0.0);
    }
    let wall = std::time::Instant::now();
    let mcap_path = spec.out.join("run.mcap");
    let mut rec = Recorder::create(&mcap_path)?;
    let outcome = execute(spec, given_fmu_map, &mut rec, &mut summary, progress);
    if let Some(b) = beacon {
        b.set(crate::supervise::beacon::Phase::Finish, summary.sim_time_s);
    }
    if let Err(e) = &outcome {
        let interrupted = e
            .downcast_ref::<crate::sim::RunError>()
            .is_some_and(|r| matches!(r, crate::sim::RunError::Interrupted { .. }));
        summary.status = if interrupted {
            STATUS_INTERRUPTED.into()
        } else {
            "failed".into()
        };
        summary.error = Some(crate::errors::error_chain(&**e));
    }
    summary.mcap_message_counts = rec.message_counts().clone();
    let finished = rec.finish();
    if let Err(e) = &finished {
        // The figures are still worth writing; the MCAP error becomes the run's error.
        summary.status = "failed".into();
        let text = crate::errors::error_chain(e);
        summary.error = Some(match summary.error.take() {
            Some(run) => format!("{run}; then {text}"),
            None => text,
        });
    }
    summary.wall_time_s = wall.elapsed().as_secs_f64();
    summary.real_time_factor = if summary.wall_time_s > 0.0 {
        summary.sim_time_s / summary.wall_time_s
    } else {
        0.0
    };
    write_summary(&summary_path, &summary)?;
    finished?;
    Ok(summary)
}

/// Writes a summary as pretty JSON, atomically (temp + fsync + rename, mode 0644). The error
/// names the file, the OS cause (ENOSPC, EROFS, …) and the run's own error if it had one.
pub fn write_summary(path: &Path, s: &RunSummary) -> Result<(), ScenarioError> {
    let text = serde_json::to_string_pretty(s).expect("summary serialises");
    crate::supervise::atomic::write_atomic(path, (text + "\n").as_bytes()).map_err(|source| {
        ScenarioError::Summary {
            source,
            run_error: s.error.clone(),
        }
    })
}

fn execute(
    spec: &ScenarioSpec,
    given_fmu_map: Option<PathBuf>,
    rec: &mut Recorder,
    summary: &mut RunSummary,
    progress: &mut dyn FnMut(f64, f64),
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let map = Map::load(&spec.map)?;
    let map = match spec.lead_amplitude_mps {
        Some(a) => {
            map.with_lead_amplitude(a.mps())
                .map_err(|source| ScenarioError::LeadAmplitude {
                    file: spec.map.clone(),
                    source,
                })?
        }
        None => map,
    };
    summary.map = map.name.clone();
    summary.route_length_m = map.length_m();
    summary.route = Some(RouteFacts::of(&map));
    // A map without background traffic needs no presets file (the preset would be ignored).
    let preset = if map.background_traffic {
        let presets = TrafficPresets::load(&spec.traffic_presets)?;
        presets
            .get(&spec.traffic)
            .map_err(|source| ScenarioError::Preset {
                file: spec.traffic_presets.clone(),
                source,
            })?
    } else {
        TrafficPreset::none()
    };
    let (table, table_name) = load_fuel_table(spec.fuel_table.as_deref())?;
    summary.fuel_table = table_name;
    let params = load_planner_params(spec.planner_params.as_deref())?;
    let mut cosim = spec.cosim.clone();
    cosim.lane_change_duration_s = params.lane_change.duration_s;
    let ke_table = table.clone();
    let planner = build_planner(spec.protocol, params, table)?;
    let mapping = match &spec.fmu_map {
        Some(p) => {
            let bytes = std::fs::read(p).map_err(|source| ScenarioError::Read {
                file: p.clone(),
                source,
            })?;
            summary.fmu_map = Some(MappingFile {
                path: given_fmu_map.unwrap_or_else(|| p.clone()),
                digest: crate::digest::fnv1a_hex(&bytes),
            });
            Mapping::load(p)?
        }
        None => fmu::bundled_mapping(),
    };
    let start = ModelStart {
        start_time_s: 0.0,
        parameter_signals: vec![(Signal::InitialSpeed, map.ego_start.speed_mps)],
    };
    let archive = fmu::FmuArchive::open(&spec.fmu).map_err(fmu::FmuError::from)?;
    archive.runnable_interface().map_err(fmu::FmuError::from)?;
    let resolved = mapping.resolve(&archive.description, &spec.fmu)?;
    // The kinetic-energy correction uses the FMU's own vehicle mass where it declares one.
    if let Some(m) = vehicle_mass_kg(&archive.description) {
        cosim.ke_mass_kg = m;
    }
    let beacon = crate::supervise::beacon();
    if let Some(b) = beacon {
        b.set(crate::supervise::beacon::Phase::Instantiate, 0.0);
    }
    // FMPy changes the working directory while loading the binary and leaves it changed when
    // the load fails; every path here is absolute, and the folder is restored for the caller.
    let cwd = std::env::current_dir().ok();
    let model = fmu::FmuModel::instantiate(&archive, resolved, spec.backend, &start);
    if let Some(c) = cwd {
        let _ = std::env::set_current_dir(c);
    }
    let mut model = model?;
    if let Some(b) = beacon {
        b.set(crate::supervise::beacon::Phase::Harness, 0.0);
    }
    summary.fmu = Some(model.identity().clone());
    let mut guarded = crate::supervise::guard::Guarded::new(&mut model, beacon);
    let world = World::with_window(
        &map,
        &preset,
        spec.seed,
        multicruise_world::TrafficParams::default(),
        spec.traffic_window,
    )?;
    let sim = CoSimulation {
        params: cosim.clone(),
        world,
        planner,
        model: &mut guarded as &mut dyn VehicleModel,
        pedal: PedalDriverParams::default(),
    };
    let (fig, error) = sim.run(rec, progress);
    fill(summary, &fig, &cosim, &ke_table);
    match error {
        None => {
            summary.status = "ok".into();
            Ok(())
        }
        Some(e) => Err(Box::new(e)),
    }
}

/// Start value of a parameter named `mass` with unit kg, if the model declares one.
fn vehicle_mass_kg(md: &fmu::description::ModelDescription) -> Option<f64> {
    md.variables
        .iter()
        .find(|v| v.name == "mass" && v.unit.as_deref().is_none_or(|u| u == "kg"))
        .and_then(|v| v.start.as_deref())
        .and_then(|s| s.trim().parse().ok())
        .filter(|m: &f64| *m > 0.0)
}

/// The price of the run's kinetic energy: from `table` over the run's start and end speeds
/// (accelerations 0, 0.25, … up to `p.ke_fit_accel_max_mps2`), or the fixed one.
fn run_ke_price(
    f: &RunFigures,
    p: &CoSimParams,
    table: &FuelTable,
) -> crate::stats::energy::KePrice {
    let accels: Vec<f64> = (0..)
        .map(|i| f64::from(i) * 0.25)
        .take_while(|a| *a <= p.ke_fit_accel_max_mps2 + 1e-9)
        .collect();
    let rate = |v: f64, a: f64| table.rate_gps(v, a);
    let derived = (p.ke_price == KePriceSource::FuelTable)
        .then(|| {
            ke_price_from_table_g_per_j(
                &rate,
                &accels,
                p.ke_mass_kg,
                f.start_speed_mps,
                f.end_speed_mps,
            )
        })
        .flatten();
    ke_price(p.ke_price, derived, p.ke_fuel_g_per_j)
}

fn fill(s: &mut RunSummary, f: &RunFigures, p: &CoSimParams, table: &FuelTable) {
    s.fuel_g = f.fuel_mass_g.unwrap_or(f.fuel_rate_integral_g);
    s.fuel_rate_integral_g = f.fuel_rate_integral_g;
    s.brake_energy_j = f.brake_energy_j;
    s.fuel_l = units::fuel_volume_l(s.fuel_g, units::FUEL_DENSITY_G_PER_L);
    let d_ke_j = kinetic_energy_change_j(p.ke_mass_kg, f.start_speed_mps, f.end_speed_mps);
    let price = run_ke_price(f, p, table);
    s.fuel_g_ke_corrected = ke_corrected_fuel_g(s.fuel_g, d_ke_j, price.g_per_j);
    s.ke_price_g_per_kj = Some(price.g_per_j * 1000.0);
    s.ke_price_source = Some(price.source);
    s.ke_mass_kg = Some(p.ke_mass_kg);
    s.by_segment_kind = Some(f.by_segment_kind);
    s.distance_m = f.distance_m;
    s.travel_time_s = f.travel_time_s;
    s.l_per_100km = units::l_per_100km(s.fuel_l, f.distance_m);
    s.mpg = units::mpg_us(f.distance_m, s.fuel_l);
    s.start_speed_mps = f.start_speed_mps;
    s.end_speed_mps = f.end_speed_mps;
    s.lane_changes = f.lane_changes;
    s.mandatory_lane_changes = f.mandatory_lane_changes;
    s.aborted_lane_changes = f.aborted_lane_changes;
    s.min_time_between_lane_changes_s = f.min_time_between_lane_changes_s;
    s.collisions = f.collisions.len();
    s.collision_events = f.collisions.clone();
    s.red_lights_run = f.red_lights_run;
    s.min_gap_m = f.min_gap_m;
    s.min_ttc_s = f.min_ttc_s;
    s.fallback_ticks = f.fallback_ticks;
    s.planner_ticks = f.planner_ticks;
    s.sim_time_s = f.sim_time_s;
}
