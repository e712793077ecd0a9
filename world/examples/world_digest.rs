//! Prints the trajectory digest of the world alone for every shipped map × {moderate, heavy} ×
//! {seed 1 without ego, seed 2 with a synthetic ego}, `STEPS` steps of 0.1 s (default 3000).
//! `cargo run --release -p multicruise-world --example world_digest [STEPS]`

#[path = "../tests/common/digest.rs"]
#[allow(dead_code)]
mod digest;

use std::path::PathBuf;

use multicruise_world::{Map, TrafficPresets};

fn main() {
    let steps: usize = std::env::args()
        .nth(1)
        .map_or(3000, |s| s.parse().expect("STEPS"));
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps");
    let presets = TrafficPresets::load(dir.join("traffic.toml")).unwrap();
    for (stem, path, preset, seed, ego) in digest::cases(&dir) {
        let map = Map::load(&path).unwrap();
        let d = digest::digest_run(&map, &presets, preset, seed, steps, ego);
        println!("{stem} {preset} {seed} {ego} {steps} {d:016x}");
    }
}
