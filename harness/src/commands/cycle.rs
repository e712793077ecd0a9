//! `multicruise cycle`: a speed trace through the vehicle FMU, supervised like `run`
//! (see [`crate::supervise`]): the command starts a worker process that does the cycle.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;

use super::args::FmuArgs;
use super::run::worker_exit_code;
use super::{CliError, progress};
use crate::cycle::run::{CycleFailure, TraceWriter, run_cycle_streaming, write_json_atomic};
use crate::cycle::{CycleParams, SpeedTrace};
use crate::errors::error_chain;
use crate::fmu::{self, ModelStart, Signal};
use crate::supervise;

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
    /// Accept a model that did not follow the trace. Without it, a cycle with more than
    /// `--max-outside-s` seconds outside the EPA band (±2 mph within ±1 s) fails (summary.json
    /// status "failed", exit status 1): its mpg would belong to another drive. With it, the
    /// cycle succeeds, summary.json says `trace_followed: false` and a warning is printed.
    #[arg(long)]
    pub allow_trace_deviation: bool,
    /// Largest total time outside the EPA band for the trace to count as followed [s].
    #[arg(long, value_name = "S", default_value_t = CycleParams::default().max_time_outside_tolerance_s)]
    pub max_outside_s: f64,
    /// Internal: run as the supervised worker process (see harness/src/supervise).
    #[arg(long, hide = true)]
    pub worker: bool,
}

impl CycleArgs {
    /// The worker's command line (paths as given; the worker runs in the same folder).
    fn worker_args(&self, out: &Path) -> Vec<OsString> {
        let mut a: Vec<OsString> =
            vec!["cycle".into(), "--trace".into(), self.trace.clone().into()];
        if let Some(p) = &self.fmu.fmu {
            a.extend(["--fmu".into(), p.clone().into()]);
        }
        if let Some(p) = &self.fmu.fmu_map {
            a.extend(["--fmu-map".into(), p.clone().into()]);
        }
        if self.allow_trace_deviation {
            a.push("--allow-trace-deviation".into());
        }
        a.extend([
            "--max-outside-s".into(),
            self.max_outside_s.to_string().into(),
            "--backend".into(),
            self.fmu.backend.as_str().into(),
            "--out".into(),
            out.into(),
            "--worker".into(),
        ]);
        a
    }

    /// The wall-clock limit: `--timeout-s` (0 = none) or the default from the trace length.
    fn timeout_s(&self) -> Option<f64> {
        if let Some(t) = self.timeout_s {
            return (t > 0.0).then_some(t);
        }
        let p = supervise::SuperviseParams::default();
        let duration = SpeedTrace::read(&self.trace).map_or(0.0, |t| t.end_s() - t.start_s());
        Some(p.cycle_timeout_base_s + p.cycle_timeout_per_sim_s * duration)
    }

    /// The FMU as an absolute path, when given.
    fn fmu_absolute(&self) -> Option<PathBuf> {
        self.fmu
            .fmu
            .as_deref()
            .map(|p| std::path::absolute(p).unwrap_or_else(|_| p.to_owned()))
    }
}

/// Runs `multicruise cycle`: the supervisor, or with `--worker` the cycle itself.
pub fn run(args: CycleArgs) -> Result<ExitCode, CliError> {
    if args.worker {
        worker(args)
    } else {
        supervise_cycle(&args)
    }
}

/// The supervisor: on a worker that could not finish, salvages the trace and writes a failed
/// summary naming the cause.
fn supervise_cycle(args: &CycleArgs) -> Result<ExitCode, CliError> {
    let (dir, mut lock) = supervise::prepare(&args.out, "cycle")?;
    let _ = std::fs::remove_file(dir.join("trace.csv"));
    let timeout = args.timeout_s();
    let spec = supervise::worker_spec(&dir, args.worker_args(&dir), timeout, &lock)?;
    let end = supervise::run_worker(&spec, &mut lock, "cycle")?;
    let at = supervise::beacon::read(&dir);
    supervise::clean_up(&dir);
    let summary_path = dir.join("summary.json");
    if summary_path.is_file() && !end.timed_out && !end.killed {
        return Ok(worker_exit_code(&end));
    }
    let (status, mut error) = supervise::cause::describe(&end, at, timeout);
    let (rows, last_t) = match crate::cycle::run::salvage_partial_trace(&dir) {
        Ok(Some((rows, t))) => (rows, t),
        Ok(None) => (0, None),
        Err(e) => {
            error = format!("{error}; {e}");
            (0, None)
        }
    };
    let failure = CycleFailure {
        status: status.into(),
        error: error.clone(),
        trace: args.trace.clone(),
        fmu: args.fmu_absolute(),
        backend: args.fmu.backend,
        sim_time_s: at
            .map(|a| a.1)
            .filter(|t| t.is_finite())
            .or(last_t)
            .unwrap_or(0.0),
        trace_rows: rows,
    };
    write_json_atomic(&summary_path, &failure)?;
    Err(CliError::RunFailed { out: dir, error })
}

/// `multicruise cycle --worker`: runs the cycle, streaming trace.csv; on success writes the
/// trace and then summary.json; on failure the rows so far and a failed summary.
fn worker(args: CycleArgs) -> Result<ExitCode, CliError> {
    let out = std::path::absolute(&args.out).unwrap_or_else(|_| args.out.clone());
    supervise::become_worker(&out).map_err(|source| CliError::Write {
        path: out.clone(),
        source,
    })?;
    let beacon = supervise::beacon();
    let set = |p: supervise::beacon::Phase, t: f64| {
        if let Some(b) = beacon {
            b.set(p, t);
        }
    };
    set(supervise::beacon::Phase::Setup, 0.0);
    let failed = |error: String, sim_time_s: f64, rows: u64| -> Result<ExitCode, CliError> {
        let status = match supervise::signals::requested() {
            Some(_) => crate::scenario::STATUS_INTERRUPTED,
            None => "failed",
        };
        let f = CycleFailure {
            status: status.into(),
            error: error.clone(),
            trace: args.trace.clone(),
            fmu: args.fmu_absolute(),
            backend: args.fmu.backend,
            sim_time_s,
            trace_rows: rows,
        };
        write_json_atomic(&out.join("summary.json"), &f)?;
        Err(CliError::RunFailed {
            out: out.clone(),
            error,
        })
    };
    let trace = match SpeedTrace::read(&args.trace) {
        Ok(t) => t,
        Err(e) => return failed(error_chain(&e), 0.0, 0),
    };
    let path = match args.fmu.fmu_path() {
        Ok(p) => std::path::absolute(&p).unwrap_or(p),
        Err(e) => return failed(error_chain(&e), 0.0, 0),
    };
    let mapping = match args.fmu.mapping() {
        Ok(m) => m,
        Err(e) => return failed(error_chain(&e), 0.0, 0),
    };
    let start = ModelStart {
        start_time_s: trace.start_s(),
        parameter_signals: vec![(Signal::InitialSpeed, trace.speed(trace.start_s()))],
    };
    set(supervise::beacon::Phase::Instantiate, 0.0);
    let cwd = std::env::current_dir().ok();
    let model = fmu::open(&path, &mapping, args.fmu.backend, &start);
    if let Some(c) = cwd {
        let _ = std::env::set_current_dir(c);
    }
    let mut model = match model {
        Ok(m) => m,
        Err(e) => return failed(error_chain(&e), 0.0, 0),
    };
    set(supervise::beacon::Phase::Harness, 0.0);
    let mut guarded = supervise::guard::Guarded::new(&mut model, beacon);
    let signals: Vec<Signal> = crate::fmu::VehicleModel::mapping(&guarded)
        .signals
        .iter()
        .map(|s| s.signal)
        .filter(|s| s.direction() != crate::fmu::signal::Direction::Parameter)
        .collect();
    let mut writer = TraceWriter::create(&out, &signals)?;
    if args.max_outside_s.is_nan() || args.max_outside_s < 0.0 {
        return failed(
            format!(
                "--max-outside-s {}: must be a number of seconds ≥ 0",
                args.max_outside_s
            ),
            0.0,
            0,
        );
    }
    let params = CycleParams {
        max_time_outside_tolerance_s: args.max_outside_s,
        ..CycleParams::default()
    };
    let (t0, duration_s) = (trace.start_s(), trace.end_s() - trace.start_s());
    let name = args
        .trace
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let bar = progress::permille("cycle", name);
    let (mut rows, mut last_t) = (0u64, 0.0);
    let result = {
        let mut on_progress = |t: f64| progress::set_fraction(&bar, t - t0, duration_s);
        let mut sink = |r: &crate::cycle::run::CycleRow| {
            if let Some(sig) = supervise::signals::requested() {
                return Err(crate::cycle::CycleError::Interrupted {
                    signal: supervise::signals::name(sig),
                    time_s: r.time_s - t0,
                });
            }
            rows += 1;
            last_t = r.time_s - t0;
            writer.row(r)
        };
        run_cycle_streaming(&mut guarded, &trace, &params, &mut on_progress, &mut sink)
    };
    progress::finish(bar);
    set(supervise::beacon::Phase::Finish, last_t);
    let run = match result {
        Ok(r) => r,
        Err(e) => {
            writer.finish()?;
            return failed(error_chain(&e), last_t, rows);
        }
    };
    writer.finish()?;
    let mut run = run;
    if !run.summary.trace_followed && args.allow_trace_deviation {
        run.summary.status = "ok";
        if let Some(e) = run.summary.error.take() {
            eprintln!("multicruise: warning: {e} — accepted by --allow-trace-deviation");
        }
    }
    write_json_atomic(&out.join("summary.json"), &run.summary)?;
    let s = &run.summary;
    println!(
        "{}: {:.2} mpg ({:.2} L/100 km), {:.1} g fuel over {:.0} m; speed error max {:.3} m/s, \
         rms {:.3} m/s, {:.2} s outside the EPA band; backend {} → {}",
        args.trace.display(),
        s.mpg,
        s.l_per_100km,
        s.fuel_g,
        s.distance_m,
        s.max_speed_error_mps,
        s.rms_speed_error_mps,
        s.time_outside_tolerance_s,
        s.backend.as_str(),
        args.out.display()
    );
    match &s.error {
        None => Ok(ExitCode::SUCCESS),
        Some(error) => Err(CliError::RunFailed {
            out: out.clone(),
            error: error.clone(),
        }),
    }
}
