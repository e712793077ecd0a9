//! A binary lacking a required FMI function is refused at load, with the same error on both
//! backends (the fixture `dahlquist_noterm` is the dahlquist model built without
//! `fmi2Terminate`), and the set checked is FMPy 0.3.32's.

use fmu_runtime::archive::InterfaceType;
use fmu_runtime::description::FmiVersion;
use fmu_runtime::native_symbols::required_functions;
use fmu_runtime::{
    self as fmu, Backend, FmuError, Mapping, ModelStart, RuntimeError, VehicleModel as _,
};
use multicruise_tests::fixture;

const MAP: &str = r#"
[signals]
accel_demand = { variable = "u" }
vehicle_speed = { variable = "x" }
fuel_rate = { variable = "y" }
"#;

#[test]
fn a_binary_without_fmi2terminate_is_refused_at_load_on_both_backends() {
    let map = Mapping::parse(MAP, "dahlquist.map.toml").unwrap();
    let path = fixture("dahlquist_noterm");
    let mut messages = Vec::new();
    for backend in [Backend::Native, Backend::Fmpy] {
        let e = fmu::open(&path, &map, backend, &ModelStart::default()).unwrap_err();
        assert!(
            matches!(
                e,
                FmuError::Runtime(RuntimeError::MissingFunction {
                    function: "fmi2Terminate",
                    ..
                })
            ),
            "{backend:?}: {e:?}"
        );
        let msg = fmu::error_chain(&e);
        assert!(
            msg.contains(&format!(
                "FMU {}: the binary binaries/linux64/dahlquist_noterm.so lacks the FMI function \
                 fmi2Terminate (required for FMI 2.0 Co-Simulation)",
                path.display()
            )),
            "{backend:?}: {msg}"
        );
        messages.push(msg);
    }
    assert_eq!(messages[0], messages[1]);
}

#[test]
fn the_complete_fixture_passes_the_check_on_both_backends() {
    let map = Mapping::parse(MAP, "dahlquist.map.toml").unwrap();
    for backend in [Backend::Native, Backend::Fmpy] {
        let mut m = fmu::open(&fixture("dahlquist"), &map, backend, &ModelStart::default())
            .unwrap_or_else(|e| panic!("{backend:?}: {}", fmu::error_chain(&e)));
        m.terminate().unwrap();
    }
}

/// The lists are FMPy 0.3.32's (`dir(FMU2Slave)` etc. filtered on the `fmi2`/`fmi3` prefix):
/// 34 for FMI 2.0 Co-Simulation, 35 for Model Exchange, 75 for FMI 3.0; no duplicates.
#[test]
fn the_required_sets_match_fmpy() {
    for (v, k, n) in [
        (FmiVersion::V2, InterfaceType::CoSimulation, 34),
        (FmiVersion::V2, InterfaceType::ModelExchange, 35),
        (FmiVersion::V3, InterfaceType::CoSimulation, 75),
        (FmiVersion::V3, InterfaceType::ModelExchange, 75),
    ] {
        let mut names = required_functions(v, k);
        assert_eq!(names.len(), n, "{v:?} {k:?}");
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), n, "{v:?} {k:?} has duplicates");
    }
}
