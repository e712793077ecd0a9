//! Signals, kills and concurrent writers: SIGINT/SIGTERM to `run` end it with status
//! "interrupted" and finished files; a hung FMU that cannot stop is killed after the grace
//! period; a suite killed by SIGINT, SIGTERM or SIGKILL leaves no orphan writing, and the same
//! suite resumed at once gives valid results; a second suite or run on a folder in use refuses
//! with the holder's pid.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use multicruise_tests::{fixture, workspace_root};
use serde_json::Value;

fn json(path: &Path) -> Value {
    serde_json::from_str(
        &std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    )
    .expect("valid JSON")
}

fn read_mcap(path: &Path) -> Value {
    let root = workspace_root();
    let o = Command::new(root.join(".venv/bin/python"))
        .arg(root.join("tests/scripts/read_mcap.py"))
        .arg(path)
        .output()
        .expect("run the python mcap reader");
    assert!(
        o.status.success(),
        "python mcap reader failed on {}: {}",
        path.display(),
        common::text(&o)
    );
    serde_json::from_slice(&o.stdout).expect("reader prints JSON")
}

fn spawn(args: &[&std::ffi::OsStr]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_multicruise"))
        .args(args)
        .current_dir(workspace_root())
        .env("MULTICRUISE_FMU", multicruise_tests::bundled_fmu())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start multicruise")
}

fn signal(pid: u32, sig: i32) {
    // SAFETY: signalling a child of this test.
    assert_eq!(
        unsafe { libc::kill(pid as i32, sig) },
        0,
        "kill({pid}, {sig})"
    );
}

/// Polls `cond` every 10 ms until it holds (a wait for an event, not a timed assertion: the
/// generous bound only keeps a broken build from hanging the test run).
fn wait_for(what: &str, mut cond: impl FnMut() -> bool) {
    for _ in 0..12_000 {
        if cond() {
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    panic!("gave up waiting for {what}");
}

/// The worker's beacon (phase, simulated time), see harness/src/supervise/beacon.rs.
fn beacon(dir: &Path) -> Option<(u64, f64)> {
    let b = std::fs::read(dir.join(".worker-beacon")).ok()?;
    (b.len() >= 16).then(|| {
        (
            u64::from_ne_bytes(b[0..8].try_into().unwrap()),
            f64::from_bits(u64::from_ne_bytes(b[8..16].try_into().unwrap())),
        )
    })
}

/// Whether `pid` still runs (a zombie, dead but not yet reaped, does not).
fn running(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(s) => !s
            .rsplit(')')
            .next()
            .unwrap_or("")
            .trim_start()
            .starts_with('Z'),
        Err(_) => false,
    }
}

/// Every descendant of `pid`.
fn descendants(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    let mut todo = vec![pid];
    while let Some(p) = todo.pop() {
        let Ok(tasks) = std::fs::read_dir(format!("/proc/{p}/task")) else {
            continue;
        };
        for t in tasks.flatten() {
            let children = std::fs::read_to_string(t.path().join("children")).unwrap_or_default();
            for c in children.split_whitespace().filter_map(|c| c.parse().ok()) {
                out.push(c);
                todo.push(c);
            }
        }
    }
    out
}

fn interrupted_run(sig: i32, name: &str, backend: &str) {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    let child = spawn(&[
        "run".as_ref(),
        // Every FMU step recorded: the counts below are at 100 Hz.
        "--record".as_ref(),
        "full".as_ref(),
        "--map".as_ref(),
        "maps/map_a.toml".as_ref(),
        "--backend".as_ref(),
        backend.as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    // Running: the worker is past 5 simulated seconds.
    wait_for("the worker to simulate 5 s", || {
        beacon(&out).is_some_and(|(_, t)| t > 5.0)
    });
    signal(child.id(), sig);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["status"], "interrupted", "{s}");
    let e = s["error"].as_str().unwrap();
    assert!(
        e.starts_with(&format!("interrupted by {name} at t = ")),
        "{e}"
    );
    let r = read_mcap(&out.join("run.mcap"));
    assert_eq!(r["finished"], true);
    let events = r["events"].as_array().unwrap();
    assert!(
        events
            .last()
            .and_then(Value::as_str)
            .is_some_and(|t| t == e),
        "the last event names the interruption: {events:?}"
    );
    assert!(r["topics"]["/ego/state"]["count"].as_u64().unwrap() > 500);
    assert!(
        !out.join(".tmp").exists(),
        "the temporary folder is removed"
    );
}

#[test]
fn sigint_ends_a_run_with_an_interrupted_summary_and_a_finished_mcap() {
    interrupted_run(libc::SIGINT, "SIGINT", "native");
}

#[test]
fn sigint_ends_an_fmpy_run_with_an_interrupted_summary_and_a_finished_mcap() {
    interrupted_run(libc::SIGINT, "SIGINT", "fmpy");
}

#[test]
fn sigterm_ends_a_cycle_with_an_interrupted_summary_and_the_trace_so_far() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("cycle");
    let child = spawn(&[
        "cycle".as_ref(),
        "--trace".as_ref(),
        "data/cycles/udds.csv".as_ref(),
        "--backend".as_ref(),
        "fmpy".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    wait_for("the worker to simulate 5 s", || {
        beacon(&out).is_some_and(|(_, t)| t > 5.0)
    });
    signal(child.id(), libc::SIGTERM);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["status"], "interrupted", "{s}");
    assert!(
        s["error"]
            .as_str()
            .unwrap()
            .starts_with("interrupted by SIGTERM at t = "),
        "{s}"
    );
    let rows = std::fs::read_to_string(out.join("trace.csv"))
        .unwrap()
        .lines()
        .count() as u64;
    assert_eq!(rows, 1 + s["trace_rows"].as_u64().unwrap());
    assert!(rows > 500, "the trace up to the signal is kept");
}

#[test]
fn sigterm_ends_a_run_with_an_interrupted_summary_and_a_finished_mcap() {
    interrupted_run(libc::SIGTERM, "SIGTERM", "native");
}

#[test]
fn a_run_hung_in_the_fmu_is_killed_after_the_grace_period_on_sigterm() {
    let d = tempfile::tempdir().unwrap();
    let map = d.path().join("hang.map.toml");
    let base =
        std::fs::read_to_string(workspace_root().join("tests/fixtures/fmu/fault/fault.map.toml"))
            .unwrap();
    std::fs::write(
        &map,
        base.replace("fault_kind = 0", "fault_kind = 4")
            .replace("fault_time_s = 1e300", "fault_time_s = 1.5"),
    )
    .unwrap();
    let out = d.path().join("run");
    let fmu = fixture("fault");
    let child = spawn(&[
        "run".as_ref(),
        // Every FMU step recorded: the counts below are at 100 Hz.
        "--record".as_ref(),
        "full".as_ref(),
        "--map".as_ref(),
        "tests/fixtures/maps/tiny.toml".as_ref(),
        "--traffic-presets".as_ref(),
        "maps/traffic.toml".as_ref(),
        "--fmu".as_ref(),
        fmu.as_os_str(),
        "--fmu-map".as_ref(),
        map.as_os_str(),
        "--timeout-s".as_ref(),
        "0".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    // Phase 5 = in doStep, at the fault time: the FMU spins there.
    wait_for("the FMU to hang in doStep", || {
        beacon(&out) == Some((5, 1.5))
    });
    signal(child.id(), libc::SIGTERM);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", common::text(&o));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["status"], "interrupted", "{s}");
    assert_eq!(
        s["error"],
        "interrupted by SIGTERM; the worker did not stop within 5 s and was killed in doStep at t = 1.50 s"
    );
    assert_eq!(read_mcap(&out.join("run.mcap"))["finished"], true);
}

/// A maps folder with copies of `files` and maps/traffic.toml.
fn maps_folder(dir: &Path, files: &[&str]) -> PathBuf {
    let maps = dir.join("maps");
    std::fs::create_dir_all(&maps).unwrap();
    let root = workspace_root();
    for f in files.iter().chain(&["maps/traffic.toml"]) {
        let src = root.join(f);
        std::fs::copy(&src, maps.join(src.file_name().unwrap())).unwrap();
    }
    maps
}

fn suite_args(maps: &Path, out: &Path) -> Vec<std::ffi::OsString> {
    [
        "suite",
        "--maps",
        maps.to_str().unwrap(),
        "--traffic",
        "heavy",
        "--seeds",
        "1",
        "--jobs",
        "2",
        "--protocols",
        "multicruise,lane-following",
        "--out",
        out.to_str().unwrap(),
    ]
    .iter()
    .map(Into::into)
    .collect()
}

fn spawn_suite(args: &[std::ffi::OsString]) -> Child {
    let a: Vec<&std::ffi::OsStr> = args.iter().map(|s| s.as_os_str()).collect();
    spawn(&a)
}

/// Every run ok, every MCAP finished and readable, and results.json complete.
fn assert_valid_suite(out: &Path) {
    let r = json(&out.join("results.json"));
    assert_eq!(r["complete"], true, "{r}");
    let runs = r["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 4, "short_mixed and tiny × 2 protocols");
    for run in runs {
        assert_eq!(run["status"], "ok", "{run}");
        let dir = out.join(run["dir"].as_str().unwrap());
        let s = json(&dir.join("summary.json"));
        assert_eq!(s["status"], "ok");
        let m = read_mcap(&dir.join("run.mcap"));
        assert_eq!(m["finished"], true, "{}", dir.display());
        assert_eq!(
            m["statistics_message_count"].as_u64(),
            Some(
                s["mcap_message_counts"]
                    .as_object()
                    .unwrap()
                    .values()
                    .map(|v| v.as_u64().unwrap())
                    .sum::<u64>()
            ),
            "{}: the summary's counts are the file's",
            dir.display()
        );
    }
}

fn killed_suite_then_resumed(sig: i32) {
    let d = tempfile::tempdir().unwrap();
    let maps = maps_folder(
        d.path(),
        &[
            "tests/fixtures/maps/short_mixed.toml",
            "tests/fixtures/maps/tiny.toml",
        ],
    );
    let out = d.path().join("suite");
    let args = suite_args(&maps, &out);
    let mut first = spawn_suite(&args);
    // Kill it while runs are being written.
    let mut children = Vec::new();
    wait_for("a run worker past 3 simulated seconds", || {
        let busy = std::fs::read_dir(out.join("runs")).is_ok_and(|rd| {
            rd.flatten()
                .any(|e| beacon(&e.path()).is_some_and(|(_, t)| t > 3.0))
        });
        children = descendants(first.id());
        busy
    });
    assert!(!children.is_empty());
    signal(first.id(), sig);
    let _ = first.wait();
    // Resumed at once: orphans are stopped (or have stopped) before their folders are reused.
    let second = spawn_suite(&args).wait_with_output().unwrap();
    assert!(second.status.success(), "{}", common::text(&second));
    for pid in children {
        assert!(
            !running(pid),
            "process {pid} of the killed suite still runs"
        );
    }
    assert_valid_suite(&out);
}

#[test]
fn a_suite_killed_by_sigint_leaves_no_orphans_and_resumes_to_valid_results() {
    killed_suite_then_resumed(libc::SIGINT);
}

#[test]
fn a_suite_killed_by_sigterm_leaves_no_orphans_and_resumes_to_valid_results() {
    killed_suite_then_resumed(libc::SIGTERM);
}

#[test]
fn a_suite_killed_by_sigkill_leaves_no_orphans_and_resumes_to_valid_results() {
    killed_suite_then_resumed(libc::SIGKILL);
}

#[test]
fn a_second_suite_on_the_same_folder_refuses_and_the_first_finishes_valid() {
    let d = tempfile::tempdir().unwrap();
    let maps = maps_folder(
        d.path(),
        &[
            "tests/fixtures/maps/short_mixed.toml",
            "tests/fixtures/maps/tiny.toml",
        ],
    );
    let out = d.path().join("suite");
    let args = suite_args(&maps, &out);
    let first = spawn_suite(&args);
    let holder = format!("pid {} suite", first.id());
    wait_for("the first suite's lock", || {
        std::fs::read_to_string(out.join(".multicruise.lock")).is_ok_and(|t| t.contains(&holder))
    });
    let second = spawn_suite(&args).wait_with_output().unwrap();
    assert_eq!(second.status.code(), Some(1));
    let e = String::from_utf8_lossy(&second.stderr);
    assert!(
        e.contains(&format!("output folder {} is in use", out.display())) && e.contains(&holder),
        "{e}"
    );
    let o = first.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", common::text(&o));
    assert_valid_suite(&out);
}

#[test]
fn a_second_run_on_the_same_folder_refuses_naming_the_holder() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    let args: [&std::ffi::OsStr; 5] = [
        "run".as_ref(),
        "--map".as_ref(),
        "maps/map_a.toml".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ];
    let first = spawn(&args);
    wait_for("the first run's worker", || {
        beacon(&out).is_some_and(|(_, t)| t > 1.0)
    });
    let second = spawn(&args).wait_with_output().unwrap();
    assert_eq!(second.status.code(), Some(1));
    let e = String::from_utf8_lossy(&second.stderr);
    assert!(
        e.contains("is in use") && e.contains(&format!("pid {} run", first.id())),
        "{e}"
    );
    signal(first.id(), libc::SIGTERM);
    let o = first.wait_with_output().unwrap();
    assert_eq!(
        json(&out.join("summary.json"))["status"],
        "interrupted",
        "{}",
        common::text(&o)
    );
}
