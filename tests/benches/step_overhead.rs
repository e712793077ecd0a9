//! Per-step overhead of the FMU backends against calling the VD&PT model directly.
//!
//! One "step" = set the acceleration demand, advance 10 ms (10 internal 1 ms steps), read the
//! outputs, for:
//! - `direct`: the `vdpt` crate's `VehicleModel::step` (the limit),
//! - `native`: the packaged FMU through `multicruise`'s native backend (the `fmi` crate),
//! - `fmpy`:   the same FMU through FMPy embedded with pyo3.
//!
//! Run: `cargo bench -p multicruise-tests --bench step_overhead` (needs target/fmu/vdpt.fmu from
//! scripts/package-fmu). After criterion's report, a table of per-step times and ratios measured
//! in this same process is printed.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::Criterion;
use multicruise::fmu::{self, Backend, FmuArchive, ModelStart, Signal, VehicleModel};

const H: f64 = 0.01;

/// A bang-bang speed keeper between 10 and 20 m/s, so that long runs stay in normal driving.
fn demand(v: f64, last: f64) -> f64 {
    if v < 10.0 {
        1.0
    } else if v > 20.0 {
        -1.0
    } else {
        last
    }
}

struct Direct {
    model: vdpt::VehicleModel,
    a: f64,
    _dir: tempfile::TempDir,
}

impl Direct {
    fn new() -> Self {
        let archive = FmuArchive::open(&multicruise_tests::bundled_fmu()).expect("bundled FMU");
        let dir = archive.extract().expect("extract");
        let data = vdpt::VehicleData::load(&dir.path().join("resources")).expect("vehicle data");
        let model = vdpt::VehicleModel::with_defaults(data).expect("model");
        Self {
            model,
            a: 1.0,
            _dir: dir,
        }
    }
    fn step(&mut self) -> f64 {
        let v = self.model.outputs().vehicle_speed_m_per_s;
        self.a = demand(v, self.a);
        self.model.set_inputs(vdpt::Inputs {
            accel_demand_m_per_s2: self.a,
            ..vdpt::Inputs::default()
        });
        self.model.step(H).expect("step");
        let o = self.model.outputs();
        o.vehicle_speed_m_per_s + o.fuel_rate_g_per_s + o.engine_speed_rpm
    }
}

struct ViaFmu {
    model: fmu::FmuModel,
    a: f64,
    t: f64,
}

impl ViaFmu {
    fn new(backend: Backend) -> Self {
        let model = fmu::open(
            &multicruise_tests::bundled_fmu(),
            &fmu::bundled_mapping(),
            backend,
            &ModelStart::default(),
        )
        .expect("open bundled FMU");
        Self {
            model,
            a: 1.0,
            t: 0.0,
        }
    }
    fn step(&mut self) -> f64 {
        let v = self.model.output(Signal::VehicleSpeed).expect("speed");
        self.a = demand(v, self.a);
        self.model
            .set_input(Signal::AccelDemand, self.a)
            .expect("set");
        self.model.do_step(self.t, H).expect("doStep");
        self.t += H;
        self.model.output(Signal::VehicleSpeed).expect("speed")
            + self.model.output(Signal::FuelRate).expect("fuel")
            + self.model.output(Signal::EngineSpeed).expect("rpm")
    }
}

fn per_step(mut f: impl FnMut() -> f64, budget: Duration) -> Duration {
    for _ in 0..200 {
        black_box(f());
    }
    let (start, mut n) = (Instant::now(), 0u32);
    while start.elapsed() < budget {
        for _ in 0..100 {
            black_box(f());
        }
        n += 100;
    }
    start.elapsed() / n
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    {
        let mut g = c.benchmark_group("fmu_step_10ms");
        let mut d = Direct::new();
        g.bench_function("direct", |b| b.iter(|| black_box(d.step())));
        let mut n = ViaFmu::new(Backend::Native);
        g.bench_function("native", |b| b.iter(|| black_box(n.step())));
        let mut p = ViaFmu::new(Backend::Fmpy);
        g.bench_function("fmpy", |b| b.iter(|| black_box(p.step())));
        g.finish();
    }
    c.final_summary();

    // Side-by-side summary in this process.
    let budget = Duration::from_secs(2);
    let mut d = Direct::new();
    let direct = per_step(|| d.step(), budget);
    let mut n = ViaFmu::new(Backend::Native);
    let native = per_step(|| n.step(), budget);
    let mut p = ViaFmu::new(Backend::Fmpy);
    let fmpy = per_step(|| p.step(), budget);
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    println!("\nper 10 ms step (set accel_demand + doStep + get 3 outputs), bundled VD&PT:");
    println!("  direct (vdpt rlib) {:>10.3} µs", us(direct));
    println!(
        "  native backend     {:>10.3} µs  = {:.3}× direct, overhead {:+.3} µs",
        us(native),
        us(native) / us(direct),
        us(native) - us(direct)
    );
    println!(
        "  fmpy backend       {:>10.3} µs  = {:.3}× direct, {:.2}× native, overhead vs native {:+.3} µs",
        us(fmpy),
        us(fmpy) / us(direct),
        us(fmpy) / us(native),
        us(fmpy) - us(native)
    );
}
