//! World step cost: Map A with the `heavy` preset (the whole route, ~800 vehicles), seed 1, the
//! synthetic start ego of the world tests (`tests/common/digest.rs`: 0.8 × the limit, ignoring
//! traffic), steps of 0.1 s.
//!
//! ```text
//! cargo bench -p multicruise-world --bench step                        # criterion, then the plain run
//! cargo bench -p multicruise-world --bench step -- --plain [WARMUP] [STEPS]   # plain run only
//! cargo bench -p multicruise-world --bench step -- --plain [WARMUP] [STEPS] --window
//! ```
//! `--window`: the world of `World::with_window` with the default `TrafficWindow` (the
//! harness's `--traffic-window on`), default traffic parameters, instead of the whole route.
//! The plain run steps `WARMUP` steps (default 600: the initial population settles), then
//! `STEPS` measured steps (default 1000) inside `measured_steps`, and prints the wall time per
//! step, the vehicles per step and the digest of the final state (`common::digest`: every
//! vehicle's state bits and the counters), which must not change with a refactor. On a shared
//! machine the steady figure is instructions per step from callgrind, counted in
//! `measured_steps` only:
//!
//! ```text
//! valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*measured_steps*' \
//!     --callgrind-out-file=/tmp/cg.out target/release/deps/step-HASH --plain 600 1000
//! callgrind_annotate /tmp/cg.out | head      # "PROGRAM TOTALS" / 1000 = instructions per step
//! ```
//! (`cargo bench -p multicruise-world --bench step --no-run` names the executable.)

#[path = "../tests/common/digest.rs"]
#[allow(dead_code)]
mod digest;

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use criterion::{BatchSize, Criterion};
use multicruise_world::{Ego, Map, TrafficParams, TrafficPresets, TrafficWindow, World};

/// Step \[s\].
const DT_S: f64 = 0.1;

/// Map A heavy, seed 1, after `warmup` steps with the synthetic ego; the ego as last handed in.
/// `window`: the default traffic window around the ego instead of the whole route.
fn warmed_world(warmup: usize, window: bool) -> (Map, World, Ego) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps");
    let map = Map::load(dir.join("map_a.toml")).expect("maps/map_a.toml");
    let presets = TrafficPresets::load(dir.join("traffic.toml")).expect("maps/traffic.toml");
    let preset = presets.get("heavy").expect("preset heavy");
    let mut world = if window {
        let w = Some(TrafficWindow::default());
        World::with_window(&map, &preset, 1, TrafficParams::default(), w).expect("window")
    } else {
        World::new(&map, &preset, 1)
    };
    let mut ego = digest::start_ego(&map);
    for _ in 0..warmup {
        digest::advance_start_ego(&map, &mut ego);
        world.step(DT_S, Some(&ego)).expect("step");
    }
    (map, world, ego)
}

/// `steps` steps of `world` with the synthetic ego moving on; the region callgrind counts.
#[inline(never)]
fn measured_steps(map: &Map, world: &mut World, ego: &mut Ego, steps: usize) {
    for _ in 0..steps {
        digest::advance_start_ego(map, ego);
        world.step(DT_S, Some(black_box(&*ego))).expect("step");
    }
}

/// The plain run: wall time per step, vehicles per step, final-state digest.
fn plain(warmup: usize, steps: usize, window: bool) {
    let (map, mut world, mut ego) = warmed_world(warmup, window);
    let updates0 = world.stats().vehicle_updates;
    let t0 = Instant::now();
    measured_steps(&map, &mut world, &mut ego, steps);
    let wall_s = t0.elapsed().as_secs_f64();
    let updates = world.stats().vehicle_updates - updates0;
    let mut h = digest::Fnv::new();
    digest::hash_state(&world, &mut h);
    digest::hash_stats(&world, &mut h);
    println!(
        "map_a heavy seed 1{}, warm-up {warmup} steps, {steps} measured steps of {DT_S} s: \
         {:.1} µs per step, {:.1} vehicles per step, {:.1} ns per vehicle update, \
         final-state digest {:016x}",
        if window { ", traffic window" } else { "" },
        wall_s * 1e6 / steps as f64,
        updates as f64 / steps as f64,
        wall_s * 1e9 / updates.max(1) as f64,
        h.finish()
    );
}

/// Criterion: 100 steps from the warmed-up state (cloned for every batch).
fn bench_steps(c: &mut Criterion) {
    let (map, world, ego) = warmed_world(600, false);
    c.bench_function("world_map_a_heavy_100_steps", |b| {
        b.iter_batched(
            || (world.clone(), ego),
            |(mut w, mut e)| {
                measured_steps(&map, &mut w, &mut e, 100);
                w
            },
            BatchSize::LargeInput,
        )
    });
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let window = args.iter().any(|a| a == "--window");
    args.retain(|a| a != "--window");
    if let Some(i) = args.iter().position(|a| a == "--plain") {
        let num = |k: usize, default: usize| {
            args.get(i + k).map_or(default, |s| {
                s.parse()
                    .expect("--plain [WARMUP] [STEPS] [--window]: integers")
            })
        };
        plain(num(1, 600), num(2, 1000), window);
        return;
    }
    let mut c = Criterion::default().configure_from_args();
    bench_steps(&mut c);
    c.final_summary();
    plain(600, 1000, false);
}
