//! Trajectory digests of the world alone: FNV-1a (64 bit) over the bits of every traffic
//! vehicle's state (id, lane, lane change, s, v, a) after every step. Used to prove that a change
//! leaves existing maps and presets bit-identical (`tests/no_behaviour_change.rs`, and
//! `cargo run --release -p multicruise-world --example world_digest` to print them).

use std::path::{Path, PathBuf};

use multicruise_world::{Ego, Map, TrafficPresets, World};

/// FNV-1a, 64 bit.
pub struct Fnv(u64);

impl Fnv {
    pub fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    pub fn u64(&mut self, x: u64) {
        for b in x.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    pub fn f64(&mut self, x: f64) {
        self.u64(x.to_bits());
    }
    pub fn finish(&self) -> u64 {
        self.0
    }
}

/// The shipped maps (`maps/*.toml` but `traffic.toml`), sorted by file name.
pub fn shipped_maps(maps_dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(maps_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml") && p.is_file())
        .filter(|p| p.file_name().is_some_and(|n| n != "traffic.toml"))
        .collect();
    v.sort();
    v
}

/// The synthetic ego of the world tests at the map's start: a 4.9 m × 1.84 m car at the start's
/// lane, position and speed.
pub fn start_ego(map: &Map) -> Ego {
    Ego {
        s_m: map.ego_start.s_m,
        v_mps: map.ego_start.speed_mps,
        a_mps2: 0.0,
        lane: map.ego_start.lane,
        target_lane: None,
        length_m: 4.9,
        width_m: 1.84,
    }
}

/// Moves the synthetic ego of [`start_ego`] on by one step of 0.1 s: 0.8 × the speed limit, in
/// its lane while that exists (else lane 0), ignoring traffic, stopping 1 cm before the end.
pub fn advance_start_ego(map: &Map, ego: &mut Ego) {
    let limit = map.road_at(ego.s_m).speed_limit_mps;
    ego.v_mps = 0.8 * limit;
    ego.s_m = (ego.s_m + ego.v_mps * 0.1).min(map.length_m() - 0.01);
    if !map.lane_exists(ego.lane, ego.s_m) {
        ego.lane = 0;
    }
}

/// Feeds the world's state now into `h`: the vehicle count, then per vehicle in id order its
/// id, lanes, s, v, a and lateral position (bits).
pub fn hash_state(w: &World, h: &mut Fnv) {
    h.u64(w.vehicle_count() as u64);
    for v in w.vehicles() {
        h.u64(u64::from(v.id.0));
        h.u64(u64::from(v.lane) | (v.from_lane.map_or(0xff, u64::from) << 8));
        h.f64(v.s_m);
        h.f64(v.v_mps);
        h.f64(v.a_mps2);
        h.f64(v.lateral_m);
    }
}

/// Feeds the world's counters (spawned, removed, lane changes) into `h`.
pub fn hash_stats(w: &World, h: &mut Fnv) {
    let st = w.stats();
    h.u64(st.spawned);
    h.u64(st.removed);
    h.u64(st.lane_changes);
}

/// Digest of `steps` steps of 0.1 s of `map` with `preset` and `seed`; with `with_ego`, a
/// synthetic ego in its start lane at 0.8 × the speed limit is handed in every step (it ignores
/// traffic: the digest only exercises the world's code paths around an ego).
pub fn digest_run(
    map: &Map,
    presets: &TrafficPresets,
    preset: &str,
    seed: u64,
    steps: usize,
    with_ego: bool,
) -> u64 {
    let preset = presets.get(preset).unwrap();
    let mut w = World::new(map, &preset, seed);
    let mut h = Fnv::new();
    let mut ego = start_ego(map);
    for _ in 0..steps {
        if with_ego {
            advance_start_ego(map, &mut ego);
            w.step(0.1, Some(&ego)).unwrap();
        } else {
            w.step(0.1, None).unwrap();
        }
        hash_state(&w, &mut h);
    }
    hash_stats(&w, &mut h);
    h.finish()
}

/// Every case of the comparison: (map stem, preset, seed, with ego).
pub fn cases(maps_dir: &Path) -> Vec<(String, PathBuf, &'static str, u64, bool)> {
    let mut out = Vec::new();
    for p in shipped_maps(maps_dir) {
        let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
        for preset in ["moderate", "heavy"] {
            for (seed, ego) in [(1, false), (2, true)] {
                out.push((stem.clone(), p.clone(), preset, seed, ego));
            }
        }
    }
    out
}
