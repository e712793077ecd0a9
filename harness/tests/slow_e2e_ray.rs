//! Ray as the distributed engine (python/multicruise_ray): a two-node Ray cluster in this
//! machine (ray.cluster_utils.Cluster, 1 CPU per node) runs the simple map and a short map
//! while one Ray worker process is killed mid-run; the merged results.json is byte-identical
//! (timing aside) to a local `multicruise suite` of the same plan. The same cluster then
//! reports a node without the binary and runs a plan with `--ship`
//! (python/tests/ray_two_nodes.py does the Ray part; Ray comes from requirements-ray.txt).

mod common;
use common::{multicruise, text};
use std::path::Path;
use std::process::Command;

use multicruise_tests::{bundled_fmu, workspace_root};

fn without_timing(path: &Path) -> String {
    let t = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    t[..t.find("\"timing\"").expect("a timing section")].to_owned()
}

fn suite_args<'a>(only: &[&'a str], cmd: &'a str, out: &'a str) -> Vec<&'a str> {
    let mut a = vec![
        cmd,
        "--maps",
        "maps/simple.toml",
        "tests/fixtures/maps/short_mixed.toml",
        "--traffic-presets",
        "maps/traffic.toml",
        "--seeds",
        "1",
        "--protocols",
        "multicruise,lane-following",
        "--only",
    ];
    a.extend(only);
    a.extend(["--out", out]);
    a
}

#[test]
fn slow_e2e_a_two_node_ray_cluster_survives_a_killed_worker_and_merges_to_the_local_suite() {
    let d = tempfile::tempdir().unwrap();
    let p = |n: &str| d.path().join(n).to_str().unwrap().to_owned();
    let (local, plan, local_simple, plan_simple) =
        (p("local"), p("plan"), p("local_simple"), p("plan_simple"));
    let only = ["simple_*", "short_mixed_heavy_*"];
    for (cmd, out, only) in [
        ("suite", &local, &only[..]),
        ("plan", &plan, &only[..]),
        ("suite", &local_simple, &only[..1]),
        ("plan", &plan_simple, &only[..1]),
    ] {
        let o = multicruise(&suite_args(only, cmd, out));
        assert!(o.status.success(), "{cmd} {out}: {}", text(&o));
    }

    let root = workspace_root();
    let o = Command::new(root.join(".venv/bin/python"))
        .arg(root.join("python/tests/ray_two_nodes.py"))
        .args([&plan, &plan_simple])
        .arg(env!("CARGO_BIN_EXE_multicruise"))
        .arg("short_mixed")
        .current_dir(&root)
        .env("PYTHONPATH", root.join("python"))
        .env("MULTICRUISE_FMU", bundled_fmu())
        .env("RAY_USAGE_STATS_ENABLED", "0")
        .output()
        .expect("run .venv/bin/python (scripts/setup makes the venv with Ray)");
    let all = text(&o);
    assert!(o.status.success(), "{all}");
    let report: serde_json::Value = serde_json::from_str(
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .last()
            .expect("a report line"),
    )
    .unwrap_or_else(|e| panic!("{e}: {all}"));
    assert!(
        report["killed_run"]
            .as_str()
            .is_some_and(|r| r.starts_with("short_mixed")),
        "{report}"
    );
    assert!(report["killed_worker_pid"].as_u64().is_some(), "{report}");
    assert_eq!(report["nodes"], 2, "{report}");

    for (a, b) in [(&local, &plan), (&local_simple, &plan_simple)] {
        let (a, b) = (Path::new(a), Path::new(b));
        assert_eq!(
            without_timing(&a.join("results.json")),
            without_timing(&b.join("results.json")),
            "{} vs {}",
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
    let r: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(Path::new(&plan).join("results.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(r["complete"], true);
    assert_eq!(r["runs"].as_array().unwrap().len(), 4);
}
