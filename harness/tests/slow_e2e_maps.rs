//! SLOW end-to-end (about 4 min on 2 cores): every map of maps/ × traffic level × protocol with
//! the bundled FMU, seed 1, through `multicruise suite`. Each run must reach its destination
//! without a collision, and its summary must be internally consistent. Seeds 2 and 3 are covered
//! by the full default suite (`scripts/main`), whose figures are in the README.

use std::process::Command;

use multicruise_tests::{bundled_fmu, workspace_root};
use serde_json::Value;

#[test]
fn slow_e2e_every_map_traffic_and_protocol_reaches_the_destination_without_collision() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("suite");
    let o = Command::new(env!("CARGO_BIN_EXE_multicruise"))
        .current_dir(workspace_root())
        .env("MULTICRUISE_FMU", bundled_fmu())
        .args([
            "suite", "--maps", "maps", "--seeds", "1", "--jobs", "2", "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "suite failed:\n{log}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let runs = results["runs"].as_array().unwrap();
    // simple × the default protocols + 6 maps × 2 traffic levels × the default protocols.
    let n = multicruise_planner::Protocol::DEFAULT_SUITE.len();
    assert_eq!(runs.len(), n + 6 * 2 * n, "{log}");
    for run in runs {
        let id = run["id"].as_str().unwrap();
        assert_eq!(run["status"], "ok", "{id}: {}", run["error"]);
        let s: Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(run["dir"].as_str().unwrap()).join("summary.json"))
                .unwrap(),
        )
        .unwrap();
        assert_eq!(s["collisions"], 0, "{id}");
        assert!(s["travel_time_s"].is_number(), "{id} did not arrive");
        assert!(s["distance_m"].as_f64().unwrap() >= s["route_length_m"].as_f64().unwrap() - 1e-6);
        let (fuel, integral) = (
            s["fuel_g"].as_f64().unwrap(),
            s["fuel_rate_integral_g"].as_f64().unwrap(),
        );
        assert!(
            (fuel - integral).abs() <= 1e-3 * fuel,
            "{id}: fuel_mass {fuel} g vs ∫ {integral} g"
        );
        assert_eq!(s["fmu"]["model_name"], "vdpt", "{id}: the bundled FMU");
    }
    let aggregates = results["aggregates"].as_array().unwrap();
    assert_eq!(aggregates.len(), 1 + 6 * 2);
}
