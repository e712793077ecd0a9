//! Driving a speed trace through a vehicle model and measuring fuel economy and trace
//! following.

use std::path::PathBuf;

use crate::fmu::pedal_driver::{PedalDriver, PedalDriverParams};
use crate::fmu::{FmuIdentity, InterfaceKind, Signal, VehicleModel};

use super::driver::{SpeedFollowerParams, accel_command};
use super::error::CycleError;
use super::trace::SpeedTrace;

use crate::stats::units::{self, TWO_MPH_MPS};

/// Parameters of a drive-cycle run.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleParams {
    /// Communication step of the FMU, s. Default 0.01.
    pub step_s: f64,
    /// The speed-following driver.
    pub follower: SpeedFollowerParams,
    /// The pedal driver (pedal-interface FMUs only).
    pub pedal: PedalDriverParams,
    /// Fuel density for volumes, g/L. Default [`units::FUEL_DENSITY_G_PER_L`] (745 g/L).
    pub fuel_density_g_per_l: f64,
    /// Trace tolerance: speed band, m/s. Default 2 mph (EPA, 40 CFR 1066.425).
    pub tolerance_speed_mps: f64,
    /// Trace tolerance: time window, s. Default 1.0 (EPA).
    pub tolerance_time_s: f64,
    /// Minimum total warm-idle time for `idle_fuel_rate_gps`, s. Default 10.
    pub min_idle_time_s: f64,
    /// Largest total time outside the EPA band for which the trace counts as followed, s.
    /// Default 2.0: the bundled FMU is 0.00 s outside on UDDS, HWFET and US06, so 2 s leaves
    /// room for a foreign model's rounding at the band's edge and none for a model that does
    /// not follow (its mpg would describe another drive). A cycle over it fails
    /// (`status: "failed"`), unless the caller accepts it (`--allow-trace-deviation`).
    pub max_time_outside_tolerance_s: f64,
    /// Limits of the FMU's outputs, checked after every step as in a run
    /// ([`crate::sim::invariants::check_step`]: speed, acceleration, fuel rate ≥ 0, cumulative
    /// fuel and distance never decreasing, distance consistent with speed). A step that breaks
    /// one fails the cycle naming the variable, the time and the value.
    pub plausibility: crate::sim::invariants::PlausibilityParams,
}

impl Default for CycleParams {
    fn default() -> Self {
        Self {
            step_s: 0.01,
            follower: SpeedFollowerParams::default(),
            pedal: PedalDriverParams::default(),
            fuel_density_g_per_l: units::FUEL_DENSITY_G_PER_L,
            tolerance_speed_mps: TWO_MPH_MPS,
            tolerance_time_s: 1.0,
            min_idle_time_s: 10.0,
            max_time_outside_tolerance_s: 2.0,
            plausibility: crate::sim::invariants::PlausibilityParams::default(),
        }
    }
}

/// One row of the cycle trace: the state at `time_s` after the step that ended there, with the
/// inputs that were applied during that step (zero in the first row).
#[derive(Debug, Clone, PartialEq)]
pub struct CycleRow {
    pub time_s: f64,
    pub speed_ref_mps: f64,
    pub accel_cmd_mps2: f64,
    /// Values of [`CycleRun::signals`], SI.
    pub values: Vec<f64>,
}

/// Where the fuel figure came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FuelSource {
    /// Difference of the FMU's cumulative `fuel_mass`.
    FuelMass,
    /// Trapezoidal integral of `fuel_rate` at the communication step.
    IntegratedFuelRate,
}

/// The FMU in a summary.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SummaryFmu {
    pub path: PathBuf,
    pub guid: String,
    pub model_name: String,
}

/// `summary.json` of `multicruise cycle`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CycleSummary {
    /// "ok", or "failed" when the trace was not followed (`trace_followed` false and not
    /// accepted by the caller); a cycle that did not finish writes a [`CycleFailure`] instead.
    pub status: &'static str,
    /// Why the cycle failed (the trace not followed), or `None`.
    pub error: Option<String>,
    /// Whether the model followed the trace: `time_outside_tolerance_s` ≤
    /// `max_time_outside_tolerance_s`.
    pub trace_followed: bool,
    /// The allowance [`CycleParams::max_time_outside_tolerance_s`], s.
    pub max_time_outside_tolerance_s: f64,
    /// Fuel used, g.
    pub fuel_g: f64,
    /// Fuel used, L (at `fuel_density_kg_per_l`).
    pub fuel_l: f64,
    pub l_per_100km: f64,
    /// Miles per US gallon.
    pub mpg: f64,
    /// Distance driven by the model, m.
    pub distance_m: f64,
    /// Distance of the trace, m.
    pub trace_distance_m: f64,
    pub max_speed_error_mps: f64,
    pub rms_speed_error_mps: f64,
    /// Time outside the EPA band (±2 mph within ±1 s of the trace), s.
    pub time_outside_tolerance_s: f64,
    /// Mean fuel rate at warm idle (trace at rest for ±1 s after it first moved), g/s.
    pub idle_fuel_rate_gps: Option<f64>,
    /// The same in L/h.
    pub idle_fuel_rate_lph: Option<f64>,
    /// Warm-idle time the idle figure averages over, s.
    pub idle_time_s: f64,
    pub sim_time_s: f64,
    /// Wall-clock time of the simulation loop, s (informational; the only non-deterministic field).
    pub wall_time_s: f64,
    pub step_s: f64,
    pub fuel_density_kg_per_l: f64,
    pub fuel_source: FuelSource,
    pub trace: PathBuf,
    pub fmu: SummaryFmu,
    pub backend: crate::fmu::Backend,
    pub mapping: String,
    pub interface: InterfaceKind,
}

/// A finished cycle: its summary and every step.
#[derive(Debug, Clone)]
pub struct CycleRun {
    pub summary: CycleSummary,
    /// The mapped input and output signals recorded in each row, in [`Signal::ALL`] order.
    pub signals: Vec<Signal>,
    pub rows: Vec<CycleRow>,
}

/// Drives `trace` through `model`. `progress` is told the simulated time after each step.
pub fn run_cycle(
    model: &mut dyn VehicleModel,
    trace: &SpeedTrace,
    params: &CycleParams,
    progress: &mut dyn FnMut(f64),
) -> Result<CycleRun, CycleError> {
    run_cycle_streaming(model, trace, params, progress, &mut |_| Ok(()))
}

/// [`run_cycle`] that also hands every row to `sink` as soon as it exists (e.g. a
/// [`TraceWriter`], so that a crash keeps the trace up to the fault).
pub fn run_cycle_streaming(
    model: &mut dyn VehicleModel,
    trace: &SpeedTrace,
    params: &CycleParams,
    progress: &mut dyn FnMut(f64),
    sink: &mut dyn FnMut(&CycleRow) -> Result<(), CycleError>,
) -> Result<CycleRun, CycleError> {
    let wall = std::time::Instant::now();
    let h = params.step_s;
    let t0 = trace.start_s();
    let steps = ((trace.end_s() - t0) / h + 1e-9).floor() as u64;
    let interface = model.mapping().interface;
    let signals: Vec<Signal> = model
        .mapping()
        .signals
        .iter()
        .map(|s| s.signal)
        .filter(|s| s.direction() != crate::fmu::signal::Direction::Parameter)
        .collect();
    let record = |model: &dyn VehicleModel, t: f64, a_cmd: f64, inputs: &[(Signal, f64)]| {
        let values = signals
            .iter()
            .map(|&s| match s.direction() {
                crate::fmu::signal::Direction::Input => inputs
                    .iter()
                    .find(|(i, _)| *i == s)
                    .map_or(0.0, |(_, v)| *v),
                _ => model.output(s).unwrap_or(f64::NAN),
            })
            .collect();
        CycleRow {
            time_s: t,
            speed_ref_mps: trace.speed(t),
            accel_cmd_mps2: a_cmd,
            values,
        }
    };

    let mut rows = Vec::with_capacity(steps as usize + 1);
    rows.push(record(model, t0, 0.0, &[]));
    sink(&rows[0])?;
    let mut pedal = PedalDriver::new(params.pedal);
    let mut v_prev = model.output(Signal::VehicleSpeed)?;
    for k in 0..steps {
        let t = t0 + k as f64 * h;
        let v = model.output(Signal::VehicleSpeed)?;
        let a_cmd = accel_command(trace, &params.follower, t, v);
        let mut inputs: Vec<(Signal, f64)> = Vec::with_capacity(3);
        match interface {
            InterfaceKind::Acceleration => inputs.push((Signal::AccelDemand, a_cmd)),
            InterfaceKind::Pedal => {
                let measured = if model.has(Signal::VehicleAccel) {
                    model.output(Signal::VehicleAccel)?
                } else if k == 0 {
                    0.0
                } else {
                    (v - v_prev) / h
                };
                let p = pedal.update(a_cmd, measured, h);
                inputs.push((Signal::AcceleratorPedal, p.accelerator));
                inputs.push((Signal::BrakePedal, p.brake));
            }
        }
        if model.has(Signal::RoadGrade) {
            inputs.push((Signal::RoadGrade, 0.0));
        }
        for &(s, x) in &inputs {
            model.set_input(s, x)?;
        }
        v_prev = v;
        let before = step_state(model)?;
        model.do_step(t, h)?;
        let t1 = t0 + (k + 1) as f64 * h;
        check_outputs(model, &before, t1, h, &params.plausibility)?;
        let row = record(model, t1, a_cmd, &inputs);
        sink(&row)?;
        rows.push(row);
        progress(t1 - t0);
    }
    model.terminate()?;
    let wall_time_s = wall.elapsed().as_secs_f64();
    let summary = summarize(
        model.identity(),
        model,
        trace,
        params,
        &signals,
        &rows,
        wall_time_s,
    );
    Ok(CycleRun {
        summary,
        signals,
        rows,
    })
}

/// The outputs [`check_outputs`] compares across a step: speed, cumulative fuel and distance
/// (the last two when mapped).
struct StepState {
    v_mps: f64,
    fuel_mass_g: Option<f64>,
    distance_m: Option<f64>,
}

fn step_state(model: &dyn VehicleModel) -> Result<StepState, CycleError> {
    let opt = |s: Signal| -> Result<Option<f64>, CycleError> {
        Ok(if model.has(s) {
            Some(model.output(s)?)
        } else {
            None
        })
    };
    Ok(StepState {
        v_mps: model.output(Signal::VehicleSpeed)?,
        fuel_mass_g: opt(Signal::FuelMass)?,
        distance_m: opt(Signal::Distance)?,
    })
}

/// The run's plausibility checks of one step's outputs (see [`CycleParams::plausibility`]).
fn check_outputs(
    model: &dyn VehicleModel,
    before: &StepState,
    t1: f64,
    h: f64,
    p: &crate::sim::invariants::PlausibilityParams,
) -> Result<(), CycleError> {
    let after = step_state(model)?;
    let fuel_rate_gps = if model.has(Signal::FuelRate) {
        model.output(Signal::FuelRate)?
    } else {
        0.0
    };
    let o = crate::sim::invariants::StepOutputs {
        time_s: t1,
        h_s: h,
        v0_mps: before.v_mps,
        v1_mps: after.v_mps,
        fuel_rate_gps,
        fuel_mass_g: before.fuel_mass_g.zip(after.fuel_mass_g),
        distance_m: before.distance_m.zip(after.distance_m),
    };
    let name = |s: Signal| match model.mapping().get(s) {
        Some(r) => format!("{} ({})", r.variable, s.name()),
        None => s.name().to_owned(),
    };
    crate::sim::invariants::check_step(&o, p, &name)?;
    Ok(())
}

fn summarize(
    id: &FmuIdentity,
    model: &dyn VehicleModel,
    trace: &SpeedTrace,
    params: &CycleParams,
    signals: &[Signal],
    rows: &[CycleRow],
    wall_time_s: f64,
) -> CycleSummary {
    let h = params.step_s;
    let col = |s: Signal| signals.iter().position(|&x| x == s);
    let speed = col(Signal::VehicleSpeed).expect("vehicle_speed is a required signal");
    let trapezoid = |i: usize| -> f64 {
        rows.windows(2)
            .map(|w| 0.5 * (w[0].values[i] + w[1].values[i]) * (w[1].time_s - w[0].time_s))
            .sum()
    };
    let diff = |i: usize| rows.last().expect("rows").values[i] - rows[0].values[i];
    let (fuel_g, fuel_source) = match col(Signal::FuelMass) {
        Some(i) => (diff(i), FuelSource::FuelMass),
        None => (
            trapezoid(col(Signal::FuelRate).expect("fuel_rate is a required signal")),
            FuelSource::IntegratedFuelRate,
        ),
    };
    let distance_m = col(Signal::Distance).map_or_else(|| trapezoid(speed), diff);
    let fuel_l = units::fuel_volume_l(fuel_g, params.fuel_density_g_per_l);

    let (mut max_err, mut sq, mut outside) = (0.0_f64, 0.0, 0usize);
    for r in rows {
        let v = r.values[speed];
        let e = v - r.speed_ref_mps;
        max_err = max_err.max(e.abs());
        sq += e * e;
        let (lo, hi) = trace.window_extrema(r.time_s, params.tolerance_time_s);
        if v < lo - params.tolerance_speed_mps || v > hi + params.tolerance_speed_mps {
            outside += 1;
        }
    }

    // Warm idle: after the trace first moved, trace at rest over ±1 s, vehicle stopped.
    let fuel_rate = col(Signal::FuelRate);
    let (mut idle_n, mut idle_sum) = (0usize, 0.0);
    if let (Some(first), Some(fr)) = (trace.first_motion_s(), fuel_rate) {
        for r in rows.iter().filter(|r| r.time_s > first) {
            let (_, hi) = trace.window_extrema(r.time_s, 1.0);
            if hi == 0.0 && r.values[speed] < 0.01 {
                idle_n += 1;
                idle_sum += r.values[fr];
            }
        }
    }
    let idle_time_s = idle_n as f64 * h;
    let idle_fuel_rate_gps =
        (idle_time_s >= params.min_idle_time_s).then(|| idle_sum / idle_n as f64);
    let time_outside_tolerance_s = outside as f64 * h;
    let trace_followed = time_outside_tolerance_s <= params.max_time_outside_tolerance_s;
    CycleSummary {
        status: if trace_followed { "ok" } else { "failed" },
        error: (!trace_followed).then(|| {
            trace_not_followed_message(
                time_outside_tolerance_s,
                params.max_time_outside_tolerance_s,
                max_err,
            )
        }),
        trace_followed,
        max_time_outside_tolerance_s: params.max_time_outside_tolerance_s,
        fuel_g,
        fuel_l,
        l_per_100km: units::l_per_100km(fuel_l, distance_m),
        mpg: units::mpg_us(distance_m, fuel_l),
        distance_m,
        trace_distance_m: trace.distance_m(),
        max_speed_error_mps: max_err,
        rms_speed_error_mps: (sq / rows.len() as f64).sqrt(),
        time_outside_tolerance_s,
        idle_fuel_rate_lph: idle_fuel_rate_gps
            .map(|g| units::gps_to_lph(g, params.fuel_density_g_per_l)),
        idle_fuel_rate_gps,
        idle_time_s,
        sim_time_s: rows.last().expect("rows").time_s - rows[0].time_s,
        wall_time_s,
        step_s: h,
        fuel_density_kg_per_l: params.fuel_density_g_per_l / 1000.0,
        fuel_source,
        trace: trace.path.clone(),
        fmu: SummaryFmu {
            path: id.path.clone(),
            guid: id.guid.clone(),
            model_name: id.model_name.clone(),
        },
        backend: id.backend,
        mapping: model.mapping().origin.clone(),
        interface: model.mapping().interface,
    }
}

impl CycleRun {
    /// Writes `dir/trace.csv` and then `dir/summary.json` (creating `dir`), each atomically, so
    /// that a summary implies a complete trace.
    pub fn write(&self, dir: &std::path::Path) -> Result<(), CycleError> {
        let mut w = TraceWriter::create(dir, &self.signals)?;
        for r in &self.rows {
            w.row(r)?;
        }
        w.finish()?;
        write_json_atomic(&dir.join("summary.json"), &self.summary)
    }
}

/// The error of a cycle whose model did not follow the trace: its fuel economy belongs to
/// another drive than the trace's.
pub fn trace_not_followed_message(outside_s: f64, allowed_s: f64, max_err_mps: f64) -> String {
    format!(
        "the FMU did not follow the trace: {outside_s:.2} s outside the EPA band (±2 mph \
         within ±1 s; allowed {allowed_s:.2} s), speed error up to {max_err_mps:.2} m/s; \
         its fuel economy is not the cycle's (check the mapping's units and scales with \
         `multicruise fmu info`; --allow-trace-deviation accepts it)"
    )
}

/// `summary.json` of a cycle that did not finish.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CycleFailure {
    /// "failed" or "interrupted".
    pub status: String,
    pub error: String,
    pub trace: PathBuf,
    pub fmu: Option<PathBuf>,
    pub backend: crate::fmu::Backend,
    /// Simulated time of the last complete trace row [s] (from the trace's start).
    pub sim_time_s: f64,
    /// Rows of the (partial) trace.csv after the header.
    pub trace_rows: u64,
}

/// Writes `value` as pretty JSON atomically.
pub fn write_json_atomic<T: serde::Serialize>(
    path: &std::path::Path,
    value: &T,
) -> Result<(), CycleError> {
    let json = serde_json::to_string_pretty(value).map_err(|e| CycleError::Write {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    crate::supervise::atomic::write_atomic(path, (json + "\n").as_bytes()).map_err(|e| {
        CycleError::Write {
            path: path.to_owned(),
            message: e.to_string(),
        }
    })
}

/// The trace file a cycle streams its rows into before it is complete.
pub const PARTIAL_TRACE: &str = ".trace.csv.partial";

/// Streams trace.csv rows to `DIR/.trace.csv.partial`, flushed whenever a row enters a new
/// simulated second; [`TraceWriter::finish`] moves it to `DIR/trace.csv` atomically.
pub struct TraceWriter {
    dir: PathBuf,
    w: csv::Writer<std::fs::File>,
    second: i64,
}

impl TraceWriter {
    fn werr(&self, e: &dyn std::fmt::Display) -> CycleError {
        CycleError::Write {
            path: self.dir.join("trace.csv"),
            message: e.to_string(),
        }
    }

    /// Creates the partial file with the header row.
    pub fn create(dir: &std::path::Path, signals: &[Signal]) -> Result<Self, CycleError> {
        let werr = |e: &dyn std::fmt::Display| CycleError::Write {
            path: dir.join("trace.csv"),
            message: e.to_string(),
        };
        std::fs::create_dir_all(dir)
            .map_err(|e| werr(&crate::supervise::atomic::describe_io(&e)))?;
        let file = crate::supervise::atomic::create_output(&dir.join(PARTIAL_TRACE))
            .map_err(|e| werr(&crate::supervise::atomic::describe_io(&e)))?;
        let mut w = csv::Writer::from_writer(file);
        let mut header = vec!["time_s", "speed_ref_mps", "accel_cmd_mps2"];
        header.extend(signals.iter().map(|s| s.column()));
        w.write_record(&header).map_err(|e| werr(&e))?;
        Ok(Self {
            dir: dir.to_owned(),
            w,
            second: i64::MIN,
        })
    }

    /// Appends one row.
    pub fn row(&mut self, r: &CycleRow) -> Result<(), CycleError> {
        let second = r.time_s.floor() as i64;
        if second != self.second {
            self.second = second;
            self.w.flush().map_err(|e| self.werr(&e))?;
        }
        let mut buf = Vec::with_capacity(3 + r.values.len());
        buf.push(r.time_s.to_string());
        buf.push(r.speed_ref_mps.to_string());
        buf.push(r.accel_cmd_mps2.to_string());
        buf.extend(r.values.iter().map(|v| v.to_string()));
        self.w.write_record(&buf).map_err(|e| self.werr(&e))
    }

    /// Flushes, fsyncs and renames the file to `DIR/trace.csv`.
    pub fn finish(mut self) -> Result<(), CycleError> {
        self.w.flush().map_err(|e| self.werr(&e))?;
        drop(self.w);
        crate::supervise::atomic::persist(
            &self.dir.join(PARTIAL_TRACE),
            &self.dir.join("trace.csv"),
        )
        .map_err(|e| CycleError::Write {
            path: self.dir.join("trace.csv"),
            message: e.to_string(),
        })
    }
}

/// After a crash: cuts `DIR/.trace.csv.partial` after its last complete line and moves it to
/// `DIR/trace.csv`. Returns the data rows kept and the time of the last one [s], or `None`
/// when there was no partial trace.
pub fn salvage_partial_trace(
    dir: &std::path::Path,
) -> Result<Option<(u64, Option<f64>)>, CycleError> {
    let partial = dir.join(PARTIAL_TRACE);
    let werr = |e: String| CycleError::Write {
        path: dir.join("trace.csv"),
        message: e,
    };
    let bytes = match std::fs::read(&partial) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(werr(crate::supervise::atomic::describe_io(&e))),
    };
    let end = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let text = String::from_utf8_lossy(&bytes[..end]);
    let rows = text.lines().count().saturating_sub(1) as u64;
    let last_time_s = text
        .lines()
        .skip(1)
        .last()
        .and_then(|l| l.split(',').next())
        .and_then(|t| t.parse().ok());
    crate::supervise::atomic::write_atomic(&dir.join("trace.csv"), &bytes[..end])
        .map_err(|e| werr(e.to_string()))?;
    let _ = std::fs::remove_file(&partial);
    Ok(Some((rows, last_time_s)))
}
