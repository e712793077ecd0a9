//! Crash-proof runs: `multicruise run` and `cycle` supervise a worker child process.
//!
//! # Design
//!
//! An FMU is foreign native code in the harness's address space: a segfault, an `abort()`, an
//! `exit(0)` or an endless loop inside `fmi2DoStep` takes the whole process with it, and nothing
//! in that process can still write a summary. So the command the user starts is a small
//! *supervisor* that never loads the FMU:
//!
//! 1. It makes every path absolute, takes the output folder's exclusive lock ([`lock`]; a second
//!    writer gets an error naming the folder and the holder's pid), removes the previous run's
//!    summary.json (so a stale "ok" can never sit beside a new, broken MCAP) and the previous
//!    worker's temporary folder, and creates `DIR/.tmp`.
//! 2. It re-executes its own binary as the *worker* (`run … --worker`, a hidden flag) with
//!    `TMPDIR=DIR/.tmp` (so the FMU's extraction folder, FMPy's and the FMU's own temporary files
//!    live under the run folder and are removed by the supervisor, or by the next run, even
//!    after a SIGKILL), `PR_SET_PDEATHSIG` = SIGKILL (the worker dies with its supervisor) and the
//!    lock's file descriptor (the lock is held until both processes are gone).
//! 3. The worker does the real work unchanged, plus three cheap things:
//!    - the recorder ends an MCAP chunk whenever the log time enters a new simulated second, so
//!      the file on disk always holds complete chunks up to the last whole second;
//!    - a [`beacon`]: a 16-byte shared file mapping where the worker stores the phase (e.g.
//!      "in doStep") and the simulated time around every FMU step: two relaxed stores;
//!    - SIGINT/SIGTERM only set a flag ([`signals`]) that the co-simulation master checks once
//!      per planner tick: the run ends cleanly with status "interrupted" and finished files.
//! 4. The supervisor waits: the worker's exit ends the wait at once ([`worker::ExitWatch`], a
//!    pidfd), signals and the time limit are looked at every 10 ms. It forwards SIGINT/SIGTERM to the worker and
//!    gives it [`worker::STOP_GRACE`] to stop; past `--timeout-s` (default: from the route
//!    length, [`SuperviseParams`]) it kills the worker (a hung FMU never returns to the harness).
//! 5. If the worker wrote its summary, the supervisor exits with the worker's exit code.
//!    Otherwise it names the cause from the exit status and the beacon ("FMU crashed: signal 11
//!    (SIGSEGV) in doStep at t = 5.01 s"), [`repair`]s the MCAP file (complete records kept, an
//!    `/events` error added, summary and footer written) and writes summary.json with status
//!    "failed" (or "interrupted") and that cause. `cycle` does the same with its trace.csv,
//!    which the worker streams to `.trace.csv.partial` (flushed every simulated second).
//!
//! # Outcomes (tested in harness/tests/faults.rs and interrupt.rs, both backends)
//!
//! | what happens in the worker | exit | summary status | cause (`error`) |
//! |---|---|---|---|
//! | segfault / abort() in doStep | 1 | failed | `FMU crashed: signal 11 (SIGSEGV) in doStep at t = 1.50 s` (`signal 6 (SIGABRT)`) |
//! | exit(0) in doStep | 1 | failed | `FMU ended the process with exit code 0 in doStep at t = 1.50 s without writing results` |
//! | endless loop or sleep in doStep | 1 | failed | `FMU hung: no result within the time limit of S s (--timeout-s); killed in doStep at t = …` |
//! | doStep returns fmi2Error / fmi2Fatal | 1 | failed | the worker's own error: `…: fmi2DoStep failed with status Error at t = 1.5 s; FMU log: …` |
//! | NaN / ±inf output | 1 | failed | `…: output vehicle_speed (FMU variable "vehicle_speed") is NaN at t = …` |
//! | SIGINT/SIGTERM to the supervisor | 1 | interrupted | `interrupted by SIGINT at t = … s` |
//! | the same while the FMU hangs | 1 | interrupted | `interrupted by SIGTERM; the worker did not stop within 5 s and was killed in doStep at t = …` |
//! | a second writer on the folder | 1 | (none written) | `output folder DIR is in use by another multicruise process (pid N run, pid M run worker); …` |
//!
//! In every case but the last, run.mcap is finished and readable (an `/events` error message
//! names the cause), `cycle`'s trace.csv holds complete rows, and `DIR/.tmp` is gone. A SIGKILL
//! of the supervisor itself cannot be handled: its worker dies with it (no summary is written,
//! so nothing claims success), and the next run in the folder removes the leftovers.
//!
//! Every summary, results and trace file is written atomically ([`atomic`]: temp + fsync +
//! rename, mode 0644), in an order where a summary with status "ok" implies complete outputs;
//! a write error names the OS cause (ENOSPC, EROFS, …) and never hides the run's own error.

pub mod atomic;
pub mod beacon;
pub mod cause;
pub mod guard;
pub mod lock;
pub mod repair;
pub mod signals;
pub mod worker;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Limits of a supervised run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuperviseParams {
    /// Default wall-clock limit of a `run`: a base [s] …
    pub run_timeout_base_s: f64,
    /// … plus this much per km of route [s/km].
    pub run_timeout_s_per_km: f64,
    /// Default wall-clock limit of a `cycle`: a base [s] …
    pub cycle_timeout_base_s: f64,
    /// … plus this many wall seconds per simulated second of the trace [s/s].
    pub cycle_timeout_per_sim_s: f64,
}

impl Default for SuperviseParams {
    fn default() -> Self {
        // Generous: far above any measured run (a whole paper map takes seconds at 134× real
        // time); they only have to end a hang.
        Self {
            run_timeout_base_s: 300.0,
            run_timeout_s_per_km: 60.0,
            cycle_timeout_base_s: 300.0,
            cycle_timeout_per_sim_s: 1.0,
        }
    }
}

/// The worker's temporary folder inside an output folder.
pub const TMP_DIR: &str = ".tmp";

static BEACON: OnceLock<beacon::Beacon> = OnceLock::new();

/// Called first by a worker: installs the SIGINT/SIGTERM flag and the beacon in `out`.
pub fn become_worker(out: &Path) -> std::io::Result<()> {
    signals::install();
    std::fs::create_dir_all(out)?;
    let b = beacon::Beacon::create(out)?;
    let _ = BEACON.set(b);
    Ok(())
}

/// The beacon of this process if it is a supervised worker.
pub fn beacon() -> Option<&'static beacon::Beacon> {
    BEACON.get()
}

/// Removes `dir` and everything in it; a missing folder is fine.
pub fn remove_tree(dir: &Path) -> std::io::Result<()> {
    match std::fs::remove_dir_all(dir) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}

/// The output folder made absolute (created first).
pub fn absolute_out(out: &Path) -> std::io::Result<PathBuf> {
    std::fs::create_dir_all(out)?;
    std::path::absolute(out)
}

/// Errors of a supervisor before or after its worker.
#[derive(Debug, thiserror::Error)]
pub enum SuperviseError {
    #[error(transparent)]
    Lock(#[from] lock::LockError),
    #[error("cannot prepare output folder {path}: {}", atomic::describe_io(source))]
    Prepare {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(
        "cannot start the worker process {exe}: {}",
        atomic::describe_io(source)
    )]
    Spawn {
        exe: PathBuf,
        source: std::io::Error,
    },
}

/// Prepares a supervised output folder: absolute path, lock, stale summary and temporary files
/// of a previous run removed, a fresh `DIR/.tmp`. Returns the absolute folder and the lock.
pub fn prepare(out: &Path, command: &str) -> Result<(PathBuf, lock::FolderLock), SuperviseError> {
    let prep = |path: &Path| {
        let path = path.to_owned();
        move |source| SuperviseError::Prepare { path, source }
    };
    let dir = absolute_out(out).map_err(prep(out))?;
    let lock = lock::FolderLock::acquire(&dir, command)?;
    for stale in ["summary.json", beacon::BEACON_FILE] {
        match std::fs::remove_file(dir.join(stale)) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(prep(&dir.join(stale))(e));
            }
            _ => {}
        }
    }
    let tmp = dir.join(TMP_DIR);
    remove_tree(&tmp).map_err(prep(&tmp))?;
    std::fs::create_dir_all(&tmp).map_err(prep(&tmp))?;
    Ok((dir, lock))
}

/// Removes what a worker leaves behind in `dir` besides its outputs (temporary folder, beacon);
/// a failure is only a warning.
pub fn clean_up(dir: &Path) {
    if let Err(e) = remove_tree(&dir.join(TMP_DIR)) {
        eprintln!(
            "multicruise: warning: cannot remove {}: {}",
            dir.join(TMP_DIR).display(),
            atomic::describe_io(&e)
        );
    }
    let _ = std::fs::remove_file(dir.join(beacon::BEACON_FILE));
}

/// The worker spec shared by `run` and `cycle`: this executable, `args`, `TMPDIR` under `dir`,
/// the lock inherited, SIGKILL on the supervisor's death.
pub fn worker_spec(
    dir: &Path,
    args: Vec<std::ffi::OsString>,
    timeout_s: Option<f64>,
    lock: &lock::FolderLock,
) -> Result<worker::WorkerSpec, SuperviseError> {
    let exe = std::env::current_exe().map_err(|source| SuperviseError::Spawn {
        exe: PathBuf::from("multicruise"),
        source,
    })?;
    Ok(worker::WorkerSpec {
        exe,
        args,
        env: vec![("TMPDIR".into(), dir.join(TMP_DIR).into_os_string())],
        timeout: timeout_s
            .filter(|t| *t > 0.0)
            .and_then(|t| std::time::Duration::try_from_secs_f64(t).ok()),
        inherit_fd: Some(lock.raw_fd()),
        death_signal: libc::SIGKILL,
    })
}

/// Runs the worker, naming it in the lock file.
pub fn run_worker(
    spec: &worker::WorkerSpec,
    lock: &mut lock::FolderLock,
    command: &str,
) -> Result<worker::WorkerEnd, SuperviseError> {
    signals::install();
    let me = std::process::id();
    let worker_name = format!("{command} worker");
    worker::run(spec, &mut |pid| {
        let _ = lock.set_holders(&[(me, command), (pid, &worker_name)]);
    })
    .map_err(|source| SuperviseError::Spawn {
        exe: spec.exe.clone(),
        source,
    })
}
