//! MCAP bytes per simulated hour per recording level, and the zstd level / chunk size choice.
//!
//! `nice cargo bench -p multicruise --bench mcap_levels [-- MAP.toml:TRAFFIC ...]`
//! (default: maps/map_a.toml:heavy and maps/simple.toml:moderate, run from the workspace root).
//!
//! Part 1 runs each map once per [`RecordLevel`] (real FMU, real world, real recorder) and prints
//! the file size, MB per simulated hour and the run's wall time. Part 2 rewrites the `default`
//! recording of the first map with other zstd levels and chunk-size caps, keeping a chunk boundary
//! at every simulated second as the recorder does, and prints size and encoding time side by side.
//! Nothing is asserted: these are measurements, compared as ratios within one run.
//!
//! Measured 2026-12-15 on the shared 2-core machine, seed 1, multicruise protocol (file size on
//! disk per simulated hour; the run's wall time is noisy there):
//!
//! | run | before (one level, zstd default) | minimal | default | full |
//! |---|---:|---:|---:|---:|
//! | map_a heavy (896.8 s, fails at the exit) | 184.28 MB/h (45.91 MB) | 2.10 | 4.94 | 149.63 |
//! | simple (51.9 s) | 56.72 MB/h (0.82 MB) | 4.00 | 6.11 | 41.33 |
//!
//! "before" is main 0046d15's binary (`multicruise run … --out DIR`, sizes by
//! `tests/scripts/mcap_sizes.py DIR/run.mcap`). On a 52 s run the fixed part (schemas, the
//! official scene schema is 21 kB, and one chunk per simulated second) weighs more per hour.
//! zstd on the default recording of map_a: level 1 5.23, 3 5.14, 6 4.97, 9 4.94, 12/15 4.93,
//! 19 4.75 MB/h, encoding 0.06, 0.04, 0.07, 0.13, 0.20/0.16, 3.3 s; chunk caps of 768 KiB, 4 MiB
//! or none give the same size (a simulated second of `default` is far below 768 KiB).

use std::path::{Path, PathBuf};
use std::time::Instant;

use multicruise::recorder::{CHUNK_PERIOD_NS, write_options_with};
use multicruise::scenario::{ScenarioSpec, run_scenario};
use multicruise::sim::CoSimParams;
use multicruise::sim::params::RecordLevel;

fn spec(map: &Path, traffic: &str, level: RecordLevel, out: PathBuf) -> ScenarioSpec {
    ScenarioSpec {
        map: map.to_owned(),
        traffic_presets: map.parent().unwrap().join("traffic.toml"),
        traffic: traffic.to_owned(),
        protocol: multicruise_planner::Protocol::MultiCruise,
        seed: 1,
        lead_amplitude_mps: None,
        traffic_window: None,
        fmu: multicruise::fmu::locate::bundled_fmu().expect("bundled FMU (scripts/package-fmu)"),
        fmu_map: None,
        backend: multicruise::fmu::Backend::Native,
        fuel_table: None,
        planner_params: None,
        cosim: CoSimParams {
            record: level,
            ..CoSimParams::default()
        },
        out,
    }
}

/// Rewrites `src` with zstd `level` and chunk cap `chunk`, a chunk boundary every simulated second.
fn rewrite(src: &[u8], level: u32, chunk: Option<u64>) -> (usize, f64) {
    let start = Instant::now();
    let mut out = std::io::Cursor::new(Vec::new());
    {
        let mut w = write_options_with(level, chunk).create(&mut out).unwrap();
        let mut second = 0;
        for m in mcap::MessageStream::new(src).unwrap() {
            let m = m.unwrap();
            if m.log_time / CHUNK_PERIOD_NS != second {
                second = m.log_time / CHUNK_PERIOD_NS;
                w.flush().unwrap();
            }
            w.write(&m).unwrap();
        }
        w.finish().unwrap();
    }
    (out.into_inner().len(), start.elapsed().as_secs_f64())
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a.contains(':'))
        .collect();
    let runs = if args.is_empty() {
        vec![
            "maps/map_a.toml:heavy".to_owned(),
            "maps/simple.toml:moderate".to_owned(),
        ]
    } else {
        args
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_owned();
    let dir = tempfile::tempdir().unwrap();
    let mut first_default: Option<(Vec<u8>, f64)> = None;
    println!("| map | traffic | level | simulated s | MCAP MB | MB per simulated h | run wall s |");
    println!("|---|---|---|---:|---:|---:|---:|");
    for (i, run) in runs.iter().enumerate() {
        let (map, traffic) = run.split_once(':').unwrap();
        for level in RecordLevel::ALL {
            let out = dir.path().join(format!("{i}-{level}"));
            let start = Instant::now();
            let s = run_scenario(
                &spec(&root.join(map), traffic, level, out.clone()),
                &mut |_, _| {},
            )
            .unwrap_or_else(|e| panic!("{run}: {e}"));
            let wall_s = start.elapsed().as_secs_f64();
            let bytes = std::fs::read(out.join("run.mcap")).unwrap();
            let mb = bytes.len() as f64 / 1e6;
            println!(
                "| {map} | {traffic} | {level} | {:.1} | {mb:.2} | {:.2} | {wall_s:.2} |",
                s.sim_time_s,
                mb * 3600.0 / s.sim_time_s
            );
            if level == RecordLevel::Default && first_default.is_none() {
                first_default = Some((bytes, s.sim_time_s));
            }
        }
    }
    let (src, sim_s) = first_default.unwrap();
    println!(
        "\nzstd level and chunk cap, rewriting the `default` recording of {}:",
        runs[0]
    );
    println!("| zstd level | chunk cap | MB per simulated h | encode s |");
    println!("|---:|---:|---:|---:|");
    let caps = [
        (Some(768 * 1024), "768 KiB"),
        (Some(4 << 20), "4 MiB"),
        (None, "none"),
    ];
    for level in [1, 3, 6, 9, 12, 15, 19] {
        for (cap, cap_name) in if level == 19 { &caps[..] } else { &caps[1..2] } {
            let (n, secs) = rewrite(&src, level, *cap);
            println!(
                "| {level} | {cap_name} | {:.2} | {secs:.2} |",
                n as f64 / 1e6 * 3600.0 / sim_s
            );
        }
    }
}
