//! The FMU runtime on the FMI 2.0 Co-Simulation fixture FMUs: both backends against analytic
//! results, fault injection, mapping scales and errors.

use fmu_runtime::{
    self as fmu, Backend, FmuError, Mapping, ModelStart, RuntimeError, Signal, VehicleModel,
};
use multicruise_tests::fixture;

const BACKENDS: [Backend; 2] = [Backend::Native, Backend::Fmpy];

/// The dahlquist fixture mapped onto harness signals: x → vehicle_speed, y → fuel_rate,
/// u ← accel_demand, steps → gear.
fn dahlquist_mapping(params: &str) -> Mapping {
    Mapping::parse(
        &format!(
            r#"
[signals]
accel_demand = {{ variable = "u" }}
vehicle_speed = {{ variable = "x" }}
fuel_rate = {{ variable = "y" }}
gear = {{ variable = "steps" }}
[parameters]
{params}
"#
        ),
        "dahlquist.map.toml",
    )
    .unwrap()
}

const VEHICLE_MAP: &str = r#"
[signals]
accel_demand = { variable = "accel_demand", unit = "m/s2" }
road_grade = { variable = "road_grade" }
vehicle_speed = { variable = "vehicle_speed" }
vehicle_accel = { variable = "vehicle_accel" }
fuel_rate = { variable = "fuel_rate_kgps", unit = "kg/s" }
fuel_mass = { variable = "fuel_mass" }
initial_speed = { variable = "initial_speed" }
"#;

fn open(name: &str, mapping: &Mapping, backend: Backend) -> Result<fmu::FmuModel, FmuError> {
    fmu::open(&fixture(name), mapping, backend, &ModelStart::default())
}

#[test]
fn dahlquist_matches_the_discrete_analytic_solution_bit_for_bit_on_both_backends() {
    let (k, x0, h_int) = (2.5, 1.75, 1e-3);
    let map = dahlquist_mapping(&format!("k = {k}\nx0 = {x0}\nh_int = {h_int}"));
    for backend in BACKENDS {
        let mut m = open("dahlquist", &map, backend).unwrap();
        assert_eq!(m.output(Signal::VehicleSpeed).unwrap(), x0);
        let fac = 1.0 - k * h_int;
        let mut x = x0;
        for step in 0..300u32 {
            let u = f64::from(step).sin() * 1e3 + 1.0 / 3.0;
            m.set_input(Signal::AccelDemand, u).unwrap();
            m.do_step(f64::from(step) * 0.01, 0.01).unwrap();
            for _ in 0..10 {
                x *= fac;
            }
            let got = m.output(Signal::VehicleSpeed).unwrap();
            assert_eq!(
                got.to_bits(),
                x.to_bits(),
                "{backend:?} step {step}: {got} vs {x}"
            );
            assert_eq!(m.output(Signal::FuelRate).unwrap().to_bits(), u.to_bits());
            assert_eq!(m.output(Signal::Gear).unwrap(), f64::from((step + 1) * 10));
        }
        m.terminate().unwrap();
    }
}

#[test]
fn fmu_error_status_names_call_time_status_and_the_fmu_log() {
    let map = dahlquist_mapping("fail_time = 0.5");
    for backend in BACKENDS {
        let mut m = open("dahlquist", &map, backend).unwrap();
        let mut err = None;
        for step in 0..100u32 {
            if let Err(e) = m.do_step(f64::from(step) * 0.01, 0.01) {
                err = Some(e);
                break;
            }
        }
        let msg = err.expect("fail_time must stop the run").to_string();
        assert!(msg.contains("dahlquist.fmu"), "{msg}");
        assert!(
            msg.contains("fmi2DoStep failed with status Error at t = 0.5 s"),
            "{backend:?}: {msg}"
        );
        assert!(
            msg.contains("fixture fault injected: t = 0.5 s >= fail_time = 0.5 s"),
            "{backend:?}: {msg}"
        );
    }
}

#[test]
fn a_bad_communication_step_is_reported_with_the_fmu_log() {
    let map = dahlquist_mapping("");
    let mut m = open("dahlquist", &map, Backend::Native).unwrap();
    let msg = m.do_step(0.0, 0.0105).unwrap_err().to_string();
    assert!(msg.contains("not a multiple of the internal step"), "{msg}");
}

#[test]
fn nan_output_names_signal_variable_and_time() {
    let map = dahlquist_mapping("nan_time = 0.2");
    for backend in BACKENDS {
        let mut m = open("dahlquist", &map, backend).unwrap();
        let mut err = None;
        for step in 0..100u32 {
            if let Err(e) = m.do_step(f64::from(step) * 0.01, 0.01) {
                err = Some(e);
                break;
            }
        }
        let err = err.expect("nan_time must stop the run");
        assert!(
            matches!(err, FmuError::Runtime(RuntimeError::NonFinite { .. })),
            "{err}"
        );
        let msg = err.to_string();
        assert!(
            msg.contains("output fuel_rate (FMU variable \"y\") is NaN at t = 0.2"),
            "{msg}"
        );
    }
}

#[test]
fn mapping_scale_converts_kg_per_s_to_g_per_s_and_initial_speed_is_set() {
    let map = Mapping::parse(VEHICLE_MAP, "vehicle.map.toml").unwrap();
    let start = ModelStart {
        start_time_s: 0.0,
        parameter_signals: vec![(Signal::InitialSpeed, 10.0)],
    };
    let mut m = fmu::open(&fixture("pointmass"), &map, Backend::Native, &start).unwrap();
    assert_eq!(m.output(Signal::VehicleSpeed).unwrap(), 10.0);
    m.set_input(Signal::AccelDemand, 1.0).unwrap();
    m.do_step(0.0, 0.01).unwrap();
    // fuel_rate = idle + k·m·a·v [g/s], exposed by the FMU in kg/s, mapped back to g/s.
    let v = m.output(Signal::VehicleSpeed).unwrap();
    let expected_gps = 0.2 + 7.5e-5 * 1500.0 * 1.0 * v;
    let got = m.output(Signal::FuelRate).unwrap();
    assert!(
        (got - expected_gps).abs() < 1e-12,
        "{got} vs {expected_gps}"
    );
    assert!((v - 10.01).abs() < 1e-12, "{v}");
}

#[test]
fn unknown_variable_lists_near_names() {
    let map = Mapping::parse(
        "[signals]\naccel_demand = { variable = \"accel_demand\" }\nvehicle_speed = { variable = \"vehicle_sped\" }\nfuel_rate = { variable = \"fuel_rate\" }",
        "typo.map.toml",
    )
    .unwrap();
    let msg = open("pointmass", &map, Backend::Native)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("typo.map.toml"), "{msg}");
    assert!(msg.contains("\"vehicle_sped\""), "{msg}");
    assert!(msg.contains("nearest names: vehicle_speed"), "{msg}");
}

#[test]
fn unit_disagreeing_with_the_model_description_is_refused() {
    let map = Mapping::parse(
        "[signals]\naccel_demand = { variable = \"accel_demand\" }\nvehicle_speed = { variable = \"vehicle_speed\", unit = \"km/h\" }\nfuel_rate = { variable = \"fuel_rate\" }",
        "unit.map.toml",
    )
    .unwrap();
    let msg = open("pointmass", &map, Backend::Native)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("gives unit \"km/h\""), "{msg}");
    assert!(msg.contains("declares unit \"m/s\""), "{msg}");
}

#[test]
fn input_mapped_to_an_output_is_refused() {
    let map = Mapping::parse(
        "[signals]\naccel_demand = { variable = \"vehicle_accel\" }\nvehicle_speed = { variable = \"vehicle_speed\" }\nfuel_rate = { variable = \"fuel_rate\" }",
        "causality.map.toml",
    )
    .unwrap();
    let msg = open("pointmass", &map, Backend::Native)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("causality is output; expected input"), "{msg}");
}

#[test]
fn a_parameter_mapped_onto_an_input_names_its_causality_and_variability() {
    let map = Mapping::parse(
        "[signals]\naccel_demand = { variable = \"accel_demand\" }\nvehicle_speed = { variable = \"vehicle_speed\" }\nfuel_rate = { variable = \"fuel_rate\" }\n[parameters]\nroad_grade = 0.1",
        "param.map.toml",
    )
    .unwrap();
    let msg = open("pointmass", &map, Backend::Native)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains(
            "parameter \"road_grade\" maps to \"road_grade\", which has causality input, \
             variability continuous; expected causality parameter"
        ),
        "{msg}"
    );
}
