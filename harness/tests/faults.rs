//! The fault-injection FMU (tests/fixtures/fmu/fault) through `run` and `cycle` on both
//! backends: every fault × command × backend has a documented outcome (exit code, summary
//! status and cause text), the run folder holds a finished MCAP file (read back by the Python
//! `mcap` package) or trace.csv with everything up to at least the last whole simulated second
//! before the fault, and no temporary folder is left behind.
//!
//! Bad outputs that stay finite are caught by the plausibility checks
//! (`harness/src/sim/invariants.rs`), in `run` and `cycle` alike: a negative fuel rate names
//! `fuel_rate`, stuck outputs (nothing moves any more while the commands go on) name
//! `distance`, which no longer advances with the speed output; `fmu check`'s smoke run applies
//! the same checks.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::text;
use multicruise_tests::{fixture, workspace_root};
use serde_json::Value;

/// Simulated time at which every fault fires [s] (the tiny map takes about 3.3 s).
const FAULT_TIME_S: f64 = 1.5;
/// Wall-clock limit for the hang faults [s].
const HANG_TIMEOUT_S: &str = "8";

/// Fault kinds of the fixture (see its source).
#[derive(Debug, Clone, Copy)]
enum Fault {
    Segfault = 1,
    Abort = 2,
    Exit0 = 3,
    BusyHang = 4,
    SleepHang = 5,
    StatusError = 6,
    StatusFatal = 7,
    Nan = 8,
    PosInf = 9,
    NegInf = 10,
    NegFuel = 11,
    Stuck = 12,
}

/// The command a fault goes through (the stuck outputs' frozen distance differs).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Cmd {
    Run,
    Cycle,
}

/// The documented outcome of a fault: exit code, summary status, the cause text's pieces.
struct Expected {
    exit_code: i32,
    status: &'static str,
    cause: Vec<String>,
}

fn expected(f: Fault, cmd: Cmd) -> Expected {
    let at = format!("in doStep at t = {FAULT_TIME_S:.2} s");
    // The first step that starts at or after the fault time ends 10 ms later.
    let after = FAULT_TIME_S + 0.01;
    let cause: Vec<String> = match f {
        Fault::Segfault => vec![format!("FMU crashed: signal 11 (SIGSEGV) {at}")],
        Fault::Abort => vec![format!("FMU crashed: signal 6 (SIGABRT) {at}")],
        Fault::Exit0 => vec![format!(
            "FMU ended the process with exit code 0 {at} without writing results"
        )],
        Fault::BusyHang | Fault::SleepHang => vec![format!(
            "FMU hung: no result within the time limit of {HANG_TIMEOUT_S} s (--timeout-s); killed {at}"
        )],
        Fault::StatusError => vec![
            format!("fmi2DoStep failed with status Error at t = {FAULT_TIME_S} s"),
            format!("fault 6 injected at t = {FAULT_TIME_S} s"),
        ],
        Fault::StatusFatal => vec![
            format!("fmi2DoStep failed with status Fatal at t = {FAULT_TIME_S} s"),
            format!("fault 7 injected at t = {FAULT_TIME_S} s"),
        ],
        Fault::Nan => vec!["output vehicle_speed (FMU variable \"vehicle_speed\") is NaN".into()],
        Fault::PosInf => {
            vec!["output vehicle_speed (FMU variable \"vehicle_speed\") is inf".into()]
        }
        Fault::NegInf => {
            vec!["output vehicle_speed (FMU variable \"vehicle_speed\") is -inf".into()]
        }
        Fault::NegFuel => vec![format!(
            "implausible FMU output fuel_rate (fuel_rate) = -1 at t = {after:.2} s: fuel rate must be finite, ≥ 0"
        )],
        Fault::Stuck => {
            // The frozen distance: 1.5 s at 30 m/s on the tiny map, 2.8 m into the cycle's
            // ramp to 5 m/s.
            let (value, expected_m) = match cmd {
                Cmd::Run => ("45.000000000000945", "0.3000"),
                Cmd::Cycle => ("2.802782127882613", "0.0375"),
            };
            vec![format!(
                "implausible FMU output distance (distance) = {value} at t = {after:.2} s: distance advanced 0.0000 m in 0.01 s while the speed output gives {expected_m} m"
            )]
        }
    };
    Expected {
        exit_code: 1,
        status: "failed",
        cause,
    }
}

/// A copy of the fixture's mapping with the fault's parameters.
fn mapping(dir: &Path, kind: i32, time_s: f64) -> PathBuf {
    let base =
        std::fs::read_to_string(workspace_root().join("tests/fixtures/fmu/fault/fault.map.toml"))
            .expect("fault mapping");
    let text = base
        .replace("fault_kind = 0", &format!("fault_kind = {kind}"))
        .replace(
            "fault_time_s = 1e300",
            &format!("fault_time_s = {time_s:e}"),
        );
    let p = dir.join(format!("fault{kind}.map.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

fn multicruise(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_multicruise"))
        .args(args)
        .current_dir(workspace_root())
        .output()
        .expect("run multicruise")
}

fn json(path: &Path) -> Value {
    serde_json::from_str(
        &std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    )
    .expect("valid JSON")
}

/// The Python `mcap` package's view of a file (tests/scripts/read_mcap.py).
pub fn read_mcap(path: &Path) -> Value {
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
        text(&o)
    );
    serde_json::from_slice(&o.stdout).expect("reader prints JSON")
}

/// Only the outputs are left in `dir`: no temporary folder, no beacon, no partial trace.
fn assert_clean(dir: &Path) {
    let names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    for n in &names {
        assert!(
            ["summary.json", "run.mcap", "trace.csv", ".multicruise.lock"].contains(&n.as_str()),
            "{} left in {}: {names:?}",
            n,
            dir.display()
        );
    }
}

fn check_cause(summary: &Value, e: &Expected, o: &Output) {
    assert_eq!(o.status.code(), Some(e.exit_code), "{}", text(o));
    assert_eq!(summary["status"], e.status, "{summary}");
    let error = summary["error"].as_str().expect("an error text");
    for piece in &e.cause {
        assert!(
            error.contains(piece.as_str()),
            "cause {error:?} lacks {piece:?}"
        );
    }
    // The command's own last line names the same cause.
    assert!(text(o).contains(&e.cause[0]), "{}", text(o));
}

fn run_case(fault: Fault, backend: &str) {
    let d = tempfile::tempdir().unwrap();
    let map = mapping(d.path(), fault as i32, FAULT_TIME_S);
    let out = d.path().join("run");
    let fmu = fixture("fault");
    let o = multicruise(&[
        "run".as_ref(),
        "--map".as_ref(),
        "tests/fixtures/maps/tiny.toml".as_ref(),
        "--traffic-presets".as_ref(),
        "maps/traffic.toml".as_ref(),
        "--fmu".as_ref(),
        fmu.as_os_str(),
        "--fmu-map".as_ref(),
        map.as_os_str(),
        "--backend".as_ref(),
        backend.as_ref(),
        "--timeout-s".as_ref(),
        HANG_TIMEOUT_S.as_ref(),
        // Every FMU step recorded, so that "up to the last whole second" is checked at 100 Hz.
        "--record".as_ref(),
        "full".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let e = expected(fault, Cmd::Run);
    let s = json(&out.join("summary.json"));
    check_cause(&s, &e, &o);
    let r = read_mcap(&out.join("run.mcap"));
    assert_eq!(r["finished"], true, "{r}");
    // Everything up to at least the last whole simulated second before the fault.
    let last_s = r["topics"]["/ego/state"]["last_log_time_ns"]
        .as_f64()
        .unwrap()
        * 1e-9;
    assert!(
        last_s >= FAULT_TIME_S.floor() - 0.011,
        "/ego/state ends at {last_s} s, the fault was at {FAULT_TIME_S} s"
    );
    let events: Vec<&str> = r["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert!(
        events.iter().any(|t| t.contains(e.cause[0].as_str())),
        "no /events message names the cause: {events:?}"
    );
    // The summary's counts are the file's.
    for (topic, n) in s["mcap_message_counts"].as_object().unwrap() {
        let in_file = r["topics"][topic]["count"].as_u64().unwrap_or(0);
        assert!(in_file >= n.as_u64().unwrap(), "{topic}: {in_file} < {n}");
    }
    assert_clean(&out);
}

/// A 10 s speed trace.
fn trace(dir: &Path) -> PathBuf {
    let p = dir.join("trace.csv");
    std::fs::write(&p, "time_s,speed_mps\n0,0\n2,5\n6,10\n10,0\n").unwrap();
    p
}

fn cycle_case(fault: Fault, backend: &str) {
    let d = tempfile::tempdir().unwrap();
    let map = mapping(d.path(), fault as i32, FAULT_TIME_S);
    let out = d.path().join("cycle");
    let fmu = fixture("fault");
    let tr = trace(d.path());
    let o = multicruise(&[
        "cycle".as_ref(),
        "--trace".as_ref(),
        tr.as_os_str(),
        "--fmu".as_ref(),
        fmu.as_os_str(),
        "--fmu-map".as_ref(),
        map.as_os_str(),
        "--backend".as_ref(),
        backend.as_ref(),
        "--timeout-s".as_ref(),
        HANG_TIMEOUT_S.as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let e = expected(fault, Cmd::Cycle);
    let s = json(&out.join("summary.json"));
    check_cause(&s, &e, &o);
    let csv = std::fs::read_to_string(out.join("trace.csv")).expect("a trace.csv");
    let mut lines = csv.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("time_s,speed_ref_mps,accel_cmd_mps2,")
    );
    let times: Vec<f64> = lines
        .map(|l| {
            l.split(',')
                .next()
                .unwrap()
                .parse()
                .expect("complete rows only")
        })
        .collect();
    assert_eq!(times.len() as u64, s["trace_rows"].as_u64().unwrap());
    let last = *times.last().expect("rows before the fault");
    assert!(
        last >= FAULT_TIME_S.floor() - 0.011 && last <= FAULT_TIME_S + 1e-9,
        "trace ends at {last} s"
    );
    assert_clean(&out);
}

macro_rules! table {
    ($($name:ident: $fault:ident, $cmd:ident, $backend:literal;)*) => {
        $(
            #[test]
            fn $name() {
                $cmd(Fault::$fault, $backend);
            }
        )*
    };
}

table! {
    run_native_segfault: Segfault, run_case, "native";
    run_fmpy_segfault: Segfault, run_case, "fmpy";
    run_native_abort: Abort, run_case, "native";
    run_fmpy_abort: Abort, run_case, "fmpy";
    run_native_exit0: Exit0, run_case, "native";
    run_fmpy_exit0: Exit0, run_case, "fmpy";
    run_native_busy_hang: BusyHang, run_case, "native";
    run_fmpy_busy_hang: BusyHang, run_case, "fmpy";
    run_native_sleep_hang: SleepHang, run_case, "native";
    run_fmpy_sleep_hang: SleepHang, run_case, "fmpy";
    run_native_fmi2_error: StatusError, run_case, "native";
    run_fmpy_fmi2_error: StatusError, run_case, "fmpy";
    run_native_fmi2_fatal: StatusFatal, run_case, "native";
    run_fmpy_fmi2_fatal: StatusFatal, run_case, "fmpy";
    run_native_nan: Nan, run_case, "native";
    run_fmpy_nan: Nan, run_case, "fmpy";
    run_native_pos_inf: PosInf, run_case, "native";
    run_fmpy_pos_inf: PosInf, run_case, "fmpy";
    run_native_neg_inf: NegInf, run_case, "native";
    run_fmpy_neg_inf: NegInf, run_case, "fmpy";
    cycle_native_segfault: Segfault, cycle_case, "native";
    cycle_fmpy_segfault: Segfault, cycle_case, "fmpy";
    cycle_native_abort: Abort, cycle_case, "native";
    cycle_fmpy_abort: Abort, cycle_case, "fmpy";
    cycle_native_exit0: Exit0, cycle_case, "native";
    cycle_fmpy_exit0: Exit0, cycle_case, "fmpy";
    cycle_native_busy_hang: BusyHang, cycle_case, "native";
    cycle_fmpy_sleep_hang: SleepHang, cycle_case, "fmpy";
    cycle_native_fmi2_error: StatusError, cycle_case, "native";
    cycle_fmpy_fmi2_fatal: StatusFatal, cycle_case, "fmpy";
    run_native_negative_fuel: NegFuel, run_case, "native";
    run_fmpy_negative_fuel: NegFuel, run_case, "fmpy";
    run_native_stuck_outputs: Stuck, run_case, "native";
    run_fmpy_stuck_outputs: Stuck, run_case, "fmpy";
    cycle_native_negative_fuel: NegFuel, cycle_case, "native";
    cycle_fmpy_negative_fuel: NegFuel, cycle_case, "fmpy";
    cycle_native_stuck_outputs: Stuck, cycle_case, "native";
    cycle_fmpy_stuck_outputs: Stuck, cycle_case, "fmpy";
}

#[test]
fn without_a_fault_the_fault_fmu_drives_like_a_vehicle_through_run_and_cycle() {
    let d = tempfile::tempdir().unwrap();
    let fmu = fixture("fault");
    let map = workspace_root().join("tests/fixtures/fmu/fault/fault.map.toml");
    let out = d.path().join("run");
    let o = multicruise(&[
        "run".as_ref(),
        "--map".as_ref(),
        "tests/fixtures/maps/tiny.toml".as_ref(),
        "--traffic-presets".as_ref(),
        "maps/traffic.toml".as_ref(),
        "--fmu".as_ref(),
        fmu.as_os_str(),
        "--fmu-map".as_ref(),
        map.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["status"], "ok");
    assert!(s["fuel_g"].as_f64().unwrap() > 0.0);
    assert_eq!(read_mcap(&out.join("run.mcap"))["finished"], true);
    assert_clean(&out);
    let tr = trace(d.path());
    let out = d.path().join("cycle");
    let o = multicruise(&[
        "cycle".as_ref(),
        "--trace".as_ref(),
        tr.as_os_str(),
        "--fmu".as_ref(),
        fmu.as_os_str(),
        "--fmu-map".as_ref(),
        map.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["status"], "ok");
    let rows = std::fs::read_to_string(out.join("trace.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 1 + 1001, "header + 0…10 s at 10 ms");
    assert_clean(&out);
}

#[test]
fn a_crashed_run_replaces_the_previous_runs_ok_summary() {
    let d = tempfile::tempdir().unwrap();
    let fmu = fixture("fault");
    let out = d.path().join("run");
    let args = |map: &Path| -> Vec<std::ffi::OsString> {
        vec![
            "run".into(),
            "--map".into(),
            "tests/fixtures/maps/tiny.toml".into(),
            "--traffic-presets".into(),
            "maps/traffic.toml".into(),
            "--fmu".into(),
            fmu.clone().into(),
            "--fmu-map".into(),
            map.into(),
            "--out".into(),
            out.clone().into(),
        ]
    };
    let ok = mapping(d.path(), 0, 1e300);
    let a: Vec<_> = args(&ok);
    let o = multicruise(&a.iter().map(|s| s.as_os_str()).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", text(&o));
    let crash = mapping(d.path(), Fault::Segfault as i32, FAULT_TIME_S);
    let a: Vec<_> = args(&crash);
    let o = multicruise(&a.iter().map(|s| s.as_os_str()).collect::<Vec<_>>());
    assert!(!o.status.success());
    let s = json(&out.join("summary.json"));
    assert_eq!(
        s["status"], "failed",
        "the old ok summary must not survive: {s}"
    );
}

#[test]
fn fmpy_with_a_bad_binary_and_a_relative_out_names_the_binarys_error() {
    // Item 9 of the issue: FMPy changes the working directory while loading the binary.
    let d = tempfile::tempdir().unwrap();
    let entries = multicruise_tests::fixture_entries("pointmass");
    let owned: Vec<(String, Vec<u8>)> = entries
        .into_iter()
        .map(|(n, b)| {
            if n.ends_with(".so") {
                (n, b"not an ELF file".to_vec())
            } else {
                (n, b)
            }
        })
        .collect();
    let refs: Vec<(&str, &[u8])> = owned
        .iter()
        .map(|(n, b)| (n.as_str(), b.as_slice()))
        .collect();
    let fmu = multicruise_tests::write_zip(d.path(), "bad.fmu", &refs);
    let pointmass_map = d.path().join("pm.map.toml");
    std::fs::write(
        &pointmass_map,
        "interface = \"acceleration\"\n[signals]\naccel_demand = { variable = \"accel_demand\", unit = \"m/s2\" }\nvehicle_speed = { variable = \"vehicle_speed\", unit = \"m/s\" }\nfuel_rate = { variable = \"fuel_rate\", unit = \"g/s\" }\n",
    )
    .unwrap();
    let root = workspace_root();
    let o = Command::new(env!("CARGO_BIN_EXE_multicruise"))
        .args(["run", "--map"])
        .arg(root.join("tests/fixtures/maps/tiny.toml"))
        .arg("--traffic-presets")
        .arg(root.join("maps/traffic.toml"))
        .arg("--fmu")
        .arg(&fmu)
        .arg("--fmu-map")
        .arg(&pointmass_map)
        .args(["--backend", "fmpy", "--out", "out/r"])
        .current_dir(d.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let s = json(&d.path().join("out/r/summary.json"));
    let e = s["error"].as_str().unwrap();
    assert!(
        !e.contains("cannot write")
            && e.contains("bad.fmu")
            && e.contains("cannot load the FMU binary")
            && e.contains("file too short"),
        "the FMU's own error must be kept: {e}"
    );
    assert!(text(&o).contains(e), "{}", text(&o));
    assert_clean(&d.path().join("out/r"));
}

fn suite_case(backend: &str) {
    let d = tempfile::tempdir().unwrap();
    let maps = d.path().join("maps");
    std::fs::create_dir_all(&maps).unwrap();
    let root = workspace_root();
    for f in [
        "tests/fixtures/maps/short_mixed.toml",
        "tests/fixtures/maps/tiny.toml",
        "maps/traffic.toml",
    ] {
        let src = root.join(f);
        std::fs::copy(&src, maps.join(src.file_name().unwrap())).unwrap();
    }
    // tiny arrives after about 3.3 s, before the fault; short_mixed does not.
    let map = mapping(d.path(), Fault::Segfault as i32, 5.0);
    let fmu = fixture("fault");
    let out = d.path().join("suite");
    let o = multicruise(&[
        "suite".as_ref(),
        "--maps".as_ref(),
        maps.as_os_str(),
        "--traffic".as_ref(),
        "heavy".as_ref(),
        "--protocols".as_ref(),
        "lane-following".as_ref(),
        "--seeds".as_ref(),
        "1".as_ref(),
        "--fmu".as_ref(),
        fmu.as_os_str(),
        "--fmu-map".as_ref(),
        map.as_os_str(),
        "--backend".as_ref(),
        backend.as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let r = json(&out.join("results.json"));
    assert_eq!(r["complete"], true);
    let runs = r["runs"].as_array().unwrap();
    let failed = runs.iter().find(|x| x["map"] == "short_mixed").unwrap();
    assert_eq!(failed["status"], "failed");
    assert_eq!(
        failed["error"],
        "FMU crashed: signal 11 (SIGSEGV) in doStep at t = 5.00 s"
    );
    assert_eq!(failed["exit_status"], "exit code 1");
    let ok = runs.iter().find(|x| x["map"] == "tiny").unwrap();
    assert_eq!(
        ok["status"], "ok",
        "the suite carries on past the failed run: {ok}"
    );
    for run in runs {
        let dir = out.join(run["dir"].as_str().unwrap());
        assert_eq!(read_mcap(&dir.join("run.mcap"))["finished"], true);
        let mode = std::os::unix::fs::PermissionsExt::mode(
            &std::fs::metadata(dir.join("summary.json"))
                .unwrap()
                .permissions(),
        );
        assert_eq!(mode & 0o777, 0o644);
    }
    for f in ["results.json", "results.csv", "aggregates.csv"] {
        let mode = std::os::unix::fs::PermissionsExt::mode(
            &std::fs::metadata(out.join(f)).unwrap().permissions(),
        );
        assert_eq!(mode & 0o777, 0o644, "{f}");
    }
}

#[test]
fn suite_native_carries_on_past_a_crashed_run() {
    suite_case("native");
}

#[test]
fn suite_fmpy_carries_on_past_a_crashed_run() {
    suite_case("fmpy");
}

/// `fmu check` with the fault at 1.5 s, inside its 2 s smoke run: both backends' smoke runs
/// FAIL naming the variable, the time and the value, and the command exits 1.
fn check_case(fault: Fault, expected_line: &str) {
    let d = tempfile::tempdir().unwrap();
    let map = mapping(d.path(), fault as i32, FAULT_TIME_S);
    let fmu = fixture("fault");
    let o = multicruise(&[
        "fmu".as_ref(),
        "check".as_ref(),
        fmu.as_os_str(),
        "--fmu-map".as_ref(),
        map.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    for backend in ["native", "fmpy"] {
        let line = format!("FAIL smoke run ({backend}): {expected_line}");
        assert!(text(&o).contains(&line), "no {line:?} in {}", text(&o));
    }
}

#[test]
fn check_negative_fuel() {
    check_case(
        Fault::NegFuel,
        "implausible FMU output fuel_rate (fuel_rate) = -1 at t = 1.51 s: fuel rate must be finite, ≥ 0",
    );
}

#[test]
fn check_stuck_outputs() {
    // Stuck at 0.5625 m, 1.5 s into the smoke run's 0.5 m/s² from standstill.
    check_case(
        Fault::Stuck,
        "implausible FMU output distance (distance) = 0.5624999999999934 at t = 1.51 s: distance advanced 0.0000 m in 0.01 s while the speed output gives 0.0075 m",
    );
}
