//! The harness-side FMU pieces on fixture FMUs: the pedal driver closing the loop on a
//! pedal-input FMU, and the drive-cycle path on an FMI 3.0 Co-Simulation FMU.

use multicruise::fmu::pedal_driver::{PedalDriver, PedalDriverParams};
use multicruise::fmu::{self, Backend, Mapping, ModelStart, Signal, VehicleModel};
use multicruise_tests::fixture;

#[test]
fn pedal_driver_makes_a_pedal_fmu_follow_an_acceleration_demand() {
    let map = Mapping::parse(
        r#"
interface = "pedal"
[signals]
accelerator_pedal = { variable = "accelerator_pedal" }
brake_pedal = { variable = "brake_pedal" }
vehicle_speed = { variable = "vehicle_speed" }
vehicle_accel = { variable = "vehicle_accel" }
fuel_rate = { variable = "fuel_rate" }
initial_speed = { variable = "initial_speed" }
"#,
        "pedal.map.toml",
    )
    .unwrap();
    let start = ModelStart {
        start_time_s: 0.0,
        parameter_signals: vec![(Signal::InitialSpeed, 10.0)],
    };
    let mut m = fmu::open(&fixture("pedalmass"), &map, Backend::Native, &start).unwrap();
    let mut driver = PedalDriver::new(PedalDriverParams::default());
    let h = 0.01;
    // 8 s at +1.0 m/s², then 8 s at −2.0 m/s².
    for (demand, first_step) in [(1.0, 0u32), (-2.0, 800)] {
        let (mut worst, mut used_brake, mut used_accel) = (0.0_f64, false, false);
        for k in first_step..first_step + 800 {
            let a = m.output(Signal::VehicleAccel).unwrap();
            let p = driver.update(demand, a, h);
            assert!((0.0..=1.0).contains(&p.accelerator) && (0.0..=1.0).contains(&p.brake));
            assert!(p.accelerator == 0.0 || p.brake == 0.0);
            used_brake |= p.brake > 0.0;
            used_accel |= p.accelerator > 0.0;
            m.set_input(Signal::AcceleratorPedal, p.accelerator)
                .unwrap();
            m.set_input(Signal::BrakePedal, p.brake).unwrap();
            m.do_step(f64::from(k) * h, h).unwrap();
            if k >= first_step + 200 {
                // settled after 2 s
                worst = worst.max((m.output(Signal::VehicleAccel).unwrap() - demand).abs());
            }
        }
        assert!(
            worst < 0.02,
            "demand {demand}: worst settled error {worst} m/s²"
        );
        assert_eq!(used_accel, demand > 0.0, "demand {demand}");
        assert_eq!(used_brake, demand < 0.0, "demand {demand}");
    }
}

/// The harness's drive-cycle path (mapping file, `run_cycle`) on the FMI 2.0 and the FMI 3.0
/// Co-Simulation point mass: the same variables give the same trace, on both backends.
#[test]
fn an_fmi3_cs_fmu_with_the_same_variables_runs_the_same_cycle_through_the_same_mapping() {
    use multicruise::cycle::{CycleParams, SpeedTrace, run_cycle};
    let map = Mapping::parse(
        r#"
[signals]
accel_demand = { variable = "accel_demand", unit = "m/s2" }
road_grade = { variable = "road_grade", unit = "rad" }
vehicle_speed = { variable = "vehicle_speed", unit = "m/s" }
vehicle_accel = { variable = "vehicle_accel", unit = "m/s2" }
distance = { variable = "distance", unit = "m" }
fuel_rate = { variable = "fuel_rate", unit = "g/s" }
fuel_mass = { variable = "fuel_mass", unit = "g" }
gear = { variable = "gear" }
initial_speed = { variable = "initial_speed", unit = "m/s" }
"#,
        "pointmass.map.toml",
    )
    .unwrap();
    let trace = SpeedTrace::read(&multicruise_tests::cycle("udds.csv")).unwrap();
    let start = ModelStart {
        start_time_s: trace.start_s(),
        parameter_signals: vec![(Signal::InitialSpeed, trace.speed(trace.start_s()))],
    };
    let mut runs = Vec::new();
    for (name, backend) in [
        ("pointmass", Backend::Native),
        ("pointmass_cs3", Backend::Native),
        ("pointmass_cs3", Backend::Fmpy),
    ] {
        let mut m = fmu::open(&fixture(name), &map, backend, &start).unwrap();
        runs.push(run_cycle(&mut m, &trace, &CycleParams::default(), &mut |_| {}).unwrap());
    }
    for r in &runs[1..] {
        assert_eq!(r.signals, runs[0].signals);
        assert_eq!(r.rows.len(), runs[0].rows.len());
        for (a, b) in runs[0].rows.iter().zip(&r.rows) {
            for (x, y) in a.values.iter().zip(&b.values) {
                assert_eq!(x.to_bits(), y.to_bits(), "t = {} s", a.time_s);
            }
        }
    }
}
