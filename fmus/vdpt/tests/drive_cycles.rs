//! Fuel economy on the EPA cycles with the harness's speed-following driver, against the
//! ANL 2018 Camry dyno figures (/work/shared/reference/README.md): ±5 %, trace followed.

mod common;
use std::path::PathBuf;
use vdpt::cycle::{CycleResult, DriverParams, SpeedTrace, drive};

fn cycle(name: &str) -> CycleResult {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/cycles")
        .join(name);
    let trace = SpeedTrace::read_csv(&path).expect("EPA trace");
    let mut m = common::model_at(trace.speed(trace.start_s()));
    drive(&mut m, &trace, &DriverParams::default())
}

fn check(name: &str, dyno_mpg: f64) {
    let r = cycle(name);
    let dev = r.mpg / dyno_mpg - 1.0;
    assert!(
        dev.abs() <= 0.05,
        "{name}: {:.2} mpg vs dyno {dyno_mpg} mpg ({:+.1} %)",
        r.mpg,
        100.0 * dev
    );
    assert_eq!(
        r.time_outside_tolerance_s, 0.0,
        "{name}: outside the EPA tolerance"
    );
    assert!(r.max_speed_error_m_per_s < 2.0 * vdpt::cycle::MPH_M_PER_S);
}

#[test]
fn udds_hot_fuel_economy_within_5_percent_of_dyno() {
    check("udds.csv", 38.65);
}

#[test]
fn hwfet_fuel_economy_within_5_percent_of_dyno() {
    check("hwfet.csv", 56.71);
}
