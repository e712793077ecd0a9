//! The swap-in without surprises (issue 11, item 5): the README's swap-in section walked through
//! from a folder other than the repository root with a foreign-named FMU; the FMI 2.0 FMU and
//! its FMI 3.0 export give identical cycle traces; a cycle the FMU did not follow fails; no
//! traffic presets are needed where no traffic runs; the mapping is recorded everywhere.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::text;
use multicruise_tests::{archive_entries, bundled_fmu, cycle, workspace_root, write_zip};
use serde_json::Value;

/// Harness signal → the foreign FMU's variable name (dotted, as OEM models name them).
const FOREIGN_NAMES: [(&str, &str); 8] = [
    ("accel_demand", "Driver.a_dem"),
    ("road_grade", "Env.grade"),
    ("vehicle_speed", "Chassis.v"),
    ("vehicle_accel", "Chassis.a"),
    ("distance", "Chassis.s"),
    ("fuel_rate", "Engine.mdot_fuel"),
    ("fuel_mass", "Engine.m_fuel"),
    ("initial_speed", "Init.v0"),
];

/// `multicruise ARGS` run in `cwd`, with no bundled-FMU override (the binary finds its own).
fn mc_in(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_multicruise"))
        .args(args)
        .current_dir(cwd)
        .env("MULTICRUISE_FMU", bundled_fmu())
        .output()
        .expect("run multicruise")
}

fn json(path: &Path) -> Value {
    let t = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&t).unwrap()
}

/// The bundled FMU with its variables renamed to foreign names (the binary works by value
/// reference, so it runs unchanged), written to `dir/oem.fmu`, and its mapping `oem.map.toml`.
fn foreign_fmu(dir: &Path) -> (PathBuf, PathBuf) {
    let entries = archive_entries(&bundled_fmu());
    let mut renamed: Vec<(String, Vec<u8>)> = Vec::new();
    for (name, bytes) in entries {
        if name.ends_with('/') {
            continue;
        }
        if name == "modelDescription.xml" {
            let mut xml = String::from_utf8(bytes).unwrap();
            for (ours, theirs) in FOREIGN_NAMES {
                let from = format!("name=\"{ours}\"");
                assert!(xml.contains(&from), "the bundled FMU declares {ours}");
                xml = xml.replace(&from, &format!("name=\"{theirs}\""));
            }
            renamed.push((name, xml.into_bytes()));
        } else {
            renamed.push((name, bytes));
        }
    }
    let refs: Vec<(&str, &[u8])> = renamed
        .iter()
        .map(|(n, b)| (n.as_str(), b.as_slice()))
        .collect();
    let fmu = write_zip(dir, "oem.fmu", &refs);
    let mut map = String::from("interface = \"acceleration\"\n[signals]\n");
    for (ours, theirs) in FOREIGN_NAMES {
        map.push_str(&format!("{ours} = {{ variable = \"{theirs}\" }}\n"));
    }
    let map_path = dir.join("oem.map.toml");
    std::fs::write(&map_path, map).unwrap();
    (fmu, map_path)
}

/// The README's swap-in section, step by step, in a scratch folder (not the repository root),
/// with relative paths as a user would type them there.
#[test]
fn the_readme_swap_in_walkthrough_runs_outside_the_repository_root_with_a_foreign_named_fmu() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    let (_, map_path) = foreign_fmu(cwd);
    let map_digest = multicruise::digest::fnv1a_hex(&std::fs::read(&map_path).unwrap());
    // Only the map without background traffic: no traffic.toml anywhere in the scratch folder.
    std::fs::create_dir(cwd.join("maps")).unwrap();
    std::fs::copy(
        workspace_root().join("maps/simple.toml"),
        cwd.join("maps/simple.toml"),
    )
    .unwrap();

    let o = mc_in(cwd, &["fmu", "info", "oem.fmu"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("Chassis.v"), "{}", text(&o));

    let o = mc_in(
        cwd,
        &["fmu", "check", "oem.fmu", "--fmu-map", "oem.map.toml"],
    );
    assert!(o.status.success(), "{}", text(&o));

    let o = mc_in(
        cwd,
        &[
            "calibrate",
            "--fmu",
            "oem.fmu",
            "--fmu-map",
            "oem.map.toml",
            "--out",
            "oem_fuel.csv",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(cwd.join("oem_fuel.csv").is_file());

    let o = mc_in(
        cwd,
        &[
            "suite",
            "--protocols",
            "multicruise,lane-following",
            "--maps",
            "maps",
            "--seeds",
            "1",
            "--jobs",
            "2",
            "--fmu",
            "oem.fmu",
            "--fmu-map",
            "oem.map.toml",
            "--fuel-table",
            "oem_fuel.csv",
            "--out",
            "results/oem",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        !text(&o).contains("warning"),
        "a calibrated table: no warning\n{}",
        text(&o)
    );
    let results = json(&cwd.join("results/oem/results.json"));
    assert_eq!(results["inputs"]["fmu"]["mapping"]["path"], "oem.map.toml");
    assert_eq!(results["inputs"]["fmu"]["mapping"]["digest"], map_digest);
    let runs = results["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2, "simple × 2 protocols × 1 seed");
    for run in runs {
        assert_eq!(run["status"], "ok", "{}", run["error"]);
        let dir = cwd.join("results/oem").join(run["dir"].as_str().unwrap());
        let s = json(&dir.join("summary.json"));
        assert_eq!(s["fmu_map"]["path"], "oem.map.toml");
        assert_eq!(s["fmu_map"]["digest"], map_digest);
        assert!(
            s["fuel_table"].as_str().unwrap().ends_with("oem_fuel.csv"),
            "{}",
            s["fuel_table"]
        );
    }

    let o = mc_in(cwd, &["report", "results/oem"]);
    assert!(o.status.success(), "{}", text(&o));
    let html = std::fs::read_to_string(cwd.join("results/oem/report.html")).unwrap();
    assert!(
        html.contains(&format!("oem.map.toml (digest {map_digest})")),
        "the report names the mapping and its digest"
    );
}

/// `suite` outside the repository root: the default `--maps maps` is named as an absolute path.
#[test]
fn suite_outside_the_repository_root_names_the_maps_folder_it_looked_for() {
    let dir = tempfile::tempdir().unwrap();
    let o = mc_in(
        dir.path(),
        &[
            "suite",
            "--protocols",
            "multicruise,lane-following",
            "--seeds",
            "1",
            "--out",
            "r",
        ],
    );
    assert!(!o.status.success());
    let t = text(&o);
    let expected = std::fs::canonicalize(dir.path()).unwrap().join("maps");
    assert!(
        t.contains("--maps") && t.contains(&expected.display().to_string()),
        "{t}"
    );
}

/// A maps folder with traffic maps but no presets file: the error names the absolute path, that
/// it is the default and the option that names another.
#[test]
fn a_missing_default_traffic_presets_file_is_named_with_the_option_to_replace_it() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("maps")).unwrap();
    std::fs::copy(
        workspace_root().join("maps/map_a.toml"),
        dir.path().join("maps/map_a.toml"),
    )
    .unwrap();
    let o = mc_in(
        dir.path(),
        &[
            "suite",
            "--protocols",
            "multicruise,lane-following",
            "--maps",
            "maps",
            "--out",
            "r",
        ],
    );
    assert!(!o.status.success());
    let t = text(&o);
    let expected = std::path::absolute(dir.path().join("maps/traffic.toml")).unwrap();
    assert!(t.contains(&expected.display().to_string()), "{t}");
    assert!(
        t.contains("--traffic-presets") && t.contains("--maps"),
        "{t}"
    );
}

/// `run --map` on a map without background traffic, with no traffic.toml beside it; with a
/// foreign `--fmu` and no `--fuel-table` it warns, names `calibrate`, and the summary says the
/// planner used the sedan's table.
#[test]
fn run_without_traffic_needs_no_presets_and_warns_about_the_bundled_fuel_table() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    foreign_fmu(cwd);
    std::fs::copy(
        workspace_root().join("maps/simple.toml"),
        cwd.join("simple.toml"),
    )
    .unwrap();
    let o = mc_in(
        cwd,
        &[
            "run",
            "--map",
            "simple.toml",
            "--fmu",
            "oem.fmu",
            "--fmu-map",
            "oem.map.toml",
            "--out",
            "r",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning")
            && err.contains("multicruise calibrate --fmu oem.fmu --fmu-map oem.map.toml"),
        "{err}"
    );
    let s = json(&cwd.join("r/summary.json"));
    assert_eq!(s["status"], "ok", "{}", s["error"]);
    assert_eq!(
        s["fuel_table"],
        multicruise::scenario::BUNDLED_FUEL_TABLE_NAME
    );
    assert!(s["fuel_table"].as_str().unwrap().contains("sedan"));
    assert_eq!(s["fmu_map"]["path"], "oem.map.toml");

    // The bundled FMU with the bundled table: nothing to warn about, and no mapping recorded.
    let o = mc_in(cwd, &["run", "--map", "simple.toml", "--out", "b"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("warning"));
    assert!(json(&cwd.join("b/summary.json"))["fmu_map"].is_null());
}

fn udds_trace(cwd: &Path, fmu: &Path, backend: &str, out: &str) -> Vec<u8> {
    let o = mc_in(
        cwd,
        &[
            "cycle",
            "--trace",
            cycle("udds.csv").to_str().unwrap(),
            "--fmu",
            fmu.to_str().unwrap(),
            "--backend",
            backend,
            "--out",
            out,
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let s = json(&cwd.join(out).join("summary.json"));
    assert_eq!(s["trace_followed"], true);
    std::fs::read(cwd.join(out).join("trace.csv")).unwrap()
}

fn fmi3_export() -> PathBuf {
    let p = workspace_root().join("target/fmu/vdpt_fmi3.fmu");
    assert!(
        p.is_file(),
        "{} is missing: run scripts/package-fmu",
        p.display()
    );
    p
}

/// The must-show: `multicruise cycle` on UDDS with vdpt.fmu (FMI 2.0) and its FMI 3.0 export
/// writes byte-identical trace.csv files (native backend).
#[test]
fn cycle_udds_traces_of_the_fmi2_fmu_and_its_fmi3_export_are_identical_native() {
    let dir = tempfile::tempdir().unwrap();
    let a = udds_trace(dir.path(), &bundled_fmu(), "native", "fmi2");
    let b = udds_trace(dir.path(), &fmi3_export(), "native", "fmi3");
    assert!(a.len() > 100_000, "a full UDDS trace");
    assert!(a == b, "trace.csv differs between FMI 2.0 and FMI 3.0");
}

/// The same on the fmpy backend, against the native FMI 2.0 trace.
#[test]
fn slow_e2e_cycle_udds_traces_of_the_fmi2_fmu_and_its_fmi3_export_are_identical_fmpy() {
    let dir = tempfile::tempdir().unwrap();
    let native = udds_trace(dir.path(), &bundled_fmu(), "native", "n");
    let a = udds_trace(dir.path(), &bundled_fmu(), "fmpy", "fmi2");
    let b = udds_trace(dir.path(), &fmi3_export(), "fmpy", "fmi3");
    assert!(a == native, "fmpy FMI 2.0 trace differs from native");
    assert!(b == native, "fmpy FMI 3.0 trace differs from native");
}

/// A model that does not follow the trace (its acceleration input scaled by 1/1000 by the
/// mapping): `cycle` fails with the time outside the band; `--allow-trace-deviation` accepts it
/// loudly and the summary still says the trace was not followed.
#[test]
fn cycle_fails_when_the_fmu_does_not_follow_the_trace_unless_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    let bundled =
        std::fs::read_to_string(workspace_root().join("harness/data/vdpt.map.toml")).unwrap();
    let from = r#"variable = "accel_demand", unit = "m/s2" }"#;
    assert!(bundled.contains(from));
    let weak = bundled.replace(from, r#"variable = "accel_demand", scale = 1000.0 }"#);
    std::fs::write(cwd.join("weak.map.toml"), weak).unwrap();
    let udds = cycle("udds.csv");
    let args = |out: &str| -> Vec<String> {
        [
            "cycle",
            "--trace",
            udds.to_str().unwrap(),
            "--fmu-map",
            "weak.map.toml",
            "--out",
            out,
        ]
        .map(String::from)
        .to_vec()
    };
    let a = args("fail");
    let o = mc_in(cwd, &a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(!o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("did not follow the trace"),
        "{}",
        text(&o)
    );
    let s = json(&cwd.join("fail/summary.json"));
    assert_eq!(s["status"], "failed");
    assert_eq!(s["trace_followed"], false);
    let outside = s["time_outside_tolerance_s"].as_f64().unwrap();
    assert!(outside > s["max_time_outside_tolerance_s"].as_f64().unwrap());
    assert!(
        s["error"]
            .as_str()
            .unwrap()
            .contains(&format!("{outside:.2} s outside"))
    );

    let mut a = args("allowed");
    a.push("--allow-trace-deviation".into());
    let o = mc_in(cwd, &a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("warning"));
    let s = json(&cwd.join("allowed/summary.json"));
    assert_eq!(s["status"], "ok");
    assert_eq!(s["trace_followed"], false);
}

/// A worker that crashes (the fault FMU's segfault at t = 1 s) leaves the supervisor to write
/// the summary: it records the mapping too.
#[test]
fn the_summary_of_a_crashed_run_records_the_mapping() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    let map =
        std::fs::read_to_string(workspace_root().join("tests/fixtures/fmu/fault/fault.map.toml"))
            .unwrap()
            .replace("fault_kind = 0", "fault_kind = 1")
            .replace("fault_time_s = 1e300", "fault_time_s = 1.0");
    std::fs::write(cwd.join("segv.map.toml"), &map).unwrap();
    std::fs::copy(
        workspace_root().join("maps/simple.toml"),
        cwd.join("simple.toml"),
    )
    .unwrap();
    let fmu = multicruise_tests::fixture("fault");
    let o = mc_in(
        cwd,
        &[
            "run",
            "--map",
            "simple.toml",
            "--fmu",
            fmu.to_str().unwrap(),
            "--fmu-map",
            "segv.map.toml",
            "--out",
            "r",
        ],
    );
    assert!(!o.status.success(), "{}", text(&o));
    let s = json(&cwd.join("r/summary.json"));
    assert_eq!(s["status"], "failed");
    assert!(
        s["error"].as_str().unwrap().contains("crashed"),
        "the supervisor wrote it: {}",
        s["error"]
    );
    assert_eq!(s["fmu_map"]["path"], "segv.map.toml");
    assert_eq!(
        s["fmu_map"]["digest"],
        multicruise::digest::fnv1a_hex(map.as_bytes())
    );
}
