//! `multicruise run`: the co-simulation end to end with the bundled FMU (target/fmu/vdpt.fmu),
//! the planner and traffic; the MCAP file read back by an independent reader (the Python `mcap`
//! package in the project's venv).

mod common;
use common::{multicruise, text};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use multicruise_tests::{fixture, workspace_root};
use serde_json::Value;

fn summary(dir: &Path) -> Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json written");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

fn scenario(
    map: &str,
    traffic: &str,
    protocol: &str,
    seed: u64,
    out: &Path,
    extra: &[&str],
) -> (Output, Value) {
    let seed = seed.to_string();
    let mut args = vec![
        "run",
        "--map",
        map,
        "--traffic",
        traffic,
        "--traffic-presets",
        "maps/traffic.toml",
        "--protocol",
        protocol,
        "--seed",
        &seed,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = multicruise(&args);
    let s = summary(out);
    (o, s)
}

/// The independent reader's view of an MCAP file.
fn read_mcap(path: &Path) -> Value {
    let root = workspace_root();
    let python = root.join(".venv/bin/python");
    assert!(
        python.is_file(),
        "no project venv at {}: run scripts/setup",
        python.display()
    );
    let o = Command::new(python)
        .arg(root.join("tests/scripts/read_mcap.py"))
        .arg(path)
        .output()
        .expect("run the python mcap reader");
    assert!(
        o.status.success(),
        "python mcap reader failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("reader prints JSON")
}

const TOPICS: [&str; 6] = [
    "/ego/state",
    "/ego/plan",
    "/ego/fmu",
    "/traffic",
    "/events",
    "/scene",
];

fn assert_mcap_matches_summary(dir: &Path, s: &Value) {
    let r = read_mcap(&dir.join("run.mcap"));
    assert_eq!(r["finished"], true, "MCAP summary section missing");
    let counts = &s["mcap_message_counts"];
    let mut total = 0;
    for topic in TOPICS {
        let t = &r["topics"][topic];
        assert!(
            t.is_object(),
            "channel {topic} missing from the MCAP file: {r}"
        );
        assert_eq!(
            t["count"], counts[topic],
            "{topic}: reader count vs summary"
        );
        assert_eq!(t["all_json"], true, "{topic}: a message is not JSON");
        assert_eq!(t["message_encoding"], "json");
        assert_eq!(t["schema_encoding"], "jsonschema");
        total += t["count"].as_u64().unwrap();
    }
    assert_eq!(r["topics"]["/scene"]["schema"], "foxglove.SceneUpdate");
    assert_eq!(r["statistics_message_count"].as_u64(), Some(total));
}

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn simple_scenario_multicruise_overtakes_with_two_lane_changes_and_arrives_earlier() {
    let d = tmp();
    let (mc_out, mc) = scenario(
        "maps/simple.toml",
        "moderate",
        "multicruise",
        1,
        &d.path().join("mc"),
        &[],
    );
    let (lf_out, lf) = scenario(
        "maps/simple.toml",
        "moderate",
        "lane-following",
        1,
        &d.path().join("lf"),
        &[],
    );
    assert!(
        mc_out.status.success(),
        "{}",
        String::from_utf8_lossy(&mc_out.stderr)
    );
    assert!(
        lf_out.status.success(),
        "{}",
        String::from_utf8_lossy(&lf_out.stderr)
    );
    for s in [&mc, &lf] {
        assert_eq!(s["status"], "ok");
        assert_eq!(s["collisions"], 0);
        assert!(s["distance_m"].as_f64().unwrap() >= 1600.0);
    }
    assert_eq!(mc["lane_changes"], 2, "out and back: {mc}");
    assert_eq!(mc["aborted_lane_changes"], 0);
    assert_eq!(
        lf["lane_changes"], 0,
        "the baseline stays behind the slow lead"
    );
    let (t_mc, t_lf) = (
        mc["travel_time_s"].as_f64().unwrap(),
        lf["travel_time_s"].as_f64().unwrap(),
    );
    assert!(
        t_mc < t_lf - 10.0,
        "MultiCruise {t_mc} s vs baseline {t_lf} s"
    );
    // MultiCruise keeps close to the 112 km/h limit; the baseline only speeds up again once the
    // lead has left the road at its end.
    assert!(mc["end_speed_mps"].as_f64().unwrap() > 29.0);
    assert!(lf["end_speed_mps"].as_f64().unwrap() < mc["end_speed_mps"].as_f64().unwrap() - 3.0);
    assert_mcap_matches_summary(&d.path().join("mc"), &mc);
}

/// Issue 9 (a), (c): with the lead-aware terminal cost the lane-following Eco-Cruise slows for
/// the slow lead from far away instead of braking late, and MultiCruise's overtake is no longer
/// braked by the origin lane's lead once the ego has left that lane. Compared with the same
/// runs with those fixes (and the keep-right sizing) switched off by `--planner-params`.
#[test]
fn simple_scenario_brakes_less_with_the_issue_9_planner_fixes() {
    let d = tmp();
    let earlier = d.path().join("earlier.toml");
    std::fs::write(
        &earlier,
        "[cost]\nlead_anticipation_decel_mps2 = 0.0\n\
         [lane_selection]\nkeep_right_g = 3.0\nkeep_right_fraction = 0.0\nhysteresis_right_g = 0.5\n\
         [lane_change]\norigin_clear_fraction = 1.0\n",
    )
    .unwrap();
    let earlier = earlier.to_str().unwrap();
    let brake_kj = |protocol: &str, extra: &[&str], name: &str| {
        let (o, s) = scenario(
            "maps/simple.toml",
            "moderate",
            protocol,
            1,
            &d.path().join(name),
            extra,
        );
        assert!(o.status.success(), "{}", text(&o));
        assert_eq!(s["collisions"], 0);
        (s["brake_energy_j"].as_f64().unwrap() / 1000.0, s)
    };
    let (lf_now, lf) = brake_kj("lane-following", &[], "lf");
    let (lf_before, _) = brake_kj("lane-following", &["--planner-params", earlier], "lf0");
    let (mc_now, mc) = brake_kj("multicruise", &[], "mc");
    let (mc_before, mc0) = brake_kj("multicruise", &["--planner-params", earlier], "mc0");
    eprintln!(
        "brake energy: lane-following {lf_before:.1} → {lf_now:.1} kJ, multicruise {mc_before:.1} → {mc_now:.1} kJ"
    );
    assert!(lf_now < 0.5 * lf_before, "{lf_now} vs {lf_before} kJ");
    assert!(mc_before > 10.0, "{mc_before} kJ");
    assert!(mc_now < 1.0, "{mc_now} kJ");
    assert_eq!(mc["lane_changes"], 2, "out and back: {mc}");
    assert_eq!(mc0["lane_changes"], 2);
    assert_eq!(lf["lane_changes"], 0);
}

#[test]
fn fuel_mass_equals_the_integral_of_fuel_rate_and_summary_is_consistent() {
    let d = tmp();
    let (o, s) = scenario(
        "tests/fixtures/maps/short_mixed.toml",
        "heavy",
        "multicruise",
        2,
        d.path(),
        &[],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (fuel, integral) = (
        s["fuel_g"].as_f64().unwrap(),
        s["fuel_rate_integral_g"].as_f64().unwrap(),
    );
    assert!(fuel > 50.0);
    assert!(
        (fuel - integral).abs() / fuel < 1e-3,
        "fuel_mass {fuel} g vs ∫fuel_rate {integral} g"
    );
    let fuel_l = s["fuel_l"].as_f64().unwrap();
    assert!((fuel_l - fuel / 745.0).abs() < 1e-9);
    let km = s["distance_m"].as_f64().unwrap() / 1000.0;
    assert!((s["l_per_100km"].as_f64().unwrap() - fuel_l / km * 100.0).abs() < 1e-9);
    assert!(s["travel_time_s"].as_f64().unwrap() <= s["sim_time_s"].as_f64().unwrap());
    assert_eq!(s["collisions"], 0);
    assert!(s["min_gap_m"].as_f64().unwrap() > 0.0);
    assert_mcap_matches_summary(d.path(), &s);
}

#[test]
fn the_same_inputs_give_byte_identical_summary_and_mcap() {
    let d = tmp();
    let map = "tests/fixtures/maps/short_mixed.toml";
    let a = d.path().join("a");
    let b = d.path().join("b");
    let c = d.path().join("c");
    scenario(map, "heavy", "multicruise", 3, &a, &[]);
    scenario(map, "heavy", "multicruise", 3, &b, &[]);
    scenario(map, "heavy", "multicruise", 4, &c, &[]);
    let strip = |mut v: Value| {
        for k in ["wall_time_s", "real_time_factor"] {
            v.as_object_mut().unwrap().remove(k);
        }
        v
    };
    assert_eq!(strip(summary(&a)), strip(summary(&b)));
    let (ma, mb, mc) = (
        std::fs::read(a.join("run.mcap")).unwrap(),
        std::fs::read(b.join("run.mcap")).unwrap(),
        std::fs::read(c.join("run.mcap")).unwrap(),
    );
    assert!(ma == mb, "MCAP files differ between identical runs");
    assert!(ma != mc, "another seed should give other traffic");
}

#[test]
fn an_fmu_failing_midway_still_leaves_a_summary_and_a_finished_mcap() {
    let d = tmp();
    let map_file = common::pointmass_failing_at_5s_mapping(d.path());
    let fmu: PathBuf = fixture("pointmass");
    let out = d.path().join("run");
    let (o, s) = scenario(
        "tests/fixtures/maps/short_mixed.toml",
        "heavy",
        "multicruise",
        1,
        &out,
        &[
            "--fmu",
            fmu.to_str().unwrap(),
            "--fmu-map",
            map_file.to_str().unwrap(),
        ],
    );
    assert!(!o.status.success(), "a failing FMU must fail the run");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("fmi2DoStep") || err.contains("doStep"),
        "{err}"
    );
    assert_eq!(s["status"], "failed");
    let e = s["error"].as_str().unwrap();
    assert!(
        e.contains("5.0") || e.contains("t = 5"),
        "error names the time: {e}"
    );
    let t = s["sim_time_s"].as_f64().unwrap();
    assert!((4.9..=5.1).contains(&t), "stopped at {t} s");
    assert_mcap_matches_summary(&out, &s);
    let r = read_mcap(&out.join("run.mcap"));
    assert!(
        r["topics"]["/events"]["count"].as_u64().unwrap() >= 2,
        "start and error events"
    );
}

#[test]
fn a_red_light_run_is_counted_and_fails_the_run_which_still_drives_to_the_end() {
    let d = tmp();
    let out = d.path().join("run");
    let (o, s) = scenario(
        "tests/fixtures/maps/short_amber.toml",
        "moderate",
        "multicruise",
        1,
        &out,
        &[],
    );
    assert!(!o.status.success(), "a red light fails the run");
    assert_eq!(s["status"], "failed");
    assert_eq!(s["red_lights_run"], 1, "{s}");
    assert_eq!(s["collisions"], 0);
    let e = s["error"].as_str().unwrap();
    assert!(
        e.contains("ran the red light short amber (stop line at s = 100.0 m)"),
        "{e}"
    );
    assert!(
        s["travel_time_s"].as_f64().is_some(),
        "the run goes on to the end so that every crossing is counted"
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("1 red lights run"));
    let r = read_mcap(&out.join("run.mcap"));
    let events: Vec<&str> = r["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|e| e.as_str())
        .collect();
    let red: Vec<_> = events
        .iter()
        .filter(|e| e.starts_with("ran the red light"))
        .collect();
    // One at the crossing, one as the run's error at its end.
    assert_eq!(red.len(), 2, "{events:?}");
    assert!(
        events.iter().any(|e| e.starts_with("destination reached")),
        "{events:?}"
    );
}
