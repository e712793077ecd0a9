//! Recording levels and Foxglove conformance: whole short runs at every level, every message
//! validated by the Python `jsonschema` package against the schema embedded in its channel, and
//! every `/scene` message against Foxglove's official `foxglove.SceneUpdate` schema
//! (tests/fixtures/foxglove/SceneUpdate.json).

use std::path::{Path, PathBuf};
use std::process::Command;

use multicruise::scenario::{ScenarioSpec, run_scenario};
use multicruise::sim::CoSimParams;
use multicruise::sim::params::RecordLevel;
use multicruise_tests::workspace_root;
use serde_json::Value;

fn spec(map: &str, traffic: &str, level: RecordLevel, out: PathBuf) -> ScenarioSpec {
    let root = workspace_root();
    ScenarioSpec {
        map: root.join(map),
        traffic_presets: root.join("maps/traffic.toml"),
        traffic: traffic.to_owned(),
        protocol: multicruise_planner::Protocol::MultiCruise,
        seed: 2,
        lead_amplitude_mps: None,
        traffic_window: None,
        fmu: multicruise::fmu::locate::bundled_fmu().expect("bundled FMU (scripts/package-fmu)"),
        fmu_map: None,
        backend: multicruise::fmu::Backend::Native,
        fuel_table: None,
        planner_params: None,
        cosim: CoSimParams {
            record: level,
            ..CoSimParams::default()
        },
        out,
    }
}

fn validate(mcap: &Path) -> Value {
    let root = workspace_root();
    let python = root.join(".venv/bin/python");
    assert!(
        python.is_file(),
        "no project venv at {}: run scripts/setup",
        python.display()
    );
    let o = Command::new(python)
        .arg(root.join("tests/scripts/validate_mcap.py"))
        .arg(mcap)
        .arg(root.join("tests/fixtures/foxglove/SceneUpdate.json"))
        .output()
        .expect("run the python validator");
    assert!(
        o.status.success(),
        "validator failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("validator prints JSON")
}

/// Runs `map` at `level` and checks every message; returns the file size [bytes].
fn check_run(map: &str, traffic: &str, level: RecordLevel) -> u64 {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let s = run_scenario(&spec(map, traffic, level, out.clone()), &mut |_, _| {})
        .unwrap_or_else(|e| panic!("{map} at {level}: {e}"));
    let mcap = out.join("run.mcap");
    let v = validate(&mcap);
    let meta = &v["metadata"]["multicruise.recording"];
    assert_eq!(meta["record_level"], level.as_str(), "{map}: {meta}");
    let rates = level.rates();
    let mut expected = vec!["/ego/state", "/ego/plan", "/ego/fmu", "/events"];
    if rates.traffic_period_s.is_some() {
        expected.push("/traffic");
    }
    if rates.scene_period_s.is_some() {
        expected.push("/scene");
        assert_eq!(v["scene_schema_is_official"], true, "{map} at {level}");
    }
    for topic in &expected {
        let t = &v["topics"][topic];
        assert!(
            t["count"].as_u64().unwrap_or(0) > 0,
            "{map} at {level}: no {topic}: {v}"
        );
        assert_eq!(
            t["invalid"], 0,
            "{map} at {level}: invalid {topic} messages: {}",
            t["errors"]
        );
        assert_eq!(
            t["count"], s.mcap_message_counts[*topic],
            "{topic}: count vs summary"
        );
    }
    let written: Vec<&String> = v["topics"].as_object().unwrap().keys().collect();
    assert_eq!(
        written.len(),
        expected.len(),
        "{map} at {level}: topics {written:?}"
    );
    // The decimation of /ego/state: one message per period of the level.
    let per_s = 1.0 / rates.ego_state_period_s.max(0.01);
    let n_state = s.mcap_message_counts["/ego/state"] as f64;
    assert!(
        (n_state - s.sim_time_s * per_s).abs() <= 2.0,
        "{map} at {level}: {n_state} /ego/state messages in {} s",
        s.sim_time_s
    );
    std::fs::metadata(&mcap).unwrap().len()
}

#[test]
fn slow_e2e_every_message_of_every_level_is_valid_and_smaller_levels_write_less() {
    for (map, traffic) in [
        ("maps/simple.toml", "moderate"),
        ("tests/fixtures/maps/short_mixed.toml", "heavy"),
    ] {
        let sizes: Vec<u64> = RecordLevel::ALL
            .into_iter()
            .map(|level| check_run(map, traffic, level))
            .collect();
        assert!(
            sizes[0] < sizes[1] && sizes[1] < sizes[2],
            "{map}: sizes minimal, default, full = {sizes:?}"
        );
    }
}

#[test]
fn record_levels_parse_by_name_and_name_the_allowed_values() {
    for level in RecordLevel::ALL {
        assert_eq!(RecordLevel::parse(level.as_str()), Ok(level));
    }
    let e = RecordLevel::parse("most").unwrap_err();
    assert!(e.contains("minimal, default, full"), "{e}");
}
