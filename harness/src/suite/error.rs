//! Errors that stop a suite (a failing run does not: it is recorded and the suite carries on).

use std::path::PathBuf;

/// Errors of `multicruise suite` and of reading its files.
#[derive(Debug, thiserror::Error)]
pub enum SuiteError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error(
        "cannot write {path}: {}",
        crate::supervise::atomic::describe_io(source)
    )]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("--maps {path}: no map files (*.toml other than the traffic presets) in this folder")]
    NoMaps { path: PathBuf },
    #[error("--maps {}: no such file or folder (looked for {})", .path.display(), std::path::absolute(.path).unwrap_or_else(|_| .path.clone()).display())]
    MapsNotFound { path: PathBuf },
    #[error("--run-timeout-s {value}: must be a finite number of seconds >= 0 (0 = no limit)")]
    BadRunTimeout { value: f64 },
    #[error("--maps {path}: neither a map file nor a folder")]
    NotAMap { path: PathBuf },
    #[error(
        "--maps: map file stem `{stem}` appears twice ({first} and {second}); run folders are named by it"
    )]
    DuplicateMap {
        stem: String,
        first: PathBuf,
        second: PathBuf,
    },
    #[error("no run matches the filters (--only {only:?}, --traffic, --protocols)")]
    NothingToRun { only: Vec<String> },
    #[error(
        "--lead-amplitudes-mps: map {path} has no scripted vehicle with an `oscillation`; allowed: \
         only maps with an unsteady scripted lead (e.g. maps/disturbed/simple_unsteady.toml) — \
         run the other maps in a suite without --lead-amplitudes-mps"
    )]
    NoUnsteadyLead { path: PathBuf },
    #[error("--seeds must be at least 1")]
    NoSeeds,
    #[error("--jobs must be at least 1")]
    NoJobs,
    #[error("map {path}: {message}")]
    Map { path: PathBuf, message: String },
    #[error("FMU {path}: {message}")]
    Fmu { path: PathBuf, message: String },
    #[error("cannot start `{exe} run`: {source}")]
    Spawn {
        exe: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Lock(#[from] crate::supervise::lock::LockError),
    #[error(transparent)]
    AtomicWrite(#[from] crate::supervise::atomic::WriteError),
    #[error("cannot find the multicruise executable to run child processes: {0}")]
    CurrentExe(std::io::Error),
    #[error("{failed} of {total} runs failed (see {results} and runs/<id>/run.log)")]
    RunsFailed {
        failed: usize,
        total: usize,
        results: PathBuf,
    },
    #[error("{path} changed while the plan was being written; plan again")]
    InputChanged { path: PathBuf },
    #[error(
        "no plan at {path} ({source}); make one with `multicruise plan … --out DIR` or run `multicruise suite`"
    )]
    NoPlan {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("run `{id}` is not in {plan} (run ids look like `{example}`)")]
    UnknownRun {
        id: String,
        plan: PathBuf,
        example: String,
    },
    #[error(
        "this machine lacks the {role} file {path} with content digest {digest} that the plan needs; \
         tried {tried}. Copy the plan folder made by `multicruise plan` (it carries its inputs) or \
         mount the files at the same paths"
    )]
    InputMissing {
        role: String,
        path: PathBuf,
        digest: String,
        tried: String,
    },
    #[error(
        "{other} holds another plan (fingerprint {other_fingerprint}) than {first} ({first_fingerprint}); \
         only folders of the same plan can be merged"
    )]
    PlanMismatch {
        first: PathBuf,
        first_fingerprint: String,
        other: PathBuf,
        other_fingerprint: String,
    },
    #[error("the plan's runs use the fmpy backend, but this machine has no usable venv: {message}")]
    Venv { message: String },
    #[error(
        "{missing} of {total} planned runs are missing and {failed} failed (see {results}; missing: {ids})"
    )]
    Incomplete {
        missing: usize,
        failed: usize,
        total: usize,
        ids: String,
        results: PathBuf,
    },
}
