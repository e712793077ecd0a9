//! The second vehicle folder (fmus/vdpt/vehicles/suv): it loads, defaults to pedal inputs, and is
//! a heavier, thirstier vehicle than the bundled sedan on the same steady cruise.

mod common;
use std::path::PathBuf;
use vdpt::{Inputs, Parameters, VehicleData, VehicleModel};

fn suv() -> VehicleData {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("vehicles/suv");
    VehicleData::load(&dir).expect("SUV vehicle folder loads")
}

/// Mean fuel rate [g/s] and final speed [m/s] over the last 10 s of 30 s at 100 km/h on the
/// acceleration interface (demand 0: the controller holds the road load), whatever the folder's
/// pedal default.
fn cruise_100_kmh(data: VehicleData) -> (f64, f64) {
    let v0 = 100.0 / 3.6;
    let mut p = Parameters::defaults(&data);
    p.initial_speed_m_per_s = v0;
    p.pedal_mode = false;
    let mut m = VehicleModel::new(data, p).expect("valid parameters");
    m.set_inputs(Inputs::default());
    let dt = 0.01;
    let mut fuel = 0.0;
    for k in 0..3000 {
        m.step(dt).expect("step");
        if k >= 2000 {
            fuel += m.outputs().fuel_rate_g_per_s * dt;
        }
    }
    (fuel / 10.0, m.outputs().vehicle_speed_m_per_s)
}

#[test]
fn suv_defaults_to_pedal_inputs_and_is_heavier() {
    let (s, c) = (suv(), common::data());
    assert!(s.spec.interface.pedal_mode, "SUV pedal_mode default");
    assert!(!c.spec.interface.pedal_mode, "sedan pedal_mode default");
    assert!(s.spec.body.mass_kg > c.spec.body.mass_kg + 300.0);
    assert!(s.spec.engine.displacement_l > c.spec.engine.displacement_l);
    assert_ne!(s.spec.driveline.final_drive, c.spec.driveline.final_drive);
}

#[test]
fn suv_burns_more_fuel_than_the_sedan_at_a_steady_100_kmh() {
    let (suv_rate, suv_v) = cruise_100_kmh(suv());
    let (sedan_rate, sedan_v) = cruise_100_kmh(common::data());
    for v in [suv_v, sedan_v] {
        assert!((v - 100.0 / 3.6).abs() < 0.2, "cruise held: {v} m/s");
    }
    assert!(
        suv_rate > 1.2 * sedan_rate,
        "SUV {suv_rate:.3} g/s vs sedan {sedan_rate:.3} g/s"
    );
}

#[test]
fn suv_moves_on_the_accelerator_pedal_by_default() {
    let mut m = VehicleModel::with_defaults(suv()).expect("valid defaults");
    m.set_inputs(Inputs {
        accelerator_pedal: 0.3,
        accel_demand_m_per_s2: -5.0, // ignored in pedal mode
        ..Inputs::default()
    });
    for _ in 0..500 {
        m.step(0.01).expect("step");
    }
    assert!(m.outputs().vehicle_speed_m_per_s > 2.0, "{:?}", m.outputs());
}
