//! `multicruise suite`: all combinations over a small map folder, results files after every
//! run, reuse of finished runs, a failing run isolated from the others; results.json round
//! trip and the aggregates on a hand-made set.

mod common;
use common::{multicruise, text};
use std::path::{Path, PathBuf};

use multicruise::suite::aggregate::aggregate;
use multicruise::suite::results::{Results, RunKey, RunMetrics, RunRecord};
use multicruise_tests::{fixture, workspace_root};
use serde_json::Value;

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

/// A maps folder with copies of `files` (relative to the workspace root) and maps/traffic.toml.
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

fn json(path: &Path) -> Value {
    serde_json::from_str(
        &std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    )
    .expect("valid JSON")
}

#[test]
fn a_suite_runs_every_combination_writes_its_files_and_a_rerun_skips_finished_runs() {
    let d = tmp();
    let maps = maps_folder(
        d.path(),
        &["maps/simple.toml", "tests/fixtures/maps/short_mixed.toml"],
    );
    let out = d.path().join("suite");
    let args = [
        "suite",
        "--protocols",
        "multicruise,lane-following",
        "--maps",
        maps.to_str().unwrap(),
        "--seeds",
        "2",
        "--traffic",
        "moderate,heavy",
        "--jobs",
        "2",
        "--only",
        "simple_*",
        "short_mixed_heavy_*_s1",
        "--out",
        out.to_str().unwrap(),
    ];
    let o = multicruise(&args);
    assert!(o.status.success(), "{}", text(&o));
    let r = json(&out.join("results.json"));
    assert_eq!(r["format"], "multicruise-suite-results");
    assert_eq!(r["complete"], true);
    let runs = r["runs"].as_array().unwrap();
    let ids: Vec<&str> = runs.iter().map(|x| x["id"].as_str().unwrap()).collect();
    // simple (no background traffic): first traffic level only, × 2 protocols × 2 seeds;
    // short_mixed heavy seed 1 × 2 protocols; sorted by (map, traffic, protocol, seed).
    assert_eq!(
        ids,
        [
            "short_mixed_heavy_lane-following_s1",
            "short_mixed_heavy_multicruise_s1",
            "simple_moderate_lane-following_s1",
            "simple_moderate_lane-following_s2",
            "simple_moderate_multicruise_s1",
            "simple_moderate_multicruise_s2",
        ]
    );
    for run in runs {
        assert_eq!(run["status"], "ok", "{run}");
        let summary = json(&out.join(run["dir"].as_str().unwrap()).join("summary.json"));
        assert_eq!(run["metrics"]["fuel_g"], summary["fuel_g"]);
        assert_eq!(run["metrics"]["travel_time_s"], summary["travel_time_s"]);
    }
    assert_eq!(r["runs_planned"], 6);
    assert_eq!(r["failed_runs"], 0);
    let aggs = r["aggregates"].as_array().unwrap();
    let keys: Vec<(&str, &str)> = aggs
        .iter()
        .map(|a| (a["map"].as_str().unwrap(), a["traffic"].as_str().unwrap()))
        .collect();
    assert_eq!(keys, [("short_mixed", "heavy"), ("simple", "moderate")]);
    assert_eq!(aggs[1]["paired_seeds"], serde_json::json!([1, 2]));
    let t = &r["timing"];
    assert_eq!(t["runs_executed"], 6);
    assert_eq!(t["jobs"], 2);
    assert!(t["parallel_efficiency"].as_f64().unwrap() > 0.0);

    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 7, "{csv}");
    assert!(csv.starts_with("map,traffic,protocol,seed,status,fuel_g,"));
    let agg_csv = std::fs::read_to_string(out.join("aggregates.csv")).unwrap();
    assert_eq!(agg_csv.lines().count(), 3, "{agg_csv}");

    // The rerun reuses every run: summaries untouched, output says skipped, same results.
    let mtimes: Vec<_> = ids
        .iter()
        .map(|id| {
            std::fs::metadata(out.join("runs").join(id).join("summary.json"))
                .unwrap()
                .modified()
                .unwrap()
        })
        .collect();
    let o2 = multicruise(&args);
    assert!(o2.status.success(), "{}", text(&o2));
    let stdout = String::from_utf8_lossy(&o2.stdout);
    assert_eq!(
        stdout.matches("skipped").count(),
        6 + 1,
        "6 run lines and the summary line: {stdout}"
    );
    for (id, m) in ids.iter().zip(&mtimes) {
        let now = std::fs::metadata(out.join("runs").join(id).join("summary.json"))
            .unwrap()
            .modified()
            .unwrap();
        assert_eq!(&now, m, "{id} was rerun");
    }
    let mut r2 = json(&out.join("results.json"));
    assert_eq!(r2["timing"]["runs_skipped"], 6);
    let mut r1 = r;
    r1.as_object_mut().unwrap().remove("timing");
    r2.as_object_mut().unwrap().remove("timing");
    assert_eq!(r1, r2, "results other than timing must not depend on reuse");

    // Changed inputs (another planner parameter file) rerun the affected runs.
    let params = d.path().join("params.toml");
    std::fs::write(&params, "[lane_selection]\nhysteresis_g = 0.5\n").unwrap();
    let args3 = [
        "suite",
        "--protocols",
        "multicruise,lane-following",
        "--maps",
        maps.to_str().unwrap(),
        "--seeds",
        "2",
        "--only",
        "simple_moderate_multicruise_s1",
        "--planner-params",
        params.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let o3 = multicruise(&args3);
    assert!(o3.status.success(), "{}", text(&o3));
    let r3 = json(&out.join("results.json"));
    assert_eq!(r3["timing"]["runs_executed"], 1, "{}", text(&o3));
}

#[test]
fn a_failing_run_is_recorded_and_the_others_still_finish() {
    let d = tmp();
    let mapping = common::pointmass_failing_at_5s_mapping(d.path());
    let fmu = fixture("pointmass");
    let out = d.path().join("suite");
    // tiny.toml ends after ≈3.3 s, before the FMU's scripted failure at 5 s; simple.toml does not.
    let o = multicruise(&[
        "suite",
        "--protocols",
        "multicruise,lane-following",
        "--maps",
        "tests/fixtures/maps/tiny.toml",
        "maps/simple.toml",
        "--traffic-presets",
        "maps/traffic.toml",
        "--seeds",
        "1",
        "--fmu",
        fmu.to_str().unwrap(),
        "--fmu-map",
        mapping.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        !o.status.success(),
        "a suite with a failed run exits non-zero"
    );
    let all = text(&o);
    assert!(all.contains("2 of 4 runs failed"), "{all}");
    let r = json(&out.join("results.json"));
    assert_eq!(r["complete"], true);
    assert_eq!(r["failed_runs"], 2);
    for run in r["runs"].as_array().unwrap() {
        let id = run["id"].as_str().unwrap();
        if id.starts_with("simple_") {
            assert_eq!(run["status"], "failed", "{run}");
            assert_eq!(run["exit_status"], "exit code 1");
            let e = run["error"].as_str().unwrap();
            assert!(e.contains("fail_time") || e.contains("fmi2DoStep"), "{e}");
            assert!(!run["stderr_tail"].as_array().unwrap().is_empty());
            assert!(out.join("runs").join(id).join("run.log").is_file());
        } else {
            assert_eq!(run["status"], "ok", "{run}");
            assert!(run["metrics"]["travel_time_s"].as_f64().unwrap() < 5.0);
        }
    }
    let simple = r["aggregates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["map"] == "simple")
        .unwrap()
        .clone();
    assert_eq!(simple["failed_runs"], 2);
    assert_eq!(simple["paired_seeds"], serde_json::json!([]));
    assert_eq!(simple["rel_fuel_pct"]["mean"], Value::Null);
    // A rerun retries the failed runs only.
    let o2 = multicruise(&[
        "suite",
        "--protocols",
        "multicruise,lane-following",
        "--maps",
        "tests/fixtures/maps/tiny.toml",
        "maps/simple.toml",
        "--traffic-presets",
        "maps/traffic.toml",
        "--seeds",
        "1",
        "--fmu",
        fmu.to_str().unwrap(),
        "--fmu-map",
        mapping.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o2.status.success());
    let r2 = json(&out.join("results.json"));
    assert_eq!(r2["timing"]["runs_executed"], 2);
    assert_eq!(r2["timing"]["runs_skipped"], 2);
}

#[test]
fn bad_suite_arguments_name_the_problem() {
    let d = tmp();
    let empty = d.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = multicruise(&[
        "suite",
        "--protocols",
        "multicruise,lane-following",
        "--maps",
        empty.to_str().unwrap(),
        "--traffic-presets",
        "maps/traffic.toml",
        "--out",
        d.path().join("o").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(text(&o).contains("no map files"), "{}", text(&o));
    let o = multicruise(&[
        "suite",
        "--protocols",
        "multicruise,lane-following",
        "--maps",
        "maps",
        "--only",
        "nothing_*",
        "--out",
        d.path().join("o").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(text(&o).contains("no run matches"), "{}", text(&o));
}

fn record(
    map: &str,
    protocol: &str,
    seed: u64,
    fuel: f64,
    fuel_ke: f64,
    time: f64,
    ok: bool,
) -> RunRecord {
    let key = RunKey {
        map: map.into(),
        traffic: "heavy".into(),
        lead_amplitude_mps: None,
        protocol: protocol.into(),
        seed,
    };
    RunRecord {
        id: key.id(),
        dir: PathBuf::from("runs").join(key.id()),
        key,
        map_name: map.into(),
        background_traffic: true,
        status: if ok { "ok" } else { "failed" }.into(),
        error: (!ok).then(|| "boom".into()),
        exit_status: (!ok).then(|| "signal 11 (SIGSEGV)".into()),
        stderr_tail: Vec::new(),
        fingerprint: "0123456789abcdef".into(),
        metrics: Some(RunMetrics {
            fuel_g: fuel,
            fuel_g_ke_corrected: fuel_ke,
            fuel_l: fuel / 745.0,
            l_per_100km: 5.0,
            distance_m: 1000.0,
            travel_time_s: Some(time),
            start_speed_mps: 30.0,
            end_speed_mps: 30.0,
            lane_changes: if protocol == "multicruise" {
                seed as u32
            } else {
                0
            },
            mandatory_lane_changes: 0,
            aborted_lane_changes: 1,
            collisions: 0,
            red_lights_run: 0,
            min_gap_m: Some(10.0 + seed as f64),
            min_ttc_s: Some(3.0 * seed as f64),
            fallback_ticks: seed,
            planner_ticks: 100,
            sim_time_s: time,
            brake_energy_j: None,
            ke_price_g_per_kj: None,
            ke_price_source: None,
            highway_fuel_g: Some(fuel - 40.0),
            highway_time_s: Some(time * 0.5),
            by_segment_kind: None,
        }),
    }
}

#[test]
fn aggregates_pair_seeds_and_compute_mean_and_spread() {
    let runs = vec![
        record("m", "multicruise", 1, 90.0, 95.0, 100.0, true),
        record("m", "lane-following", 1, 100.0, 100.0, 110.0, true),
        record("m", "multicruise", 2, 105.0, 99.0, 104.0, true),
        record("m", "lane-following", 2, 100.0, 100.0, 100.0, true),
        // Seed 3: the baseline failed, so the seed is not paired.
        record("m", "multicruise", 3, 50.0, 50.0, 50.0, true),
        record("m", "lane-following", 3, 1.0, 1.0, 1.0, false),
    ];
    let a = aggregate(&runs);
    assert_eq!(a.len(), 1);
    let a = &a[0];
    assert_eq!(a.paired_seeds, [1, 2]);
    assert_eq!(a.rel_fuel_pct.per_seed, [-10.0, 5.0]);
    assert!((a.rel_fuel_pct.mean.unwrap() - -2.5).abs() < 1e-12);
    // Sample sd of {−10, 5}: |−10 − 5| / √2.
    assert!((a.rel_fuel_pct.sd.unwrap() - 15.0 / 2f64.sqrt()).abs() < 1e-12);
    assert_eq!(
        (a.rel_fuel_pct.min, a.rel_fuel_pct.max),
        (Some(-10.0), Some(5.0))
    );
    assert_eq!(a.rel_fuel_ke_pct.per_seed, [-5.0, -1.0]);
    assert_eq!(a.travel_time_diff_s.per_seed, [-10.0, 4.0]);
    assert!((a.travel_time_diff_s.mean.unwrap() - -3.0).abs() < 1e-12);
    // Means over ok runs: multicruise seeds 1–3, lane-following seeds 1–2.
    assert_eq!(a.multicruise.ok_runs, 3);
    assert_eq!(a.lane_following.ok_runs, 2);
    assert_eq!(a.lane_following.failed_runs, 1);
    assert_eq!(a.failed_runs, 1);
    assert!((a.multicruise.lane_changes_mean.unwrap() - 2.0).abs() < 1e-12);
    assert_eq!(a.lane_following.lane_changes_mean, Some(0.0));
    assert_eq!(a.multicruise.aborted_lane_changes_mean, Some(1.0));
    assert_eq!(a.min_gap_m, Some(11.0));
    assert_eq!(a.min_ttc_s, Some(3.0));
    // Fallback ticks: multicruise 1 + 2 + 3, lane-following 1 + 2 (the failed run is left out).
    assert_eq!(a.fallback_ticks_sum, 9);
    assert_eq!(a.collisions_sum, 0);
    // Against the baseline: highway-only fuel (fuel − 40 g here) and the fuel–time trade.
    let v = &a.versus[0];
    assert_eq!(v.baseline, "lane-following");
    let hw = &v.rel_fuel_highway_pct.per_seed;
    assert!(
        (hw[0] - (50.0 - 60.0) / 60.0 * 100.0).abs() < 1e-12,
        "{hw:?}"
    );
    assert!(
        (hw[1] - (65.0 - 60.0) / 60.0 * 100.0).abs() < 1e-12,
        "{hw:?}"
    );
    assert_eq!(v.highway_time_diff_s.per_seed, [-5.0, 2.0]);
    // Mean Δfuel −2.5 g, mean Δt −3 s: fuel and time saved together, a negative trade.
    let trade = v.fuel_per_time_saved_g_per_s.unwrap();
    assert!((trade - -2.5 / 3.0).abs() < 1e-12, "{trade}");
    let trade_ke = v.fuel_ke_per_time_saved_g_per_s.unwrap();
    assert!((trade_ke - -1.0).abs() < 1e-12, "{trade_ke}");
    assert_eq!(
        a.multicruise.highway_fuel_g_mean,
        Some((50.0 + 65.0 + 10.0) / 3.0)
    );
}

#[test]
fn no_fuel_time_trade_without_a_time_difference() {
    let runs = vec![
        record("m", "multicruise", 1, 90.0, 95.0, 100.0, true),
        record("m", "lane-following", 1, 100.0, 100.0, 100.5, true),
    ];
    let a = aggregate(&runs);
    assert_eq!(a[0].versus[0].travel_time_diff_s.per_seed, [-0.5]);
    assert_eq!(a[0].versus[0].fuel_per_time_saved_g_per_s, None);
    let json = serde_json::to_value(&a[0]).unwrap();
    assert!(json["versus"][0]["fuel_per_time_saved_g_per_s"].is_null());
}

#[test]
fn results_json_round_trips() {
    let runs = vec![
        record("m", "lane-following", 1, 100.0, 100.0, 110.0, true),
        record("m", "multicruise", 1, 90.0, 95.0, 100.0, false),
    ];
    let text = format!(
        r#"{{"format":"multicruise-suite-results","format_version":1,"harness_version":"0.0.0",
        "inputs":{{"harness_version":"0.0.0","maps":[{{"path":"m.toml","digest":"00"}}],
        "traffic_presets":{{"path":"t.toml","digest":"01"}},
        "fmu":{{"file":{{"path":"f.fmu","digest":"02"}},"guid":"{{g}}","model_name":"vdpt","mapping":null,"backend":"native"}},
        "fuel_table":null,"planner_params":null,"seeds":1,"traffic_levels":["heavy"],
        "protocols":["multicruise","lane-following"],"only":[]}},
        "runs_planned":2,"complete":true,"runs":{},"failed_runs":1,"aggregates":{},
        "timing":{{"jobs":2,"suite_wall_time_s":1.0,"sum_run_wall_time_s":1.5,"parallel_efficiency":0.75,
        "runs_executed":2,"runs_skipped":0,"runs":[]}}}}"#,
        serde_json::to_string(&runs).unwrap(),
        serde_json::to_string(&aggregate(&runs)).unwrap()
    );
    let d = tmp();
    let path = d.path().join("results.json");
    std::fs::write(&path, text).unwrap();
    let r = Results::read(&path).expect("hand-written results.json parses");
    assert_eq!(r.runs, runs);
    r.write_all(d.path()).unwrap();
    let back = Results::read(&path).unwrap();
    assert_eq!(back, r);
    // Wrong format version: refused with the file named.
    let bad = std::fs::read_to_string(&path)
        .unwrap()
        .replace("\"format_version\": 1", "\"format_version\": 99");
    std::fs::write(&path, bad).unwrap();
    let e = Results::read(&path).unwrap_err().to_string();
    assert!(
        e.contains("results.json") && e.contains("version 99"),
        "{e}"
    );
}

#[test]
fn a_run_past_the_time_limit_is_killed_and_recorded_as_failed() {
    let d = tmp();
    // short_mixed with traffic takes about 2 s of wall time; tiny.toml about 0.05 s.
    let maps = maps_folder(
        d.path(),
        &[
            // A paper map takes seconds even with the fast planner: surely past 0.5 s.
            "maps/map_a.toml",
            "tests/fixtures/maps/tiny.toml",
        ],
    );
    let out = d.path().join("suite");
    let started = std::time::Instant::now();
    let o = multicruise(&[
        "suite",
        "--maps",
        maps.to_str().unwrap(),
        "--traffic-presets",
        "maps/traffic.toml",
        "--traffic",
        "heavy",
        "--protocols",
        "lane-following",
        "--seeds",
        "1",
        "--run-timeout-s",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success(), "{}", text(&o));
    let r = json(&out.join("results.json"));
    let runs = r["runs"].as_array().unwrap();
    let slow = runs
        .iter()
        .find(|x| x["map"] == "map_a")
        .expect("map_a run");
    assert_eq!(slow["status"], "failed", "{slow}");
    let e = slow["error"].as_str().unwrap();
    // The run's own supervisor stops it at the limit and writes its summary and MCAP.
    assert!(
        e.contains("hung: no result within the time limit of 0.5 s (--timeout-s); killed"),
        "{e}"
    );
    assert_eq!(slow["exit_status"], "exit code 1", "{slow}");
    let quick = runs.iter().find(|x| x["map"] == "tiny").expect("tiny run");
    assert_eq!(quick["status"], "ok", "{quick}");
    // Killed, not waited for: the whole suite ends well before the run would have.
    assert!(started.elapsed().as_secs_f64() < 60.0);
}
