//! Helpers shared by the binary's integration tests (each test file uses a subset).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use multicruise_tests::{bundled_fmu, workspace_root};

/// Runs the `multicruise` binary in the workspace root with the bundled FMU.
pub fn multicruise(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_multicruise"))
        .args(args)
        .current_dir(workspace_root())
        .env("MULTICRUISE_FMU", bundled_fmu())
        .output()
        .expect("run multicruise")
}

/// Standard output and error of a finished command, for assertion messages.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Writes, into `dir`, a mapping for the `pointmass` fixture FMU whose `doStep` fails from
/// t = 5 s on (its `fail_time` parameter); returns its path.
pub fn pointmass_failing_at_5s_mapping(dir: &Path) -> PathBuf {
    let path = dir.join("failing.map.toml");
    std::fs::write(
        &path,
        r#"interface = "acceleration"
[signals]
accel_demand = { variable = "accel_demand", unit = "m/s2" }
road_grade = { variable = "road_grade", unit = "rad" }
vehicle_speed = { variable = "vehicle_speed", unit = "m/s" }
vehicle_accel = { variable = "vehicle_accel", unit = "m/s2" }
distance = { variable = "distance", unit = "m" }
fuel_rate = { variable = "fuel_rate", unit = "g/s" }
fuel_mass = { variable = "fuel_mass", unit = "g" }
initial_speed = { variable = "initial_speed", unit = "m/s" }
[parameters]
fail_time = 5.0
"#,
    )
    .expect("write the failing mapping");
    path
}
