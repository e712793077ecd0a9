//! What crash-proof runs cost (harness/src/supervise), measured side by side in one process:
//!
//! - `step`: one 10 ms FMU step (set demand, doStep, read 3 outputs) of the bundled FMU on the
//!   native backend, plain vs through the supervised worker's `Guarded` model (two beacon
//!   stores before and after doStep);
//! - `record`: one /ego/state-sized JSON message at 100 Hz of simulated time into an MCAP file
//!   with the recorder's options: chunks cut by size only (the recorder before this change) vs
//!   a chunk ended every simulated second (now); the `Recorder` itself for reference;
//! - `run`: a whole `multicruise run --map maps/simple.toml` (about 5190 steps): the supervisor plus
//!   worker (two processes, the user's command) vs the worker alone (`--worker`, one process).
//!
//! Run: `cargo bench -p multicruise-tests --bench supervision_overhead` (needs
//! target/fmu/vdpt.fmu and target/release/multicruise). Measurements alternate between the two
//! variants so that a busy machine affects both alike.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use multicruise::fmu::{self, Backend, ModelStart, Signal, VehicleModel};
use multicruise::recorder::Recorder;
use multicruise::supervise::beacon::Beacon;
use multicruise::supervise::guard::Guarded;

const H: f64 = 0.01;

fn demand(v: f64, last: f64) -> f64 {
    if v < 10.0 {
        1.0
    } else if v > 20.0 {
        -1.0
    } else {
        last
    }
}

fn step(model: &mut dyn VehicleModel, a: &mut f64, t: &mut f64) -> f64 {
    let v = model.output(Signal::VehicleSpeed).expect("speed");
    *a = demand(v, *a);
    model.set_input(Signal::AccelDemand, *a).expect("set");
    model.do_step(*t, H).expect("doStep");
    *t += H;
    model.output(Signal::VehicleSpeed).expect("speed")
        + model.output(Signal::FuelRate).expect("fuel")
        + model.output(Signal::EngineSpeed).expect("rpm")
}

fn open() -> fmu::FmuModel {
    fmu::open(
        &multicruise_tests::bundled_fmu(),
        &multicruise::fmu::bundled_mapping(),
        Backend::Native,
        &ModelStart::default(),
    )
    .expect("open bundled FMU")
}

/// Mean time per call of `f` over `n` calls.
fn time(n: u32, mut f: impl FnMut()) -> Duration {
    let start = Instant::now();
    for _ in 0..n {
        f();
    }
    start.elapsed() / n
}

#[derive(serde::Serialize)]
struct Msg {
    time_s: f64,
    s_m: f64,
    v_mps: f64,
    a_mps2: f64,
    accel_cmd_mps2: f64,
    lane: u8,
    lateral_m: f64,
    yaw_rad: f64,
    grade_rad: f64,
    speed_limit_mps: f64,
}

fn msg(k: u64) -> Msg {
    let t = k as f64 * H;
    Msg {
        time_s: t,
        s_m: 20.0 * t,
        v_mps: 20.0 + (t * 0.1).sin(),
        a_mps2: 0.1 * (t * 0.1).cos(),
        accel_cmd_mps2: 0.1,
        lane: 1,
        lateral_m: 5.25,
        yaw_rad: 0.0,
        grade_rad: 0.01,
        speed_limit_mps: 27.8,
    }
}

/// The recorder's writer before crash-proofing (chunks cut only by size), or with a chunk ended
/// whenever the log time enters a new simulated second (what the recorder now does).
fn plain_writer(path: &std::path::Path, n: u64, chunk_per_second: bool) {
    let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = multicruise::recorder::write_options().create(f).unwrap();
    let schema = w.add_schema("x", "jsonschema", b"{}").unwrap();
    let ch = w
        .add_channel(schema, "/ego/state", "json", &Default::default())
        .unwrap();
    for k in 0..n {
        let data = serde_json::to_vec(&msg(k)).unwrap();
        let t = multicruise::recorder::log_time_ns(k as f64 * H);
        if chunk_per_second && k > 0 && t / 1_000_000_000 != (t - 10_000_000) / 1_000_000_000 {
            w.flush().unwrap();
        }
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: ch,
                sequence: k as u32,
                log_time: t,
                publish_time: t,
            },
            &data,
        )
        .unwrap();
    }
    w.finish().unwrap();
}

fn recorder(path: &std::path::Path, n: u64) {
    let mut r = Recorder::create(path).unwrap();
    let ch = r.add_channel("/ego/state", "x", "{}").unwrap();
    for k in 0..n {
        r.write(ch, k as f64 * H, &msg(k)).unwrap();
    }
    r.finish().unwrap();
}

fn binary() -> PathBuf {
    let p = multicruise_tests::workspace_root().join("target/release/multicruise");
    assert!(
        p.is_file(),
        "build it first: cargo build --release -p multicruise"
    );
    p
}

fn run_once(dir: &std::path::Path, worker: bool) -> Duration {
    let _ = std::fs::remove_dir_all(dir);
    let mut c = std::process::Command::new(binary());
    c.args(["run", "--map", "maps/simple.toml", "--out"])
        .arg(dir)
        .current_dir(multicruise_tests::workspace_root())
        .env("MULTICRUISE_FMU", multicruise_tests::bundled_fmu())
        .stdout(std::process::Stdio::null());
    if worker {
        c.arg("--worker");
    }
    let start = Instant::now();
    let s = c.status().unwrap();
    let d = start.elapsed();
    assert!(s.success());
    d
}

fn main() {
    let tmp = tempfile::tempdir().unwrap();
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    let ms = |d: Duration| d.as_secs_f64() * 1e3;

    // Steps: alternate blocks of 20 000 steps, 10 blocks each.
    let beacon = Beacon::create(tmp.path()).unwrap();
    let mut plain = open();
    let mut inner = open();
    let mut guarded = Guarded::new(&mut inner, Some(&beacon));
    let (mut a1, mut t1, mut a2, mut t2) = (1.0, 0.0, 1.0, 0.0);
    let (mut sp, mut sg) = (Duration::ZERO, Duration::ZERO);
    for _ in 0..10 {
        sp += time(20_000, || {
            black_box(step(&mut plain, &mut a1, &mut t1));
        });
        sg += time(20_000, || {
            black_box(step(&mut guarded, &mut a2, &mut t2));
        });
    }
    let (sp, sg) = (sp / 10, sg / 10);

    // Messages: 60 000 (600 simulated s) per file, 5 files each, alternating.
    let n = 60_000;
    let (mut rp, mut rf, mut rr) = (Duration::ZERO, Duration::ZERO, Duration::ZERO);
    for _ in 0..5 {
        let s = Instant::now();
        plain_writer(&tmp.path().join("plain.mcap"), n, false);
        rp += s.elapsed();
        let s = Instant::now();
        plain_writer(&tmp.path().join("flush.mcap"), n, true);
        rf += s.elapsed();
        let s = Instant::now();
        recorder(&tmp.path().join("rec.mcap"), n);
        rr += s.elapsed();
    }
    let (rp, rf, rr) = (
        rp / (5 * n as u32),
        rf / (5 * n as u32),
        rr / (5 * n as u32),
    );
    let size = |f: &str| std::fs::metadata(tmp.path().join(f)).unwrap().len();
    let (bp, bf) = (size("plain.mcap"), size("flush.mcap"));

    // Whole runs: 5 each, alternating.
    let (mut wk, mut sv) = (Duration::ZERO, Duration::ZERO);
    for _ in 0..5 {
        wk += run_once(&tmp.path().join("w"), true);
        sv += run_once(&tmp.path().join("s"), false);
    }
    let (wk, sv) = (wk / 5, sv / 5);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("w/summary.json")).unwrap())
            .unwrap();
    let steps = (summary["sim_time_s"].as_f64().unwrap() / H).round();

    println!("crash-proofing cost, side by side (this machine, this run):");
    println!(
        "  10 ms FMU step, native   plain {:>8.3} µs   guarded {:>8.3} µs   = {:.3}×  ({:+.3} µs/step)",
        us(sp),
        us(sg),
        us(sg) / us(sp),
        us(sg) - us(sp)
    );
    println!(
        "  MCAP message             size-cut chunks {:>6.3} µs   chunk per second {:>6.3} µs   = {:.3}×  ({:+.3} µs/message); file {} → {} bytes ({:.3}×); Recorder {:.3} µs",
        us(rp),
        us(rf),
        us(rf) / us(rp),
        us(rf) - us(rp),
        bp,
        bf,
        bf as f64 / bp as f64,
        us(rr)
    );
    println!(
        "  run maps/simple.toml     worker {:>7.1} ms   supervised {:>5.1} ms = {:.3}×  ({:+.1} ms/run, {:+.3} µs/step)",
        ms(wk),
        ms(sv),
        ms(sv) / ms(wk),
        ms(sv) - ms(wk),
        (us(sv) - us(wk)) / steps
    );
}
