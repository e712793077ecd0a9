//! The traffic window (`World::with_window`): determinism, no overlap where vehicles are placed,
//! the density inside the window against the whole-route world's, off ≡ the world without it,
//! bad extents rejected.

mod common;

use std::collections::HashSet;
use std::path::PathBuf;

use multicruise_world::{
    Ego, Map, TrafficParams, TrafficPresets, TrafficWindow, World, WorldError,
};

const DT: f64 = 0.1;

fn maps_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps")
}

fn presets() -> TrafficPresets {
    TrafficPresets::load(maps_dir().join("traffic.toml")).unwrap()
}

fn map(stem: &str) -> Map {
    Map::load(maps_dir().join(format!("{stem}.toml"))).unwrap()
}

fn world(map: &Map, preset: &str, seed: u64, window: Option<TrafficWindow>) -> World {
    let p = presets().get(preset).unwrap();
    World::with_window(map, &p, seed, TrafficParams::default(), window).unwrap()
}

/// A synthetic ego as in `common::digest`: its start lane (lane 0 where that lane ends), at
/// `factor` × the speed limit, ignoring traffic.
struct SyntheticEgo {
    ego: Ego,
    factor: f64,
}

impl SyntheticEgo {
    fn new(map: &Map, factor: f64) -> Self {
        Self {
            ego: common::digest::start_ego(map),
            factor,
        }
    }

    fn advance(&mut self, map: &Map) -> Ego {
        let e = &mut self.ego;
        e.v_mps = self.factor * map.road_at(e.s_m).speed_limit_mps;
        e.s_m = (e.s_m + e.v_mps * DT).min(map.length_m() - 0.01);
        if !map.lane_exists(e.lane, e.s_m) {
            e.lane = 0;
        }
        *e
    }
}

/// Every vehicle's state bits after every step.
fn trajectory_digest(w: &mut World, map: &Map, steps: usize) -> u64 {
    let mut ego = SyntheticEgo::new(map, 0.8);
    let mut h = common::digest::Fnv::new();
    for _ in 0..steps {
        let e = ego.advance(map);
        w.step(DT, Some(&e)).unwrap();
        h.u64(w.vehicle_count() as u64);
        for v in w.vehicles() {
            h.u64(u64::from(v.id.0));
            h.u64(u64::from(v.lane));
            h.f64(v.s_m);
            h.f64(v.v_mps);
            h.f64(v.a_mps2);
        }
    }
    h.finish()
}

#[test]
fn windowed_worlds_with_the_same_seed_are_bit_identical() {
    let m = map("map_a");
    let win = Some(TrafficWindow::default());
    let a = trajectory_digest(&mut world(&m, "heavy", 5, win), &m, 1500);
    let b = trajectory_digest(&mut world(&m, "heavy", 5, win), &m, 1500);
    assert_eq!(a, b);
    let c = trajectory_digest(&mut world(&m, "heavy", 6, win), &m, 1500);
    assert_ne!(a, c, "another seed gives other traffic");
}

#[test]
fn window_off_is_the_world_without_a_window() {
    let m = map("map_b");
    let p = presets().get("heavy").unwrap();
    let mut plain = World::new(&m, &p, 3);
    let mut off = world(&m, "heavy", 3, None);
    assert_eq!(off.traffic_window(), None);
    assert_eq!(
        trajectory_digest(&mut plain, &m, 1000),
        trajectory_digest(&mut off, &m, 1000)
    );
    assert_eq!(plain.stats(), off.stats());
}

/// Whether the boxes of vehicles `a` and `b` overlap (same lane or one changing into the other's
/// lane: both lanes of a changing vehicle count).
fn overlapping(
    a: &multicruise_world::traffic::VehicleView,
    b: &multicruise_world::traffic::VehicleView,
) -> bool {
    let lanes = |v: &multicruise_world::traffic::VehicleView| [Some(v.lane), v.from_lane];
    let share = lanes(a)
        .iter()
        .flatten()
        .any(|l| lanes(b).iter().flatten().any(|m| m == l));
    share && a.s_m > b.s_m - b.length_m && b.s_m > a.s_m - a.length_m
}

#[test]
fn vehicles_placed_at_the_edges_never_overlap_anyone_and_stay_in_the_window() {
    // Map B (arterial with signals, ramps, highway) with the ego slower and faster than traffic,
    // so that both edges place vehicles. (The synthetic ego ignores traffic, so it can force
    // crashes later on, with or without the window; what is checked is each placement.)
    // Also a map with a stopped scripted car (5500 m, outside the window at the start), which
    // must be simulated at every step and never removed.
    for (stem, factor, seed) in [
        ("map_b", 0.6, 1),
        ("map_b", 1.15, 2),
        ("disturbed/highway_incident", 1.0, 3),
    ] {
        let m = map(stem);
        let scripted = m.scripted.len();
        let mut w = world(&m, "heavy", seed, Some(TrafficWindow::default()));
        let mut ego = SyntheticEgo::new(&m, factor);
        let mut known: HashSet<u32> = w.vehicles().map(|v| v.id.0).collect();
        let mut placed = 0;
        for _ in 0..2500 {
            let e = ego.advance(&m);
            w.step(DT, Some(&e)).unwrap();
            let (lo, hi) = w.simulated_range_m();
            let all: Vec<_> = w.vehicles().collect();
            assert_eq!(
                all.iter().filter(|v| v.scripted).count(),
                scripted,
                "{stem}: a scripted vehicle is missing at t = {}",
                w.time_s()
            );
            for v in &all {
                assert!(
                    v.scripted || (lo..=hi).contains(&v.s_m),
                    "{stem}: vehicle {v:?} outside [{lo}, {hi}] at t = {}",
                    w.time_s()
                );
                if known.insert(v.id.0) {
                    placed += 1;
                    for o in all.iter().filter(|o| o.id != v.id) {
                        assert!(!overlapping(v, o), "new {v:?} overlaps {o:?}");
                    }
                    let lanes = [Some(v.lane), v.from_lane];
                    let ego_lane = lanes.iter().flatten().any(|&l| l == e.lane);
                    assert!(
                        !(ego_lane && v.s_m > e.s_m - e.length_m && e.s_m > v.s_m - v.length_m),
                        "new {v:?} overlaps the ego {e:?}"
                    );
                }
            }
        }
        assert!(
            placed > 20,
            "factor {factor}: only {placed} vehicles placed"
        );
    }
}

/// Mean vehicles per km per lane over the window around the ego, sampled every second for
/// `steps` steps: Σ lanes (vehicles with front in the window) / Σ lanes (lane length there).
fn mean_density_per_km_lane(w: &mut World, m: &Map, factor: f64, steps: usize) -> f64 {
    let win = TrafficWindow::default();
    let mut ego = SyntheticEgo::new(m, factor);
    let (mut vehicles, mut lane_km) = (0.0, 0.0);
    for k in 0..steps {
        let e = ego.advance(m);
        w.step(DT, Some(&e)).unwrap();
        if k % 10 != 9 {
            continue;
        }
        let (lo, hi) = (e.s_m - win.behind_m, e.s_m + win.ahead_m);
        for lane in 0..m.max_lanes() {
            vehicles += w.count_in(lane, lo, hi) as f64;
            for iv in m.lane_intervals(lane) {
                lane_km += (iv.end_m.min(hi) - iv.start_m.max(lo)).max(0.0) / 1000.0;
            }
        }
    }
    vehicles / lane_km
}

/// Tolerance of the density inside the window against the whole-route world's (relative).
const DENSITY_TOLERANCE: f64 = 0.10;

#[test]
fn density_inside_the_window_stays_near_the_whole_route_worlds() {
    // Map A heavy, 300 s, the ego at 0.8 × and 1.0 × the limit.
    let m = map("map_a");
    for factor in [0.8, 1.0] {
        let full = mean_density_per_km_lane(&mut world(&m, "heavy", 1, None), &m, factor, 3000);
        let windowed = mean_density_per_km_lane(
            &mut world(&m, "heavy", 1, Some(TrafficWindow::default())),
            &m,
            factor,
            3000,
        );
        let rel = windowed / full - 1.0;
        eprintln!(
            "factor {factor}: whole route {full:.2}/km/lane, window {windowed:.2}/km/lane ({:+.1} %)",
            100.0 * rel
        );
        assert!(
            rel.abs() <= DENSITY_TOLERANCE,
            "factor {factor}: {windowed:.2} vs {full:.2} vehicles/km/lane"
        );
    }
}

#[test]
fn the_window_simulates_fewer_vehicles() {
    let m = map("map_a");
    let mut full = world(&m, "heavy", 1, None);
    let mut windowed = world(&m, "heavy", 1, Some(TrafficWindow::default()));
    trajectory_digest(&mut full, &m, 600);
    trajectory_digest(&mut windowed, &m, 600);
    let (f, w) = (
        full.stats().vehicle_updates,
        windowed.stats().vehicle_updates,
    );
    assert!(w * 4 < f, "vehicle updates: window {w}, whole route {f}");
}

#[test]
fn bad_window_extents_are_a_clear_error() {
    let m = map("map_a");
    let p = presets().get("heavy").unwrap();
    for (ahead_m, behind_m) in [
        (-1.0, 500.0),
        (f64::NAN, 500.0),
        (1000.0, f64::INFINITY),
        (0.0, 1.0),
    ] {
        let err = World::with_window(
            &m,
            &p,
            1,
            TrafficParams::default(),
            Some(TrafficWindow {
                ahead_m,
                behind_m,
                ..TrafficWindow::default()
            }),
        )
        .unwrap_err();
        assert!(matches!(err, WorldError::BadWindow { .. }), "{err}");
        let text = err.to_string();
        assert!(
            text.contains("traffic window") && text.contains("allowed"),
            "{text}"
        );
    }
}
