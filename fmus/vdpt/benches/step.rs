//! FMU step cost: the bundled sedan driven over the EPA traces UDDS, HWFET and US06 back to back
//! (data/cycles/, 2 737 s) by the speed-following driver of `vdpt::cycle` (a_cmd = dv_ref/dt +
//! 1.0 s⁻¹·(v_ref − v)), on a rolling road (grade 0.04 rad · sin(2π · distance / 1500 m), set
//! before every step as the harness does), in communication steps of 10 ms (the harness's FMU
//! step; 10 internal steps of 1 ms each). With `--suv` the plain run drives the bundled SUV
//! instead (vehicles/suv, pedal inputs), the driver's demand turned into pedals (accelerator =
//! a_cmd / 3 m/s², brake = −a_cmd / 8 m/s², clamped to 0..1): a second digest, over the
//! pedal-mode paths.
//!
//! ```text
//! cargo bench -p vdpt --bench step                      # criterion, then the plain run
//! cargo bench -p vdpt --bench step -- --plain [STEPS]   # plain run only (default: the whole sequence)
//! cargo bench -p vdpt --bench step -- --plain --suv     # the same with the SUV on pedals
//! ```
//! The plain run steps the model `STEPS` times (at most the whole sequence, 273 600 steps) inside
//! `measured_steps` and prints the wall time per step and a digest of every output of every step
//! (64-bit FNV-1a over the bits), which must not change with a refactor. On a shared machine the
//! steady figure is instructions per FMU step from callgrind, counted in `measured_steps` only:
//!
//! ```text
//! valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*measured_steps*' \
//!     --callgrind-out-file=/tmp/cg.out target/release/deps/step-HASH --plain
//! callgrind_annotate /tmp/cg.out | head      # "PROGRAM TOTALS" / 273 600 = instructions per step
//! ```
//! (`cargo bench -p vdpt --bench step --no-run` names the executable; the driver and the grade
//! are inside the count, a few dozen instructions per step.) Figures: fmus/vdpt/README.md,
//! "Step cost".

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use criterion::{BatchSize, Criterion};
use vdpt::cycle::SpeedTrace;
use vdpt::{Inputs, Outputs, VehicleData, VehicleModel};

/// Communication step [s].
const H_S: f64 = 0.01;
/// Speed-error gain of the driver [1/s].
const SPEED_GAIN_PER_S: f64 = 1.0;
/// Grade amplitude [rad] and wavelength [m] of the rolling road.
const GRADE_AMPLITUDE_RAD: f64 = 0.04;
const GRADE_WAVELENGTH_M: f64 = 1500.0;

/// UDDS, HWFET and US06 one after the other (each shifted to start where the previous ended).
fn epa_sequence() -> SpeedTrace {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/cycles");
    let (mut t, mut v) = (Vec::new(), Vec::new());
    for name in ["udds.csv", "hwfet.csv", "us06.csv"] {
        let path = dir.join(name);
        let c = SpeedTrace::read_csv(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let offset = t.last().map_or(0.0, |&last: &f64| last + 1.0) - c.time_s[0];
        t.extend(c.time_s.iter().map(|x| x + offset));
        v.extend_from_slice(&c.speed_m_per_s);
    }
    SpeedTrace::new(t, v).expect("concatenated EPA traces")
}

/// Number of communication steps of `trace`.
fn steps_of(trace: &SpeedTrace) -> usize {
    ((trace.end_s() - trace.start_s()) / H_S).round() as usize
}

/// The bundled sedan (acceleration demand input).
fn fresh_model() -> VehicleModel {
    let data = VehicleData::load(&vdpt::bundled_vehicle_dir()).expect("bundled vehicle");
    VehicleModel::with_defaults(data).expect("bundled parameters")
}

/// The bundled SUV (pedal inputs).
fn fresh_suv() -> VehicleModel {
    let dir = vdpt::bundled_vehicle_dir().join("../suv");
    let data = VehicleData::load(&dir).expect("bundled SUV");
    let m = VehicleModel::with_defaults(data).expect("SUV parameters");
    assert!(m.parameters().pedal_mode, "the SUV takes pedal inputs");
    m
}

/// Driver demand → pedals for the SUV [1].
const PEDAL_PER_M_PER_S2: f64 = 1.0 / 3.0;
const BRAKE_PER_M_PER_S2: f64 = 1.0 / 8.0;

/// 64-bit FNV-1a over the bits of every output.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn u64(&mut self, x: u64) {
        for b in x.to_le_bytes() {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn outputs(&mut self, o: &Outputs) {
        for x in [
            o.vehicle_speed_m_per_s,
            o.vehicle_accel_m_per_s2,
            o.distance_m,
            o.fuel_rate_g_per_s,
            o.fuel_mass_g,
            o.engine_speed_rpm,
            o.engine_torque_n_m,
            o.brake_force_n,
        ] {
            self.u64(x.to_bits());
        }
        self.u64(u64::from(o.gear) | u64::from(o.lockup) << 32 | u64::from(o.fuel_cut) << 33);
    }
}

/// Steps `k0..k1` of `trace` with the driver and the rolling road, hashing the outputs into
/// `digest`; the region callgrind counts.
#[inline(never)]
fn measured_steps(
    model: &mut VehicleModel,
    trace: &SpeedTrace,
    k0: usize,
    k1: usize,
    digest: &mut Fnv,
) {
    let t0 = trace.start_s();
    for k in k0..k1 {
        let t = t0 + k as f64 * H_S;
        let o = *model.outputs();
        let err = trace.speed(t) - o.vehicle_speed_m_per_s;
        let grade =
            GRADE_AMPLITUDE_RAD * (std::f64::consts::TAU * o.distance_m / GRADE_WAVELENGTH_M).sin();
        let a_cmd = trace.accel(t, H_S) + SPEED_GAIN_PER_S * err;
        model.set_inputs(Inputs {
            accel_demand_m_per_s2: a_cmd,
            road_grade_rad: grade,
            accelerator_pedal: (a_cmd * PEDAL_PER_M_PER_S2).clamp(0.0, 1.0),
            brake_pedal: (-a_cmd * BRAKE_PER_M_PER_S2).clamp(0.0, 1.0),
        });
        model.step(black_box(H_S)).expect("10 ms step");
        digest.outputs(model.outputs());
    }
}

/// The plain run (of the SUV with `suv`): wall time per step and the digest of all outputs.
fn plain(steps: Option<usize>, suv: bool) {
    let trace = epa_sequence();
    let n = steps.map_or(steps_of(&trace), |s| s.min(steps_of(&trace)));
    let (name, mut model) = if suv {
        ("SUV (pedal inputs)", fresh_suv())
    } else {
        ("sedan (acceleration demand)", fresh_model())
    };
    let mut digest = Fnv::new();
    let t0 = Instant::now();
    measured_steps(&mut model, &trace, 0, n, &mut digest);
    let wall_s = t0.elapsed().as_secs_f64();
    let o = model.outputs();
    println!(
        "{name}, UDDS+HWFET+US06, rolling road, {n} steps of {H_S} s: {:.2} µs per step; \
         distance {:.1} m, fuel {:.2} g; output digest {:016x}",
        wall_s * 1e6 / n as f64,
        o.distance_m,
        o.fuel_mass_g,
        digest.0
    );
}

/// Criterion: 1 000 steps (10 s) from each of 3 points of the sequence (a cloned model each
/// batch): urban stop-and-go, highway, aggressive.
fn bench_steps(c: &mut Criterion) {
    let trace = epa_sequence();
    for (name, start_s) in [("udds", 200.0), ("hwfet", 1700.0), ("us06", 2500.0)] {
        let k0 = (start_s / H_S) as usize;
        let mut model = fresh_model();
        measured_steps(&mut model, &trace, 0, k0, &mut Fnv::new());
        c.bench_function(&format!("vdpt_1000_steps_{name}"), |b| {
            b.iter_batched(
                || model.clone(),
                |mut m| {
                    measured_steps(&mut m, &trace, k0, k0 + 1000, &mut Fnv::new());
                    m
                },
                BatchSize::SmallInput,
            )
        });
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(i) = args.iter().position(|a| a == "--plain") {
        let steps = args.get(i + 1).filter(|s| *s != "--suv").map(|s| {
            s.parse()
                .expect("--plain [STEPS] [--suv]: STEPS an integer")
        });
        plain(steps, args.iter().any(|a| a == "--suv"));
        return;
    }
    let mut c = Criterion::default().configure_from_args();
    bench_steps(&mut c);
    c.final_summary();
    plain(None, false);
    plain(None, true);
}
