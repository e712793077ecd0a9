//! Shared helpers of the integration tests.
#![allow(dead_code)]

use vdpt::{Inputs, Parameters, VehicleData, VehicleModel};

pub fn data() -> VehicleData {
    VehicleData::load(&vdpt::bundled_vehicle_dir()).expect("bundled vehicle loads")
}

pub fn model_at(speed_m_per_s: f64) -> VehicleModel {
    let d = data();
    let mut p = Parameters::defaults(&d);
    p.initial_speed_m_per_s = speed_m_per_s;
    VehicleModel::new(d, p).expect("valid parameters")
}

pub fn accel(a: f64) -> Inputs {
    Inputs {
        accel_demand_m_per_s2: a,
        ..Inputs::default()
    }
}
