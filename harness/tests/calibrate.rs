//! The bundled fuel table is `multicruise calibrate`'s output on the bundled FMU: a change of
//! the FMU (or of the calibration) that is not followed by regenerating the table fails here.
//! Regenerate with: target/release/multicruise calibrate --out harness/data/fuel_table_vdpt.csv

use std::process::Command;

use multicruise_tests::{bundled_fmu, workspace_root};

#[test]
fn bundled_fuel_table_is_the_calibration_of_the_bundled_fmu() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fuel_table.csv");
    let o = Command::new(env!("CARGO_BIN_EXE_multicruise"))
        .args(["calibrate", "--fmu"])
        .arg(bundled_fmu())
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fresh = std::fs::read_to_string(&out).unwrap();
    let bundled =
        std::fs::read_to_string(workspace_root().join("harness/data/fuel_table_vdpt.csv")).unwrap();
    let table =
        multicruise_planner::FuelTable::from_csv_str(&fresh).expect("calibrate output loads");
    assert_eq!(table.speeds_mps().len(), 46);
    assert_eq!(table.accels_mps2().len(), 29);
    // Physically sensible: more fuel for more acceleration at cruise, fuel cut when coasting hard.
    assert!(table.rate_gps(25.0, 1.0) > table.rate_gps(25.0, 0.0));
    assert!(table.rate_gps(25.0, 0.0) > 0.3);
    assert_eq!(table.rate_gps(25.0, -2.0), 0.0);
    assert!(
        fresh == bundled,
        "harness/data/fuel_table_vdpt.csv has drifted from the bundled FMU: regenerate it with \
         `target/release/multicruise calibrate --out harness/data/fuel_table_vdpt.csv`"
    );
}
