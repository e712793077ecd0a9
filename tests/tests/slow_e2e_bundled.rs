//! The bundled VD&PT FMU (target/fmu/vdpt.fmu, made by scripts/package-fmu) on whole drive
//! cycles. Slow (a few seconds each in release, longer in debug): kept to two tests.

use multicruise::cycle::{CycleParams, SpeedTrace, run_cycle};
use multicruise::fmu::{self, Backend, ModelStart, Signal};
use multicruise_tests::{bundled_fmu, cycle};

fn drive(trace_name: &str, backend: Backend) -> multicruise::cycle::CycleRun {
    let trace = SpeedTrace::read(&cycle(trace_name)).unwrap();
    let start = ModelStart {
        start_time_s: trace.start_s(),
        parameter_signals: vec![(Signal::InitialSpeed, trace.speed(trace.start_s()))],
    };
    let mut m = fmu::open(&bundled_fmu(), &fmu::bundled_mapping(), backend, &start).unwrap();
    run_cycle(&mut m, &trace, &CycleParams::default(), &mut |_| {}).unwrap()
}

#[test]
fn slow_e2e_udds_native_and_fmpy_are_bit_identical_at_every_step() {
    let a = drive("udds.csv", Backend::Native);
    let b = drive("udds.csv", Backend::Fmpy);
    assert_eq!(a.signals, b.signals);
    assert_eq!(a.rows.len(), b.rows.len());
    for (ra, rb) in a.rows.iter().zip(&b.rows) {
        assert_eq!(ra.time_s.to_bits(), rb.time_s.to_bits());
        for ((s, x), y) in a.signals.iter().zip(&ra.values).zip(&rb.values) {
            assert_eq!(
                x.to_bits(),
                y.to_bits(),
                "{s} at t = {} s: {x} vs {y}",
                ra.time_s
            );
        }
    }
}

#[test]
fn slow_e2e_udds_and_hwfet_fuel_economy_within_5_percent_of_the_dynamometer() {
    // Dynamometer figures of the reference vehicle (shared/reference): 38.65 and 56.71 mpg.
    for (name, dyno_mpg) in [("udds.csv", 38.65), ("hwfet.csv", 56.71)] {
        let s = drive(name, Backend::Native).summary;
        let dev = (s.mpg - dyno_mpg) / dyno_mpg;
        assert!(
            dev.abs() <= 0.05,
            "{name}: {:.2} mpg vs {dyno_mpg} ({:+.1} %)",
            s.mpg,
            dev * 100.0
        );
        assert_eq!(
            s.time_outside_tolerance_s, 0.0,
            "{name}: trace not followed"
        );
        assert!(
            (s.distance_m - s.trace_distance_m).abs() / s.trace_distance_m < 0.005,
            "{name}"
        );
    }
}
