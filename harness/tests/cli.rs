//! The `multicruise` binary: exit codes and one-line errors, on fixture FMUs (and, in the
//! `slow_e2e_` tests, on the bundled FMU at target/fmu/vdpt.fmu).

use std::path::Path;
use std::process::{Command, Output};

use multicruise_tests::{bundled_fmu, cycle, fixture, write_zip};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_multicruise"))
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run multicruise")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

const POINTMASS_MAP: &str = r#"
[signals]
accel_demand = { variable = "accel_demand" }
road_grade = { variable = "road_grade" }
vehicle_speed = { variable = "vehicle_speed" }
vehicle_accel = { variable = "vehicle_accel" }
distance = { variable = "distance" }
fuel_rate = { variable = "fuel_rate" }
fuel_mass = { variable = "fuel_mass" }
gear = { variable = "gear" }
initial_speed = { variable = "initial_speed" }
"#;

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn assert_one_line_error(o: &Output, needle: &str) {
    assert!(
        !o.status.success(),
        "expected failure, got success: {}",
        stdout(o)
    );
    let e = stderr(o);
    assert!(e.starts_with("multicruise: error: "), "{e}");
    assert_eq!(e.trim_end().lines().count(), 1, "one line: {e}");
    assert!(e.contains(needle), "expected {needle:?} in: {e}");
}

#[test]
fn help_of_every_command_names_defaults_and_units() {
    for args in [
        vec!["--help"],
        vec!["cycle", "--help"],
        vec!["fmu", "--help"],
        vec!["fmu", "path", "--help"],
        vec!["fmu", "info", "--help"],
        vec!["fmu", "check", "--help"],
    ] {
        let o = run(&args);
        assert!(o.status.success(), "{args:?}");
        assert!(!stdout(&o).is_empty());
    }
    let o = stdout(&run(&["cycle", "--help"]));
    for needle in [
        "10 ms",
        "time_s,speed_mps",
        "[default: native]",
        "bundled",
        "0.745 kg/L",
    ] {
        assert!(o.contains(needle), "cycle --help lacks {needle:?}:\n{o}");
    }
}

#[test]
fn cycle_on_a_fixture_writes_summary_and_trace() {
    let dir = tempfile::tempdir().unwrap();
    let map = write(dir.path(), "pm.map.toml", POINTMASS_MAP);
    let trace = write(
        dir.path(),
        "short.csv",
        "time_s,speed_mps\n0,0\n5,0\n15,10\n25,10\n30,0\n50,0\n",
    );
    let out = dir.path().join("out");
    let o = run(&[
        "cycle",
        "--trace",
        &trace,
        "--fmu",
        fixture("pointmass").to_str().unwrap(),
        "--fmu-map",
        &map,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "fuel_g",
        "fuel_l",
        "l_per_100km",
        "mpg",
        "distance_m",
        "max_speed_error_mps",
        "rms_speed_error_mps",
        "time_outside_tolerance_s",
        "idle_fuel_rate_gps",
        "sim_time_s",
        "wall_time_s",
        "trace",
        "backend",
    ] {
        assert!(s.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(s["fmu"]["model_name"], "pointmass");
    assert_eq!(s["backend"], "native");
    assert_eq!(s["sim_time_s"], 50.0);
    // The point mass achieves its demand: the trace is followed, distance = trace distance.
    assert_eq!(s["time_outside_tolerance_s"], 0.0);
    let d = s["distance_m"].as_f64().unwrap();
    assert!((d - 175.0).abs() < 0.05, "{d}");
    // Warm idle (30–50 s): the fixture's idle fuel rate, 0.2 g/s.
    let idle = s["idle_fuel_rate_gps"].as_f64().unwrap();
    assert!((idle - 0.2).abs() < 1e-9, "{idle}");
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "time_s,speed_ref_mps,accel_cmd_mps2,accel_demand_mps2,road_grade_rad,vehicle_speed_mps,\
         vehicle_accel_mps2,distance_m,fuel_rate_gps,fuel_mass_g,gear"
    );
    assert_eq!(csv.lines().count(), 1 + 5001);
}

#[test]
fn an_fmu_error_during_cycle_exits_non_zero_with_call_time_and_log() {
    let dir = tempfile::tempdir().unwrap();
    let map = write(
        dir.path(),
        "fail.map.toml",
        &format!("{POINTMASS_MAP}\n[parameters]\nfail_time = 3.0\n"),
    );
    let out = dir.path().join("out");
    let o = run(&[
        "cycle",
        "--trace",
        cycle("udds.csv").to_str().unwrap(),
        "--fmu",
        fixture("pointmass").to_str().unwrap(),
        "--fmu-map",
        &map,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_one_line_error(
        &o,
        "pointmass.fmu: fmi2DoStep failed with status Error at t = 3 s",
    );
    assert!(stderr(&o).contains("fail_time = 3 s"), "{}", stderr(&o));
}

#[test]
fn bad_fmu_files_exit_non_zero_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let junk = write(dir.path(), "junk.fmu", "junk");
    assert_one_line_error(
        &run(&["fmu", "info", &junk]),
        "junk.fmu is not an FMU: not a zip archive",
    );
    let slip = write_zip(dir.path(), "slip.fmu", &[("../x", b"x")]);
    assert_one_line_error(
        &run(&["fmu", "info", slip.to_str().unwrap()]),
        "would be extracted outside the extraction folder",
    );
    let trace = cycle("udds.csv");
    assert_one_line_error(
        &run(&[
            "cycle",
            "--trace",
            trace.to_str().unwrap(),
            "--fmu",
            &junk,
            "--out",
            dir.path().to_str().unwrap(),
        ]),
        "junk.fmu is not an FMU",
    );
}

#[test]
fn fmu_info_lists_variables() {
    let o = run(&["fmu", "info", fixture("dahlquist").to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    for needle in [
        "FMI version: 2.0",
        "model name:  dahlquist",
        "platforms:   linux64",
        "fail_time",
        "parameter",
        "steps",
    ] {
        assert!(s.contains(needle), "{needle:?} missing:\n{s}");
    }
}

#[test]
fn fmu_check_passes_a_good_fixture_and_fails_a_bad_mapping() {
    let dir = tempfile::tempdir().unwrap();
    let good = write(dir.path(), "pm.map.toml", POINTMASS_MAP);
    let o = run(&[
        "fmu",
        "check",
        fixture("pointmass").to_str().unwrap(),
        "--fmu-map",
        &good,
    ]);
    assert!(o.status.success(), "{}\n{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("ok   backends agree"), "{}", stdout(&o));
    assert!(!stdout(&o).contains("FAIL"), "{}", stdout(&o));

    let bad = write(
        dir.path(),
        "bad.map.toml",
        &POINTMASS_MAP.replace("\"fuel_mass\" }", "\"fuel_mas\" }"),
    );
    let o = run(&[
        "fmu",
        "check",
        fixture("pointmass").to_str().unwrap(),
        "--fmu-map",
        &bad,
    ]);
    assert_one_line_error(&o, "checks failed");
    assert!(stdout(&o).contains("FAIL mapping"), "{}", stdout(&o));
    assert!(
        stdout(&o).contains("nearest names: fuel_mass"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn fmu_path_honours_the_environment_and_explains_a_missing_fmu() {
    let p = fixture("dahlquist");
    let o = bin()
        .args(["fmu", "path"])
        .env("MULTICRUISE_FMU", &p)
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(stdout(&o).trim(), p.display().to_string());
    let o = bin()
        .args(["fmu", "path"])
        .env("MULTICRUISE_FMU", "/nonexistent/vdpt.fmu")
        .output()
        .unwrap();
    assert_one_line_error(&o, "MULTICRUISE_FMU=/nonexistent/vdpt.fmu does not exist");
}

#[test]
fn slow_e2e_fmu_check_passes_on_the_bundled_fmu() {
    let fmu = bundled_fmu();
    let o = run(&["fmu", "check", fmu.to_str().unwrap()]);
    assert!(o.status.success(), "{}\n{}", stdout(&o), stderr(&o));
    assert!(!stdout(&o).contains("FAIL"), "{}", stdout(&o));
}

#[test]
fn usage_errors_use_the_one_error_format_and_exit_2() {
    for (args, needle) in [
        (
            &["suite", "--seeds", "-3", "--out", "x"][..],
            "negative value '-3'",
        ),
        (
            &["regress", "--baseline", "a", "b", "--tolerance-pct", "-1"][..],
            "negative value '-1'",
        ),
        (&["run", "--map"][..], "a value is required for '--map"),
        (&["cycle", "--bogus"][..], "unexpected argument '--bogus'"),
    ] {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.starts_with("multicruise: error: ") && err.contains(needle),
            "{args:?}: {err}"
        );
        assert!(!err.contains("tip: to pass"), "{args:?}: {err}");
    }
    let o = run(&["--version"]);
    assert_eq!(o.status.code(), Some(0));
}
