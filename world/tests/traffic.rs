//! Behaviour of the traffic: safety, density, signals, lane changes, the ego, determinism.

use std::path::PathBuf;

use multicruise_world::units::kmh_to_mps;
use multicruise_world::{Ego, Map, SpawnSpec, TrafficPreset, TrafficPresets, VehicleKind, World};

const DT: f64 = 0.1;

fn presets() -> TrafficPresets {
    TrafficPresets::load(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps/traffic.toml"))
        .unwrap()
}

fn highway(length_m: f64, lanes: u8, limit_kmh: f64, background: bool) -> Map {
    let text = format!(
        "name = \"hw\"\nbackground_traffic = {background}\n[ego]\nstart_s_m = 0\n[[segment]]\nkind = \"highway\"\nlength_m = {length_m}\nlanes = {lanes}\nspeed_limit_kmh = {limit_kmh}\n"
    );
    Map::from_toml_str(&text, "hw.toml").unwrap()
}

fn car(lane: u8, s_m: f64, v_mps: f64) -> SpawnSpec {
    SpawnSpec {
        lane,
        s_m,
        v_mps,
        kind: VehicleKind::Car,
        desired_speed_factor: 1.0,
    }
}

/// Any two traffic boxes overlapping (sweep over vehicles sorted by position).
fn any_overlap(w: &World) -> Option<String> {
    let mut boxes: Vec<_> = w.bounding_boxes().collect();
    boxes.sort_by(|a, b| a.1.s_min_m.total_cmp(&b.1.s_min_m));
    for i in 0..boxes.len() {
        for j in i + 1..boxes.len() {
            if boxes[j].1.s_min_m >= boxes[i].1.s_max_m {
                break;
            }
            if boxes[i].1.overlaps(&boxes[j].1) {
                return Some(format!(
                    "{:?} and {:?} at t = {}",
                    boxes[i],
                    boxes[j],
                    w.time_s()
                ));
            }
        }
    }
    None
}

#[test]
fn heavy_traffic_300_s_has_no_collision_and_keeps_density() {
    let map = highway(4000.0, 3, 105.0, true);
    let heavy = presets().get("heavy").unwrap();
    let mut w = World::new(&map, &heavy, 11);
    let start = w.vehicle_count();
    // initial population at the preset density (50 m per vehicle per lane)
    assert!(
        (start as f64 - 3.0 * 4000.0 / 50.0).abs() < 0.15 * 240.0,
        "initial {start}"
    );
    let mut min_gap = f64::INFINITY;
    for k in 0..3000 {
        w.step(DT, None).unwrap();
        if let Some(g) = w.min_traffic_gap_m() {
            min_gap = min_gap.min(g);
        }
        if k % 50 == 0
            && let Some(o) = any_overlap(&w)
        {
            panic!("overlap: {o}");
        }
    }
    assert!(min_gap > 0.0, "min gap {min_gap} m");
    let st = w.stats();
    assert!(
        st.lane_changes > 20,
        "lane changes happen: {}",
        st.lane_changes
    );
    assert!(
        st.removed > 100 && st.spawned > start as u64 + 100,
        "inflow and outflow: {st:?}"
    );
    // density held by inflow: count on the middle of the road, all lanes
    for lane in 0..3 {
        let n = w.count_in(lane, 500.0, 3500.0) as f64;
        let expected = 3000.0 / 50.0;
        assert!(
            (n - expected).abs() < 0.3 * expected,
            "lane {lane}: {n} vehicles, expected about {expected}"
        );
    }
}

#[test]
fn routes_with_ramps_signals_and_exits_run_without_collisions() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps");
    let heavy = presets().get("heavy").unwrap();
    for name in ["map_a", "map_c"] {
        let map = Map::load(dir.join(format!("{name}.toml"))).unwrap();
        let mut w = World::new(&map, &heavy, 3);
        for k in 0..1200 {
            w.step(DT, None).unwrap();
            let g = w.min_traffic_gap_m().unwrap();
            assert!(g > 0.0, "{name}: gap {g} m at t = {}", w.time_s());
            if k % 100 == 0 {
                assert!(any_overlap(&w).is_none(), "{name}: {:?}", any_overlap(&w));
            }
        }
        // nobody is on a lane the road does not have
        for v in w.vehicles() {
            assert!(
                map.lane_exists(v.lane, v.s_m.min(map.length_m() - 0.01)),
                "{name}: {v:?}"
            );
        }
    }
}

#[test]
fn vehicles_stop_at_red_and_go_on_green() {
    // Red for the first 40 s (offset 40 in a 70 s cycle: green 40–66, yellow 66–70).
    let text = r#"
name = "sig"
[ego]
start_s_m = 0
[[segment]]
kind = "arterial"
length_m = 1500
lanes = 1
speed_limit_kmh = 50
[[segment.signal]]
stop_line_m = 600
cycle_s = 70
green_s = 26
yellow_s = 4
offset_s = 40
"#;
    let map = Map::from_toml_str(text, "sig.toml").unwrap();
    let mut w = World::new(&map, &TrafficPreset::none(), 1);
    for (i, s) in [400.0, 300.0, 200.0].into_iter().enumerate() {
        w.spawn(car(0, s, kmh_to_mps(50.0) - i as f64)).unwrap();
    }
    let line = 600.0;
    for _ in 0..390 {
        w.step(DT, None).unwrap();
        for v in w.vehicles() {
            assert!(v.s_m <= line, "crossed on red: {v:?} at t = {}", w.time_s());
        }
    }
    let stopped: Vec<_> = w.vehicles().filter(|v| v.v_mps < 0.1).collect();
    assert_eq!(
        stopped.len(),
        3,
        "a queue of three: {:?}",
        w.vehicles().collect::<Vec<_>>()
    );
    let first = w.vehicles().map(|v| v.s_m).fold(f64::MIN, f64::max);
    assert!(
        first > line - 4.0,
        "first stops at the line, front at {first}"
    );
    for _ in 0..300 {
        w.step(DT, None).unwrap();
    }
    assert!(w.vehicles().all(|v| v.s_m > line), "all went on green");
}

#[test]
fn mobil_overtakes_a_slow_leader_and_keeps_right_afterwards() {
    let map = highway(3000.0, 3, 105.0, false);
    let mut w = World::new(&map, &TrafficPreset::none(), 1);
    let fast = w.spawn(car(0, 100.0, 25.0)).unwrap();
    w.spawn(SpawnSpec {
        desired_speed_factor: 0.5,
        ..car(0, 180.0, 14.0)
    })
    .unwrap();
    let mut went_left = false;
    for _ in 0..1200 {
        w.step(DT, None).unwrap();
        let me = w.vehicles().find(|v| v.id == fast).unwrap();
        if me.lane == 1 {
            went_left = true;
        }
        if went_left && me.lane == 0 && me.from_lane.is_none() {
            let slow = w.vehicles().find(|v| v.id != fast).unwrap();
            assert!(me.s_m > slow.s_m, "returns right only after passing");
            return;
        }
    }
    panic!("went left: {went_left}; never came back right");
}

#[test]
fn keep_right_moves_a_lone_car_to_the_right_lane() {
    let map = highway(3000.0, 3, 105.0, false);
    let mut w = World::new(&map, &TrafficPreset::none(), 1);
    let id = w.spawn(car(2, 100.0, 25.0)).unwrap();
    for _ in 0..200 {
        w.step(DT, None).unwrap();
    }
    let v = w.vehicles().find(|v| v.id == id).unwrap();
    assert_eq!((v.lane, v.from_lane), (0, None), "{v:?}");
}

#[test]
fn mobil_safety_blocks_a_change_in_front_of_a_fast_follower() {
    let map = highway(3000.0, 2, 105.0, false);
    let setup = |with_follower: bool| {
        let mut w = World::new(&map, &TrafficPreset::none(), 1);
        let me = w.spawn(car(0, 500.0, 25.0)).unwrap();
        w.spawn(SpawnSpec {
            desired_speed_factor: 0.5,
            ..car(0, 545.0, 12.0)
        })
        .unwrap();
        if with_follower {
            // 6 m behind our rear in the target lane, 8 m/s faster
            w.spawn(car(1, 489.5, 33.0)).unwrap();
        }
        w.step(DT, None).unwrap();
        w.vehicles().find(|v| v.id == me).unwrap()
    };
    assert_eq!(
        setup(false).lane,
        1,
        "the incentive alone triggers the change"
    );
    assert_eq!(setup(true).lane, 0, "the safety criterion blocks it");
}

#[test]
fn traffic_follows_and_yields_to_the_ego() {
    // one lane, so that the car cannot pass
    let map = highway(2000.0, 1, 105.0, false);
    let mut w = World::new(&map, &TrafficPreset::none(), 1);
    // ego stopped; a car approaches from behind and must stop behind it
    let ego = Ego {
        s_m: 800.0,
        v_mps: 0.0,
        a_mps2: 0.0,
        lane: 0,
        target_lane: None,
        length_m: 4.9,
        width_m: 1.84,
    };
    let id = w.spawn(car(0, 500.0, 20.0)).unwrap();
    for _ in 0..600 {
        w.step(DT, Some(&ego)).unwrap();
        let v = w.vehicles().find(|v| v.id == id).unwrap();
        assert!(v.s_m < ego.rear_m(), "ran into the ego: {v:?}");
    }
    let v = w.vehicles().find(|v| v.id == id).unwrap();
    assert!(
        v.v_mps < 0.1 && ego.rear_m() - v.s_m < 4.0,
        "queued behind the ego: {v:?}"
    );
    // the ego's neighbours queries see it
    let behind = w.behind(0, ego.s_m, ego.length_m, 150.0);
    assert_eq!(behind.first().map(|n| n.id), Some(id));
    assert!(behind[0].gap_m > 0.0 && behind[0].gap_m < 4.0);
}

#[test]
fn traffic_does_not_cut_in_front_of_the_ego_unsafely() {
    let map = highway(3000.0, 2, 105.0, false);
    let mut w = World::new(&map, &TrafficPreset::none(), 1);
    let me = w.spawn(car(0, 500.0, 25.0)).unwrap();
    w.spawn(SpawnSpec {
        desired_speed_factor: 0.5,
        ..car(0, 545.0, 12.0)
    })
    .unwrap();
    // ego fast, just behind in lane 1
    let ego = Ego {
        s_m: 490.0,
        v_mps: 33.0,
        a_mps2: 0.0,
        lane: 1,
        target_lane: None,
        length_m: 4.9,
        width_m: 1.84,
    };
    w.step(DT, Some(&ego)).unwrap();
    assert_eq!(w.vehicles().find(|v| v.id == me).unwrap().lane, 0);
}

fn history(seed: u64, steps: usize) -> Vec<u64> {
    let map = highway(3000.0, 3, 105.0, true);
    let heavy = presets().get("heavy").unwrap();
    let mut w = World::new(&map, &heavy, seed);
    let mut out = Vec::new();
    for k in 0..steps {
        let ego = Ego {
            s_m: 1000.0 + 20.0 * k as f64 * DT,
            v_mps: 20.0,
            a_mps2: 0.0,
            lane: 1,
            target_lane: None,
            length_m: 4.9,
            width_m: 1.84,
        };
        w.step(DT, Some(&ego)).unwrap();
        for v in w.vehicles() {
            out.extend([
                u64::from(v.id.0),
                v.s_m.to_bits(),
                v.v_mps.to_bits(),
                v.lateral_m.to_bits(),
                u64::from(v.lane),
            ]);
        }
    }
    out
}

#[test]
fn same_seed_is_bit_identical_and_another_seed_differs() {
    let a = history(5, 600);
    let b = history(5, 600);
    let c = history(6, 600);
    assert!(a == b, "same seed, same history");
    assert!(a != c, "different seed, different history");
}

#[test]
fn bad_step_and_ego_are_errors_not_panics() {
    let map = highway(1000.0, 2, 100.0, false);
    let mut w = World::new(&map, &TrafficPreset::none(), 1);
    assert!(
        w.step(0.0, None)
            .unwrap_err()
            .to_string()
            .contains("dt = 0")
    );
    assert!(w.step(f64::NAN, None).is_err());
    let ego = Ego {
        s_m: f64::NAN,
        v_mps: 0.0,
        a_mps2: 0.0,
        lane: 0,
        target_lane: None,
        length_m: 4.9,
        width_m: 1.84,
    };
    assert!(
        w.step(DT, Some(&ego))
            .unwrap_err()
            .to_string()
            .contains("s_m = NaN")
    );
    let ego = Ego {
        s_m: 10.0,
        lane: 5,
        ..ego
    };
    assert!(
        w.step(DT, Some(&ego))
            .unwrap_err()
            .to_string()
            .contains("lane 5")
    );
    assert!(w.spawn(car(3, 10.0, 1.0)).is_err());
}

#[test]
fn the_vehicles_with_a_front_and_the_extremes_are_those_of_every_vehicle() {
    // Heavy traffic with lane changes (a lane drop on Map A): the filtered listing gives the
    // views of `vehicles()` whose front passes the filter, in the same order, and the extremes
    // are the fold over all of them, at every step.
    let map =
        Map::load(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps/map_a.toml")).unwrap();
    let heavy = presets().get("heavy").unwrap();
    let mut w = World::new(&map, &heavy, 3);
    let mut changing_seen = 0;
    for k in 0..300 {
        if k > 0 {
            w.step(DT, None).unwrap();
        }
        let (lo, hi) = (1000.0 + 37.0 * f64::from(k), 1400.0 + 41.0 * f64::from(k));
        let inside = |s: f64| lo < s && s < hi;
        let want: Vec<_> = w.vehicles().filter(|v| inside(v.s_m)).collect();
        let got: Vec<_> = w.vehicles_with_front(inside).collect();
        assert!(!want.is_empty(), "step {k}");
        assert_eq!(got, want, "step {k}");
        changing_seen += got.iter().filter(|v| v.from_lane.is_some()).count();
        let e = w.traffic_extremes();
        let v_min = w.vehicles().map(|v| v.v_mps).fold(f64::INFINITY, f64::min);
        let v_max = w
            .vehicles()
            .map(|v| v.v_mps)
            .fold(f64::NEG_INFINITY, f64::max);
        let len_max = w.vehicles().map(|v| v.length_m).fold(0.0, f64::max);
        assert_eq!(
            (e.v_min_mps.to_bits(), e.v_max_mps.to_bits()),
            (v_min.to_bits(), v_max.to_bits()),
            "step {k}"
        );
        assert_eq!(e.length_max_m.to_bits(), len_max.to_bits(), "step {k}");
    }
    assert!(
        changing_seen > 0,
        "no lane change listed: the test lost its point"
    );
}
