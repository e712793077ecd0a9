//! `multicruise cycle` as supervisor and worker (see the [module design](super)).

use std::ffi::OsString;
use std::io::IsTerminal;
use std::path::Path;

use crate::cli::{CliError, CycleArgs};
use crate::cycle::run::{CycleFailure, TraceWriter, run_cycle_streaming, write_json_atomic};
use crate::cycle::{CycleParams, SpeedTrace};
use crate::fmu::{self, ModelStart, Signal};

fn worker_args(args: &CycleArgs, out: &Path) -> Vec<OsString> {
    // Paths as given (the worker runs in the same folder and makes them absolute itself, but
    // its summary names them as the user did).
    let abs = |p: &Path| p.to_owned();
    let mut a: Vec<OsString> = vec!["cycle".into(), "--trace".into(), abs(&args.trace).into()];
    if let Some(p) = &args.fmu.fmu {
        a.extend(["--fmu".into(), abs(p).into()]);
    }
    if let Some(p) = &args.fmu.fmu_map {
        a.extend(["--fmu-map".into(), abs(p).into()]);
    }
    a.extend([
        "--backend".into(),
        args.fmu.backend.as_str().into(),
        "--out".into(),
        out.into(),
        "--worker".into(),
    ]);
    a
}

fn timeout_s(args: &CycleArgs) -> Option<f64> {
    if let Some(t) = args.timeout_s {
        return (t > 0.0).then_some(t);
    }
    let p = super::SuperviseParams::default();
    let duration = SpeedTrace::read(&args.trace).map_or(0.0, |t| t.end_s() - t.start_s());
    Some(p.cycle_timeout_base_s + p.cycle_timeout_per_sim_s * duration)
}

/// `multicruise cycle` as the supervisor.
pub fn supervise(args: &CycleArgs) -> Result<(), CliError> {
    let (dir, mut lock) = super::prepare(&args.out, "cycle")?;
    let _ = std::fs::remove_file(dir.join("trace.csv"));
    let timeout = timeout_s(args);
    let spec = super::worker_spec(&dir, worker_args(args, &dir), timeout, &lock)?;
    let end = super::run_worker(&spec, &mut lock, "cycle")?;
    let at = super::beacon::read(&dir);
    super::clean_up(&dir);
    let summary_path = dir.join("summary.json");
    if summary_path.is_file() && !end.timed_out && !end.killed {
        return match end.status.code() {
            Some(0) => Ok(()),
            code => {
                drop(lock);
                std::process::exit(code.unwrap_or(1));
            }
        };
    }
    let (status, mut error) = super::cause::describe(&end, at, timeout);
    let salvaged = crate::cycle::run::salvage_partial_trace(&dir);
    let (rows, last_t) = match &salvaged {
        Ok(Some((rows, t))) => (*rows, *t),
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
        fmu: args
            .fmu
            .fmu
            .as_deref()
            .map(|p| std::path::absolute(p).unwrap_or_else(|_| p.to_owned())),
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
pub fn worker(args: CycleArgs) -> Result<(), CliError> {
    let out = std::path::absolute(&args.out).unwrap_or_else(|_| args.out.clone());
    super::become_worker(&out).map_err(|source| CliError::Write {
        path: out.clone(),
        source,
    })?;
    let beacon = super::beacon();
    let set = |p: super::beacon::Phase, t: f64| {
        if let Some(b) = beacon {
            b.set(p, t);
        }
    };
    set(super::beacon::Phase::Setup, 0.0);
    let trace_path = args.trace.clone();
    let failed = |error: String, sim_time_s: f64, rows: u64| -> Result<(), CliError> {
        let status = match super::signals::requested() {
            Some(_) => crate::scenario::STATUS_INTERRUPTED,
            None => "failed",
        };
        let f = CycleFailure {
            status: status.into(),
            error: error.clone(),
            trace: trace_path.clone(),
            fmu: args
                .fmu
                .fmu
                .as_deref()
                .map(|p| std::path::absolute(p).unwrap_or_else(|_| p.to_owned())),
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
    let trace = match SpeedTrace::read(&trace_path) {
        Ok(t) => t,
        Err(e) => return failed(crate::cli::error_chain(&e), 0.0, 0),
    };
    let path = match args.fmu.fmu.clone() {
        Some(p) => std::path::absolute(&p).unwrap_or(p),
        None => match fmu::locate::bundled_fmu() {
            Ok(p) => p,
            Err(e) => return failed(crate::cli::error_chain(&e), 0.0, 0),
        },
    };
    let mapping = match args.fmu.fmu_map.as_deref() {
        Some(p) => fmu::Mapping::load(p).map_err(fmu::FmuError::from),
        None => Ok(fmu::Mapping::bundled()),
    };
    let mapping = match mapping {
        Ok(m) => m,
        Err(e) => return failed(crate::cli::error_chain(&e), 0.0, 0),
    };
    let start = ModelStart {
        start_time_s: trace.start_s(),
        parameter_signals: vec![(Signal::InitialSpeed, trace.speed(trace.start_s()))],
    };
    set(super::beacon::Phase::Instantiate, 0.0);
    let cwd = std::env::current_dir().ok();
    let model = fmu::open(&path, &mapping, args.fmu.backend, &start);
    if let Some(c) = cwd {
        let _ = std::env::set_current_dir(c);
    }
    let mut model = match model {
        Ok(m) => m,
        Err(e) => return failed(crate::cli::error_chain(&e), 0.0, 0),
    };
    set(super::beacon::Phase::Harness, 0.0);
    let mut guarded = super::guard::Guarded::new(&mut model, beacon);
    let signals: Vec<Signal> = crate::fmu::VehicleModel::mapping(&guarded)
        .signals
        .iter()
        .map(|s| s.signal)
        .filter(|s| s.direction() != crate::fmu::signal::Direction::Parameter)
        .collect();
    let mut writer = TraceWriter::create(&out, &signals)?;
    let params = CycleParams::default();
    let duration = trace.end_s() - trace.start_s();
    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new((duration * 10.0).round() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} cycle {msg} [{bar:40}] {percent}% ({elapsed} / {eta} left)",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar.set_message(
            args.trace
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
        );
        bar
    });
    let mut rows = 0u64;
    let mut last_t = 0.0;
    let t0 = trace.start_s();
    let result = {
        let mut progress = |t: f64| {
            if let Some(b) = &bar {
                b.set_position((t * 10.0).round() as u64);
            }
        };
        let mut sink = |r: &crate::cycle::run::CycleRow| {
            if let Some(sig) = super::signals::requested() {
                return Err(crate::cycle::CycleError::Interrupted {
                    signal: super::signals::name(sig),
                    time_s: r.time_s - t0,
                });
            }
            rows += 1;
            last_t = r.time_s - t0;
            writer.row(r)
        };
        run_cycle_streaming(&mut guarded, &trace, &params, &mut progress, &mut sink)
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    set(super::beacon::Phase::Finish, last_t);
    let run = match result {
        Ok(r) => r,
        Err(e) => {
            writer.finish()?;
            return failed(crate::cli::error_chain(&e), last_t, rows);
        }
    };
    writer.finish()?;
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
    Ok(())
}
