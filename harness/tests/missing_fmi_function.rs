//! The CLI on an FMU whose binary lacks `fmi2Terminate`: on both backends, one refusal naming
//! the FMU, the binary and the function, a non-zero exit and no panic.

use std::process::Command;

use multicruise_tests::{cycle, fixture};

const MAP: &str = r#"
[signals]
accel_demand = { variable = "u" }
vehicle_speed = { variable = "x" }
fuel_rate = { variable = "y" }
"#;

#[test]
fn a_missing_fmi_function_is_refused_before_the_run_on_both_backends() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("noterm.map.toml");
    std::fs::write(&map, MAP).unwrap();
    let fmu = fixture("dahlquist_noterm");
    let mut errors = Vec::new();
    for backend in ["native", "fmpy"] {
        let out = dir.path().join(backend);
        let o = Command::new(env!("CARGO_BIN_EXE_multicruise"))
            .args(["cycle", "--trace"])
            .arg(cycle("udds.csv"))
            .arg("--fmu")
            .arg(&fmu)
            .arg("--fmu-map")
            .arg(&map)
            .arg("--backend")
            .arg(backend)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(!o.status.success(), "{backend}: succeeded");
        assert_ne!(o.status.code(), Some(101), "{backend}: panicked: {e}");
        assert!(!e.contains("panicked"), "{backend}: {e}");
        assert!(
            e.contains(&format!(
                "FMU {}: the binary binaries/linux64/dahlquist_noterm.so lacks the FMI function \
                 fmi2Terminate (required for FMI 2.0 Co-Simulation)",
                fmu.display()
            )),
            "{backend}: {e}"
        );
        // The same refusal (the text from "FMU " on; the prefix names the run's own folder).
        errors.push(e[e.find("FMU /").unwrap_or(0)..].to_owned());
    }
    assert_eq!(errors[0], errors[1]);
}
