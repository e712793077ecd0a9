//! One run in its own child process: `<current exe> run … --out DIR/runs/<id>`, so that a
//! crashing FMU, a panic or an abort fails that run only, and a run that hangs past the time
//! limit is killed and fails. The child's stdout and stderr go to `runs/<id>/run.log`; the
//! run's record is built from its summary.json and exit status.
//!
//! The child is a supervised `run` (see [`crate::supervise`]) with `--timeout-s` = the suite's
//! `--run-timeout-s`, so a hung run is stopped by its own supervisor, which still writes its
//! summary and a finished MCAP; the suite kills the child only [`KILL_MARGIN`] later. Children
//! get SIGTERM when the suite dies (`PR_SET_PDEATHSIG`): they finish their files and stop.
//! Before a run folder is written, orphans of a killed predecessor suite that still hold its
//! lock are stopped ([`crate::supervise::lock::reclaim`]).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use super::inputs::RunInputs;
use super::plan::PlannedRun;
use super::results::{RunMetrics, RunRecord, StoredInputs};

/// How long after the run's own time limit the suite kills a child that is still running.
pub const KILL_MARGIN: Duration = Duration::from_secs(30);
/// How long an orphan of a predecessor suite gets to stop after SIGTERM before SIGKILL.
pub const ORPHAN_GRACE: Duration = Duration::from_secs(10);

/// Stderr lines kept in a failed run's record.
pub const STDERR_TAIL_LINES: usize = 10;

/// How to call the child: the executable and the options every run shares.
#[derive(Debug, Clone)]
pub struct ChildCommand {
    pub exe: PathBuf,
    pub traffic_presets: PathBuf,
    pub fmu: PathBuf,
    pub fmu_map: Option<PathBuf>,
    pub backend: String,
    pub fuel_table: Option<PathBuf>,
    pub planner_params: Option<PathBuf>,
    /// Wall-clock limit of one run; past it the child is killed and the run fails.
    pub timeout: Option<Duration>,
    /// What each run records (`--record`).
    pub record: crate::sim::params::RecordLevel,
    /// Whether each run's traffic is windowed (`--traffic-window`).
    pub traffic_window: crate::traffic_window::TrafficWindowMode,
}

/// What a finished (or killed) child left: exit status, its output, and whether it was killed
/// for exceeding the time limit.
struct ChildOutput {
    status: ExitStatus,
    stdout: Vec<u8>,
    stderr: Vec<u8>,
    timed_out: bool,
}

/// Waits for `child`, reading its pipes on two threads (so that a full pipe cannot block it),
/// and kills it once `timeout` has passed.
fn wait_with_timeout(mut child: Child, timeout: Option<Duration>) -> std::io::Result<ChildOutput> {
    fn drain(pipe: Option<impl Read + Send + 'static>) -> std::thread::JoinHandle<Vec<u8>> {
        std::thread::spawn(move || {
            let mut buf = Vec::new();
            if let Some(mut p) = pipe {
                let _ = p.read_to_end(&mut buf);
            }
            buf
        })
    }
    let out = drain(child.stdout.take());
    let err = drain(child.stderr.take());
    let started = Instant::now();
    let mut timed_out = false;
    let exit = crate::supervise::worker::ExitWatch::new(child.id());
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break status;
        }
        if timeout.is_some_and(|t| started.elapsed() >= t) {
            timed_out = true;
            let _ = child.kill();
            break child.wait()?;
        }
        exit.wait(Duration::from_millis(20));
    };
    Ok(ChildOutput {
        status,
        stdout: out.join().unwrap_or_default(),
        stderr: err.join().unwrap_or_default(),
        timed_out,
    })
}

impl ChildCommand {
    /// Arguments of `multicruise run` for `run` into `out`.
    pub fn args(&self, run: &PlannedRun, out: &Path) -> Vec<std::ffi::OsString> {
        let mut a: Vec<std::ffi::OsString> = Vec::new();
        let mut push = |k: &str, v: &std::ffi::OsStr| {
            a.push(k.into());
            a.push(v.to_owned());
        };
        push("--map", run.map.path.as_os_str());
        push("--traffic", run.key.traffic.as_ref());
        push("--traffic-presets", self.traffic_presets.as_os_str());
        push("--protocol", run.key.protocol.as_ref());
        push("--seed", run.key.seed.to_string().as_ref());
        if let Some(a) = run.key.lead_amplitude_mps {
            push("--lead-amplitude-mps", a.to_string().as_ref());
        }
        push("--fmu", self.fmu.as_os_str());
        if let Some(m) = &self.fmu_map {
            push("--fmu-map", m.as_os_str());
        }
        push("--backend", self.backend.as_ref());
        if let Some(f) = &self.fuel_table {
            push("--fuel-table", f.as_os_str());
        }
        if let Some(p) = &self.planner_params {
            push("--planner-params", p.as_os_str());
        }
        push("--out", out.as_os_str());
        push("--record", std::ffi::OsStr::new(self.record.as_str()));
        push(
            "--traffic-window",
            std::ffi::OsStr::new(self.traffic_window.as_str()),
        );
        push(
            "--timeout-s",
            self.timeout
                .map_or(0.0, |t| t.as_secs_f64())
                .to_string()
                .as_ref(),
        );
        let mut all: Vec<std::ffi::OsString> = vec!["run".into()];
        all.extend(a);
        all
    }
}

/// A finished run: its record and the child's wall time [s].
#[derive(Debug, Clone)]
pub struct Finished {
    pub record: RunRecord,
    pub wall_time_s: f64,
    pub summary_wall_time_s: Option<f64>,
    pub skipped: bool,
}

/// Reads summary.json of a run folder: its metrics, status, error and wall time.
pub fn read_summary(dir: &Path) -> Option<(RunMetrics, String, Option<String>, Option<f64>)> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let f = |k: &str| v.get(k).and_then(serde_json::Value::as_f64);
    let u = |k: &str| v.get(k).and_then(serde_json::Value::as_u64);
    let m = RunMetrics {
        fuel_g: f("fuel_g")?,
        fuel_g_ke_corrected: f("fuel_g_ke_corrected")?,
        fuel_l: f("fuel_l")?,
        l_per_100km: f("l_per_100km")?,
        distance_m: f("distance_m")?,
        travel_time_s: f("travel_time_s"),
        start_speed_mps: f("start_speed_mps")?,
        end_speed_mps: f("end_speed_mps")?,
        lane_changes: u32::try_from(u("lane_changes")?).ok()?,
        mandatory_lane_changes: u32::try_from(u("mandatory_lane_changes")?).ok()?,
        aborted_lane_changes: u32::try_from(u("aborted_lane_changes")?).ok()?,
        collisions: u("collisions")?,
        red_lights_run: u("red_lights_run").unwrap_or(0),
        min_gap_m: f("min_gap_m"),
        min_ttc_s: f("min_ttc_s"),
        fallback_ticks: u("fallback_ticks")?,
        planner_ticks: u("planner_ticks")?,
        sim_time_s: f("sim_time_s")?,
        brake_energy_j: f("brake_energy_j"),
        ke_price_g_per_kj: f("ke_price_g_per_kj"),
        ke_price_source: v
            .get("ke_price_source")
            .and_then(|s| s.as_str())
            .map(str::to_owned),
        highway_fuel_g: None,
        highway_time_s: None,
        by_segment_kind: v
            .get("by_segment_kind")
            .and_then(|b| serde_json::from_value(b.clone()).ok()),
    };
    let m = RunMetrics {
        highway_fuel_g: highway(&m).map(|h| h.fuel_g),
        highway_time_s: highway(&m).map(|h| h.time_s),
        ..m
    };
    let status = v.get("status")?.as_str()?.to_owned();
    let error = v.get("error").and_then(|e| e.as_str()).map(str::to_owned);
    Some((m, status, error, f("wall_time_s")))
}

/// The run's highway figures, when it spent time on a highway segment.
fn highway(m: &RunMetrics) -> Option<crate::sim::by_kind::KindFigures> {
    m.by_segment_kind
        .map(|b| b.highway)
        .filter(|h| h.time_s > 0.0)
}

fn base_record(run: &PlannedRun, fingerprint: &str) -> RunRecord {
    let id = run.key.id();
    RunRecord {
        key: run.key.clone(),
        dir: PathBuf::from("runs").join(&id),
        id,
        map_name: run.map.name.clone(),
        background_traffic: run.map.background_traffic,
        status: "failed".into(),
        error: None,
        exit_status: None,
        stderr_tail: Vec::new(),
        fingerprint: fingerprint.to_owned(),
        metrics: None,
    }
}

/// The earlier result of `run` in `suite_dir`, if it finished ok with the same inputs.
pub fn reuse(suite_dir: &Path, run: &PlannedRun, inputs: &RunInputs) -> Option<Finished> {
    let dir = suite_dir.join("runs").join(run.key.id());
    let stored: StoredInputs =
        serde_json::from_str(&std::fs::read_to_string(dir.join("suite_inputs.json")).ok()?).ok()?;
    let fingerprint = inputs.fingerprint();
    if stored.inputs != *inputs || stored.fingerprint != fingerprint {
        return None;
    }
    let (metrics, status, _, wall) = read_summary(&dir)?;
    if status != "ok" {
        return None;
    }
    let mut record = base_record(run, &fingerprint);
    record.status = status;
    record.metrics = Some(metrics);
    Some(Finished {
        record,
        wall_time_s: 0.0,
        summary_wall_time_s: wall,
        skipped: true,
    })
}

fn describe(status: ExitStatus) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(sig) = status.signal() {
            let name = match sig {
                libc_signal::SIGABRT => " (SIGABRT)",
                libc_signal::SIGSEGV => " (SIGSEGV)",
                libc_signal::SIGBUS => " (SIGBUS)",
                libc_signal::SIGFPE => " (SIGFPE)",
                libc_signal::SIGILL => " (SIGILL)",
                libc_signal::SIGKILL => " (SIGKILL)",
                libc_signal::SIGTERM => " (SIGTERM)",
                libc_signal::SIGINT => " (SIGINT)",
                _ => "",
            };
            return format!("signal {sig}{name}");
        }
    }
    match status.code() {
        Some(c) => format!("exit code {c}"),
        None => "terminated".into(),
    }
}

/// POSIX signal numbers (Linux values) for naming how a child died.
mod libc_signal {
    pub const SIGINT: i32 = 2;
    pub const SIGILL: i32 = 4;
    pub const SIGABRT: i32 = 6;
    pub const SIGBUS: i32 = 7;
    pub const SIGFPE: i32 = 8;
    pub const SIGKILL: i32 = 9;
    pub const SIGSEGV: i32 = 11;
    pub const SIGTERM: i32 = 15;
}

/// Runs `run` in a child process and records the outcome. Never fails: a run that cannot even
/// start is a failed run whose error says why.
pub fn execute(
    cmd: &ChildCommand,
    suite_dir: &Path,
    run: &PlannedRun,
    inputs: &RunInputs,
) -> Finished {
    let rel_dir = PathBuf::from("runs").join(run.key.id());
    let dir = suite_dir.join(&rel_dir);
    let fingerprint = inputs.fingerprint();
    let mut record = base_record(run, &fingerprint);
    let started = Instant::now();
    if let Err(e) = std::fs::create_dir_all(&dir) {
        record.error = Some(format!(
            "cannot create {}: {}",
            dir.display(),
            crate::supervise::atomic::describe_io(&e)
        ));
        return Finished {
            record,
            wall_time_s: 0.0,
            summary_wall_time_s: None,
            skipped: false,
        };
    }
    match crate::supervise::lock::reclaim(&dir, ORPHAN_GRACE) {
        Ok(stopped) if !stopped.is_empty() => eprintln!(
            "multicruise suite: stopped orphaned processes {stopped:?} of an earlier suite still writing {}",
            dir.display()
        ),
        Ok(_) => {}
        Err(e) => {
            record.error = Some(e.to_string());
            return Finished {
                record,
                wall_time_s: 0.0,
                summary_wall_time_s: None,
                skipped: false,
            };
        }
    }
    // A stale summary or inputs file must not be mistaken for this run's (an orphan may have
    // written one while it stopped).
    for f in ["summary.json", "suite_inputs.json"] {
        let _ = std::fs::remove_file(dir.join(f));
    }
    let mut command = Command::new(&cmd.exe);
    command
        .args(cmd.args(run, &dir))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    crate::supervise::worker::die_with_parent(&mut command, libc::SIGTERM, None);
    let output = command
        .spawn()
        .and_then(|child| wait_with_timeout(child, cmd.timeout.map(|t| t + KILL_MARGIN)));
    let wall_time_s = started.elapsed().as_secs_f64();
    let output = match output {
        Ok(o) => o,
        Err(e) => {
            record.error = Some(format!("cannot start {} run: {e}", cmd.exe.display()));
            return Finished {
                record,
                wall_time_s,
                summary_wall_time_s: None,
                skipped: false,
            };
        }
    };
    let mut log = output.stdout.clone();
    log.extend_from_slice(&output.stderr);
    if let Err(e) = crate::supervise::atomic::write_atomic(&dir.join("run.log"), &log) {
        eprintln!("multicruise suite: warning: {e}");
    }
    let stderr = String::from_utf8_lossy(&output.stderr);
    let summary = read_summary(&dir);
    let summary_wall_time_s = summary.as_ref().and_then(|s| s.3);
    let summary_ok = summary.as_ref().is_some_and(|s| s.1 == "ok");
    if output.status.success() && summary_ok {
        record.status = "ok".into();
        record.metrics = summary.map(|s| s.0);
        let stored = StoredInputs {
            fingerprint,
            inputs: inputs.clone(),
        };
        let text = serde_json::to_string_pretty(&stored).unwrap_or_default();
        if let Err(e) =
            super::results::write_atomic(&dir.join("suite_inputs.json"), text.as_bytes())
        {
            // The run is fine; only its reuse by a later suite is lost.
            eprintln!("multicruise suite: warning: {e}");
        }
    } else {
        let tail: Vec<String> = stderr
            .lines()
            .filter(|l| !l.trim().is_empty())
            .map(str::to_owned)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .take(STDERR_TAIL_LINES)
            .rev()
            .collect();
        let exit = if output.status.success() {
            "exit code 0".to_owned()
        } else {
            describe(output.status)
        };
        let error = match &summary {
            _ if output.timed_out => format!(
                "killed {} s after exceeding the run time limit of {} s (--run-timeout-s)",
                KILL_MARGIN.as_secs(),
                cmd.timeout.map_or(0.0, |t| t.as_secs_f64())
            ),
            Some((_, _, Some(e), _)) => e.clone(),
            Some((_, status, None, _)) if status != "ok" => {
                format!("summary status `{status}` without an error")
            }
            Some(_) => format!("the child exited with {exit} although its summary says ok"),
            None => format!(
                "{exit}, no summary.json; last stderr line: {}",
                tail.last().map_or("(none)", String::as_str)
            ),
        };
        record.error = Some(error);
        record.exit_status = Some(exit);
        record.stderr_tail = tail;
        record.metrics = summary.map(|s| s.0);
    }
    Finished {
        record,
        wall_time_s,
        summary_wall_time_s,
        skipped: false,
    }
}
