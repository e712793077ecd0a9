//! The suite beyond one machine: `plan`, `run-one`, `merge` and `suite --shard K/N`. The same
//! plan run as three shards in three processes merges to the bytes of a local suite (timing
//! aside); merge refuses runs of other inputs and reports missing and failed runs; a worker
//! without a file of the plan gets an error naming it.

mod common;
use common::{multicruise, text};
use std::path::Path;
use std::process::Command;

use multicruise_tests::{bundled_fmu, fixture, workspace_root};
use serde_json::Value;

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

fn json(path: &Path) -> Value {
    serde_json::from_str(
        &std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    )
    .expect("valid JSON")
}

/// results.json up to its `timing` section (the only wall-clock part), as bytes.
fn without_timing(path: &Path) -> String {
    let t = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let at = t.find("\"timing\"").expect("a timing section");
    t[..at].to_owned()
}

fn assert_same_results(a: &Path, b: &Path) {
    assert_eq!(
        without_timing(&a.join("results.json")),
        without_timing(&b.join("results.json")),
        "{} and {} differ",
        a.display(),
        b.display()
    );
    for f in ["results.csv", "aggregates.csv"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
}

/// results.json without `timing` and with each failed run's `error` and `stderr_tail` left
/// out: those quote paths of the machine that ran it (the FMU's, the run folder's).
fn without_timing_and_failure_text(path: &Path) -> Value {
    let mut v = json(path);
    v.as_object_mut().unwrap().remove("timing");
    for r in v["runs"].as_array_mut().unwrap() {
        if r["status"] == "failed" {
            assert!(r["error"].as_str().is_some_and(|e| !e.is_empty()), "{r}");
            r["error"] = Value::Null;
            r["stderr_tail"] = Value::Null;
        }
    }
    v
}

/// simple + tiny, seed 1, two protocols: 4 short runs.
const SHORT: [&str; 9] = [
    "--maps",
    "maps/simple.toml",
    "tests/fixtures/maps/tiny.toml",
    "--traffic-presets",
    "maps/traffic.toml",
    "--seeds",
    "1",
    "--protocols",
    "multicruise,lane-following",
];

fn with<'a>(head: &[&'a str], tail: &[&'a str]) -> Vec<&'a str> {
    head.iter().chain(tail).copied().collect()
}

#[test]
fn three_shards_in_three_processes_merge_to_the_local_suite() {
    let d = tmp();
    let local = d.path().join("local");
    let o = multicruise(&with(
        &["suite"],
        &with(&SHORT, &["--jobs", "1", "--out", local.to_str().unwrap()]),
    ));
    assert!(o.status.success(), "{}", text(&o));

    let shard_dirs: Vec<_> = (1..=3)
        .map(|k| d.path().join(format!("shard{k}")))
        .collect();
    let children: Vec<_> = shard_dirs
        .iter()
        .enumerate()
        .map(|(i, dir)| {
            let shard = format!("{}/3", i + 1);
            Command::new(env!("CARGO_BIN_EXE_multicruise"))
                .args(with(
                    &["suite"],
                    &with(
                        &SHORT,
                        &[
                            "--jobs",
                            "1",
                            "--shard",
                            &shard,
                            "--out",
                            dir.to_str().unwrap(),
                        ],
                    ),
                ))
                .current_dir(workspace_root())
                .env("MULTICRUISE_FMU", bundled_fmu())
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .expect("start a shard")
        })
        .collect();
    let mut ids: Vec<String> = Vec::new();
    for (k, child) in children.into_iter().enumerate() {
        let o = child.wait_with_output().unwrap();
        assert!(o.status.success(), "shard {}: {}", k + 1, text(&o));
        let r = json(&shard_dirs[k].join("results.json"));
        assert_eq!(r["inputs"]["shard"], format!("{}/3", k + 1));
        assert_eq!(r["complete"], true);
        let runs = r["runs"].as_array().unwrap();
        // Round-robin over 4 runs: 2, 1, 1.
        assert_eq!(runs.len(), if k == 0 { 2 } else { 1 }, "shard {}", k + 1);
        ids.extend(runs.iter().map(|x| x["id"].as_str().unwrap().to_owned()));
    }
    ids.sort();
    let local_ids: Vec<String> = json(&local.join("results.json"))["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["id"].as_str().unwrap().to_owned())
        .collect();
    assert_eq!(ids, local_ids, "the shards together ran every run once");
    // Without --shard results.json has no `shard` field: unchanged for a local suite.
    assert!(
        json(&local.join("results.json"))["inputs"]
            .get("shard")
            .is_none()
    );

    let merged = d.path().join("merged");
    let dirs: Vec<&str> = shard_dirs.iter().map(|p| p.to_str().unwrap()).collect();
    let o = multicruise(&with(
        &["merge"],
        &with(&dirs, &["--out", merged.to_str().unwrap()]),
    ));
    assert!(o.status.success(), "{}", text(&o));
    assert_same_results(&local, &merged);
    for id in &local_ids {
        assert!(
            merged.join("runs").join(id).join("run.mcap").is_file(),
            "{id}"
        );
    }

    // Two of the three shards: the third shard's run is reported missing, exit 1.
    let partial = d.path().join("partial");
    let o = multicruise(&[
        "merge",
        dirs[0],
        dirs[1],
        "--out",
        partial.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let all = text(&o);
    let third = json(&shard_dirs[2].join("results.json"))["runs"][0]["id"]
        .as_str()
        .unwrap()
        .to_owned();
    assert!(
        all.contains("1 of 4 planned runs are missing") && all.contains(&third),
        "{all}"
    );
    assert_eq!(json(&partial.join("results.json"))["complete"], false);
}

#[test]
fn plan_and_run_one_on_workers_merge_refusing_other_inputs_and_reporting_failures() {
    let d = tmp();
    let mapping = common::pointmass_failing_at_5s_mapping(d.path());
    let fmu = fixture("pointmass");
    let fmu_args = [
        "--fmu",
        fmu.to_str().unwrap(),
        "--fmu-map",
        mapping.to_str().unwrap(),
    ];
    let plan = d.path().join("plan");
    let o = multicruise(&with(
        &["plan"],
        &with(&with(&SHORT, &fmu_args), &["--out", plan.to_str().unwrap()]),
    ));
    assert!(o.status.success(), "{}", text(&o));
    let p = json(&plan.join("plan.json"));
    assert_eq!(p["format"], "multicruise-suite-plan");
    assert!(!plan.join("results.json").exists(), "plan runs nothing");
    // Every file the runs need is in the plan folder under its digest.
    for f in p["files"].as_array().unwrap() {
        let stored = plan.join(f["stored"].as_str().unwrap());
        assert!(stored.is_file(), "{f}");
        assert!(
            stored
                .to_str()
                .unwrap()
                .contains(f["digest"].as_str().unwrap())
        );
    }
    let roles: Vec<&str> = p["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["role"].as_str().unwrap())
        .collect();
    assert_eq!(roles, ["map", "map", "traffic_presets", "fmu", "fmu_map"]);

    // Two workers, two runs each; the simple runs fail (the FMU fails at 5 s), tiny ones end
    // before that.
    let o = multicruise(&["run-one", plan.to_str().unwrap(), "--list"]);
    let ids: Vec<String> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(str::to_owned)
        .collect();
    assert_eq!(ids.len(), 4);
    let workers = [d.path().join("w1"), d.path().join("w2")];
    for (i, id) in ids.iter().enumerate() {
        let w = &workers[i % 2];
        let o = multicruise(&[
            "run-one",
            plan.to_str().unwrap(),
            id,
            "--out-root",
            w.to_str().unwrap(),
        ]);
        assert_eq!(
            o.status.success(),
            id.starts_with("tiny_"),
            "{id}: {}",
            text(&o)
        );
        let rec = json(&w.join("runs").join(id).join("record.json"));
        assert_eq!(rec["record"]["id"], id.as_str());
        assert_eq!(rec["record"]["fingerprint"], p["runs"][i]["fingerprint"]);
    }

    // The same plan as a local suite.
    let local = d.path().join("local");
    let o = multicruise(&with(
        &["suite"],
        &with(
            &with(&SHORT, &fmu_args),
            &["--out", local.to_str().unwrap()],
        ),
    ));
    assert!(!o.status.success(), "2 runs fail");

    let merged = d.path().join("merged");
    let args = |extra: &[&str]| -> Vec<String> {
        let mut a: Vec<String> = ["merge", plan.to_str().unwrap()]
            .iter()
            .map(|s| s.to_string())
            .collect();
        a.extend(extra.iter().map(|s| s.to_string()));
        a.extend(["--out".into(), merged.to_str().unwrap().into()]);
        a
    };
    let run = |a: Vec<String>| multicruise(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let w: Vec<&str> = workers.iter().map(|p| p.to_str().unwrap()).collect();
    let o = run(args(&w));
    assert!(!o.status.success(), "failed runs make merge exit 1");
    assert!(text(&o).contains("2 of 4 runs failed"), "{}", text(&o));
    assert_eq!(
        without_timing_and_failure_text(&local.join("results.json")),
        without_timing_and_failure_text(&merged.join("results.json"))
    );
    assert_eq!(
        std::fs::read(local.join("aggregates.csv")).unwrap(),
        std::fs::read(merged.join("aggregates.csv")).unwrap()
    );

    // A record of other inputs is refused: the run is then missing.
    let tampered = workers[0].join("runs").join(&ids[0]).join("record.json");
    let t = std::fs::read_to_string(&tampered).unwrap();
    let fp = json(&tampered)["record"]["fingerprint"]
        .as_str()
        .unwrap()
        .to_owned();
    std::fs::write(&tampered, t.replace(&fp, "00000000deadbeef")).unwrap();
    let o = run(args(&w));
    let all = text(&o);
    assert!(!o.status.success());
    assert!(
        all.contains(&format!("REFUSED {}", ids[0])) && all.contains("00000000deadbeef"),
        "{all}"
    );
    assert!(all.contains("1 of 4 planned runs are missing"), "{all}");

    // A folder of another plan is not merged at all.
    let other = d.path().join("other");
    let o = multicruise(&with(
        &["plan"],
        &with(
            &[
                "--maps",
                "maps/simple.toml",
                "--traffic-presets",
                "maps/traffic.toml",
                "--seeds",
                "2",
            ],
            &["--out", other.to_str().unwrap()],
        ),
    ));
    assert!(o.status.success(), "{}", text(&o));
    let o = run(args(&[other.to_str().unwrap()]));
    assert!(!o.status.success());
    assert!(text(&o).contains("holds another plan"), "{}", text(&o));
}

#[test]
fn a_worker_without_a_file_of_the_plan_or_with_a_wrong_id_gets_a_clear_error() {
    let d = tmp();
    let map = d.path().join("tiny.toml");
    std::fs::copy(workspace_root().join("tests/fixtures/maps/tiny.toml"), &map).unwrap();
    let plan = d.path().join("plan");
    let o = multicruise(&[
        "plan",
        "--maps",
        map.to_str().unwrap(),
        "--traffic-presets",
        "maps/traffic.toml",
        "--seeds",
        "1",
        "--out",
        plan.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let o = multicruise(&["run-one", plan.to_str().unwrap(), "--check"]);
    assert!(o.status.success(), "{}", text(&o));

    let o = multicruise(&["run-one", plan.to_str().unwrap(), "no_such_run"]);
    assert!(!o.status.success());
    assert!(
        text(&o).contains("run `no_such_run` is not in")
            && text(&o).contains("tiny_moderate_lane-following_s1"),
        "{}",
        text(&o)
    );

    // The map's stored copy and the original are gone: a worker cannot run the plan.
    let p = json(&plan.join("plan.json"));
    std::fs::remove_file(plan.join(p["files"][0]["stored"].as_str().unwrap())).unwrap();
    std::fs::write(&map, "changed").unwrap();
    for args in [
        vec!["run-one", plan.to_str().unwrap(), "--check"],
        vec![
            "run-one",
            plan.to_str().unwrap(),
            "tiny_moderate_multicruise_s1",
        ],
    ] {
        let o = multicruise(&args);
        assert!(!o.status.success());
        let all = text(&o);
        assert!(
            all.contains("this machine lacks the map file") && all.contains(map.to_str().unwrap()),
            "{all}"
        );
        assert!(all.contains("not "), "names the digest found: {all}");
    }
    assert!(
        !plan
            .join("runs/tiny_moderate_multicruise_s1/record.json")
            .exists()
    );
}
