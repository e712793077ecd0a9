//! No behaviour change for what existed before the disturbance models: the world alone on every
//! shipped map × {moderate, heavy} (seed 1 without an ego, seed 2 with a synthetic ego), 1500
//! steps of 0.1 s, must give the same trajectory digest (every vehicle's state bits after every
//! step) as the code before them (commit 0fb4a89). The table was printed by the `world_digest`
//! example run on that commit (`cargo run --release -p multicruise-world --example world_digest
//! 1500` in a worktree of 0fb4a89).

mod common;

use std::path::PathBuf;

use multicruise_world::{Map, TrafficPresets};

const BEFORE: &str = "
map_a moderate 1 false 1500 5640765b473b241e
map_a moderate 2 true 1500 181ed346e4b02e8d
map_a heavy 1 false 1500 701ec78fbf445320
map_a heavy 2 true 1500 41156642e2b0cc1a
map_b moderate 1 false 1500 43b30d480ac48856
map_b moderate 2 true 1500 686fc8308e9c1add
map_b heavy 1 false 1500 ad6a8e7e284e524c
map_b heavy 2 true 1500 a4fc92ae20d80e04
map_c moderate 1 false 1500 7b73771a04a4f8eb
map_c moderate 2 true 1500 2de4cbbdd16ac269
map_c heavy 1 false 1500 afcf78dc6641ebc7
map_c heavy 2 true 1500 83fed5deb345dc12
map_d moderate 1 false 1500 ef4e1117c8faf4b7
map_d moderate 2 true 1500 738686b5efc4e3d7
map_d heavy 1 false 1500 0c7007a1a0b599ed
map_d heavy 2 true 1500 39b7e7d90a9e38a5
map_e moderate 1 false 1500 6295ef64c10dc30b
map_e moderate 2 true 1500 320b8d89f8a42671
map_e heavy 1 false 1500 062e78ceab734ea0
map_e heavy 2 true 1500 c04cfe965be38d9c
map_f moderate 1 false 1500 b47f140c48be1361
map_f moderate 2 true 1500 c6ae4378df6812ac
map_f heavy 1 false 1500 733573de9fc4828d
map_f heavy 2 true 1500 c82d91df937665d0
simple moderate 1 false 1500 a019ad12c226e4c6
simple moderate 2 true 1500 2c319f3b4aedf90b
simple heavy 1 false 1500 a019ad12c226e4c6
simple heavy 2 true 1500 2c319f3b4aedf90b
";

#[test]
fn existing_maps_and_presets_are_bit_identical_to_before_the_disturbance_models() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps");
    let presets = TrafficPresets::load(dir.join("traffic.toml")).unwrap();
    let mut checked = 0;
    for line in BEFORE.lines().filter(|l| !l.trim().is_empty()) {
        let f: Vec<&str> = line.split_whitespace().collect();
        let (stem, preset, seed, ego, steps, want) = (f[0], f[1], f[2], f[3], f[4], f[5]);
        let map = Map::load(dir.join(format!("{stem}.toml"))).unwrap();
        let got = common::digest::digest_run(
            &map,
            &presets,
            preset,
            seed.parse().unwrap(),
            steps.parse().unwrap(),
            ego == "true",
        );
        assert_eq!(
            format!("{got:016x}"),
            want,
            "{stem} {preset} seed {seed} ego {ego}"
        );
        checked += 1;
    }
    // every shipped map is in the table (a new map there must not silently skip the check)
    assert_eq!(checked, common::digest::cases(&dir).len());
}
