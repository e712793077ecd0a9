//! Prints the trajectory digest of the world alone for every shipped map × {moderate, heavy} ×
//! {seed 1 without ego, seed 2 with a synthetic ego}, `STEPS` steps of 0.1 s (default 3000).
//! With `--disturbed`: instead every map of `maps/` and `maps/disturbed/` × the presets
//! {moderate_disturbed, heavy_disturbed, stop_and_go} (driver noise, power-limited trucks, ramp
//! merging, original-IDM drivers; the disturbed maps add scripted disturbances and lane
//! slowdowns) × the same two seeds, for comparing a refactor's digests with the code before it.
//! `cargo run --release -p multicruise-world --example world_digest [STEPS] [--disturbed]`

#[path = "../tests/common/digest.rs"]
#[allow(dead_code)]
mod digest;

use std::path::PathBuf;

use multicruise_world::{Map, TrafficPresets};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let disturbed = args.iter().any(|a| a == "--disturbed");
    let steps: usize = args
        .iter()
        .find(|a| *a != "--disturbed")
        .map_or(3000, |s| s.parse().expect("STEPS"));
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps");
    let presets = TrafficPresets::load(dir.join("traffic.toml")).unwrap();
    let cases = if disturbed {
        let mut maps = digest::shipped_maps(&dir);
        maps.extend(digest::shipped_maps(&dir.join("disturbed")));
        let mut out = Vec::new();
        for p in maps {
            let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
            for preset in ["moderate_disturbed", "heavy_disturbed", "stop_and_go"] {
                for (seed, ego) in [(1, false), (2, true)] {
                    out.push((stem.clone(), p.clone(), preset, seed, ego));
                }
            }
        }
        out
    } else {
        digest::cases(&dir)
    };
    for (stem, path, preset, seed, ego) in cases {
        let map = Map::load(&path).unwrap();
        let d = digest::digest_run(&map, &presets, preset, seed, steps, ego);
        println!("{stem} {preset} {seed} {ego} {steps} {d:016x}");
    }
}
