//! The harness's pedal driver closing the loop on a pedal-input fixture FMU.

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
