//! OEM-style swap-in: the suite and the report with a second FMU that is not the bundled one —
//! the SUV built from the same source with its own resources, a pedal-input interface (the
//! harness's pedal driver closes the loop), its own mapping and its own calibrated fuel table.

use std::process::Command;

use multicruise_tests::workspace_root;
use serde_json::Value;

#[test]
fn suite_and_report_run_with_the_pedal_input_suv_fmu_and_the_report_names_it() {
    let root = workspace_root();
    let suv = root.join("target/fmu/vdpt_suv.fmu");
    assert!(
        suv.is_file(),
        "{} is missing: run scripts/package-fmu",
        suv.display()
    );
    let dir = tempfile::tempdir().unwrap();
    let maps = dir.path().join("maps");
    std::fs::create_dir(&maps).unwrap();
    std::fs::copy(root.join("maps/simple.toml"), maps.join("simple.toml")).unwrap();
    std::fs::copy(root.join("maps/traffic.toml"), maps.join("traffic.toml")).unwrap();
    let out = dir.path().join("suite");
    let o = Command::new(env!("CARGO_BIN_EXE_multicruise"))
        .current_dir(&root)
        .args(["suite", "--seeds", "1", "--jobs", "2", "--maps"])
        .arg(&maps)
        .arg("--fmu")
        .arg(&suv)
        .args([
            "--fmu-map",
            "fmus/vdpt/vehicles/suv/suv.map.toml",
            "--fuel-table",
            "harness/data/fuel_table_suv.csv",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(results["inputs"]["fmu"]["model_name"], "vdpt_suv");
    let guid = results["inputs"]["fmu"]["guid"]
        .as_str()
        .unwrap()
        .to_owned();
    for run in results["runs"].as_array().unwrap() {
        assert_eq!(run["status"], "ok", "{}", run["error"]);
        assert_eq!(run["metrics"]["collisions"], 0);
    }
    // The heavier SUV burns more than the bundled sedan on the same scenario.
    let mc = results["runs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["protocol"] == "multicruise")
        .unwrap();
    assert!(
        mc["metrics"]["fuel_g"].as_f64().unwrap() > 65.0,
        "{}",
        mc["metrics"]
    );

    let o = Command::new(env!("CARGO_BIN_EXE_multicruise"))
        .arg("report")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("vdpt_suv"), "the report names the FMU used");
    assert!(html.contains(&guid), "the report gives the FMU's GUID");
    assert!(
        html.contains("fuel_table_suv.csv"),
        "the report names the fuel table used"
    );
}
