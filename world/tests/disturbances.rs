//! The opt-in disturbance models, one test (at least) each: scripted leads with an oscillation
//! or braking events, driver noise and stop-and-go waves, power-limited trucks on grades, lane
//! slowdowns and stopped vehicles, merging from on-ramps into gaps. Each test also runs the
//! same case with the model off, where the effect must be absent.

mod common;

use std::path::PathBuf;

use multicruise_world::traffic::VehicleView;
use multicruise_world::units::kmh_to_mps;
use multicruise_world::{Map, MapError, TrafficPreset, World};

const DT: f64 = 0.1;

fn maps_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps")
}

fn scripted(w: &World) -> Option<VehicleView> {
    w.vehicles().find(|v| v.scripted)
}

/// (t, v, a) of the first scripted vehicle every step for `seconds`.
fn lead_trace(map: &Map, seed: u64, seconds: f64) -> Vec<(f64, f64, f64)> {
    let mut w = World::new(map, &TrafficPreset::none(), seed);
    let mut out = Vec::new();
    while w.time_s() < seconds - 1e-9 {
        w.step(DT, None).unwrap();
        let Some(l) = scripted(&w) else { break };
        out.push((w.time_s(), l.v_mps, l.a_mps2));
    }
    out
}

#[test]
fn braking_event_lead_decelerates_holds_and_recovers_as_scripted() {
    let map = Map::load(maps_dir().join("disturbed/simple_braking.toml")).unwrap();
    let lead = &map.scripted[0];
    let ev = lead.braking[0];
    let multicruise_world::map::BrakingTrigger::AtTime(t0) = ev.trigger else {
        panic!("time trigger expected")
    };
    let v_cruise = lead.schedule.at(0.0);
    let trace = lead_trace(&map, 1, 90.0);
    // steady before the event
    for &(t, v, _) in trace.iter().filter(|x| x.0 < t0) {
        assert!((v - v_cruise).abs() < 1e-9, "t = {t}: v = {v}");
    }
    // braking at the scripted deceleration until the scripted speed
    let t_brake_end = t0 + (v_cruise - ev.to_speed_mps) / ev.decel_mps2;
    let braking: Vec<_> = trace
        .iter()
        .filter(|x| x.0 > t0 + 1.5 * DT && x.0 < t_brake_end - DT)
        .collect();
    assert!(braking.len() > 20);
    for &&(t, _, a) in &braking {
        assert!((a + ev.decel_mps2).abs() < 1e-9, "t = {t}: a = {a}");
    }
    let v_min = trace.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
    assert!((v_min - ev.to_speed_mps).abs() < 1e-6, "v_min = {v_min}");
    // held for hold_s
    let held: Vec<f64> = trace
        .iter()
        .filter(|x| (x.1 - ev.to_speed_mps).abs() < 1e-6)
        .map(|x| x.0)
        .collect();
    let hold = held.last().unwrap() - held.first().unwrap();
    assert!((hold - ev.hold_s).abs() <= 2.0 * DT, "held {hold} s");
    // recovering at the scripted acceleration, back on the cruise speed before the next event
    let t_rec = held.last().unwrap() + 1.5 * DT;
    let t_rec_end = held.last().unwrap() + (v_cruise - ev.to_speed_mps) / ev.recover_accel_mps2;
    for &(t, _, a) in trace.iter().filter(|x| x.0 > t_rec && x.0 < t_rec_end - DT) {
        assert!((a - ev.recover_accel_mps2).abs() < 1e-9, "t = {t}: a = {a}");
    }
    let after = trace.iter().find(|x| x.0 > t_rec_end + 1.0).unwrap();
    assert!((after.1 - v_cruise).abs() < 1e-6, "{after:?}");
    // all three events happen
    let full = lead_trace(&map, 1, 200.0);
    let dips = full
        .windows(2)
        .filter(|w| w[0].1 > ev.to_speed_mps + 1e-6 && w[1].1 <= ev.to_speed_mps + 1e-6)
        .count();
    assert_eq!(dips, lead.braking.len());
}

#[test]
fn braking_event_at_a_position_starts_when_the_front_passes_it() {
    let text = std::fs::read_to_string(maps_dir().join("disturbed/simple_braking.toml"))
        .unwrap()
        .replacen("at_t_s = 40.0", "at_s_m = 1000.0", 1);
    let map = Map::from_toml_str(&text, "pos.toml").unwrap();
    let mut w = World::new(&map, &TrafficPreset::none(), 1);
    let mut first_brake_s = None;
    while w.time_s() < 80.0 {
        w.step(DT, None).unwrap();
        let l = scripted(&w).unwrap();
        if l.a_mps2 < -1.0 && first_brake_s.is_none() {
            first_brake_s = Some(l.s_m);
        }
    }
    let s = first_brake_s.expect("it brakes");
    // the step after its front passed 1000 m (within one step of travel)
    assert!(
        (1000.0..1000.0 + 2.0 * 19.5 * DT).contains(&s),
        "braked at {s} m"
    );
}

fn speed_range(trace: &[(f64, f64, f64)], after_s: f64) -> (f64, f64) {
    let vs = trace.iter().filter(|x| x.0 > after_s).map(|x| x.1);
    let lo = vs.clone().fold(f64::INFINITY, f64::min);
    let hi = vs.fold(f64::NEG_INFINITY, f64::max);
    (lo, hi)
}

#[test]
fn unsteady_lead_oscillates_with_the_amplitude_a_sweep_sets() {
    let map = Map::load(maps_dir().join("disturbed/simple_unsteady.toml")).unwrap();
    let o = map.scripted[0].oscillation.unwrap();
    assert_eq!(map.lead_amplitude_mps(), Some(o.amplitude_mps));
    let v_mean = map.scripted[0].schedule.at(0.0);
    // first-order tracking (time constant 1 s) attenuates a sine of period P by 1/√(1 + (2πτ/P)²)
    let gain = 1.0 / (1.0 + (std::f64::consts::TAU / o.period_s).powi(2)).sqrt();
    for amplitude in [0.0, 2.0, 4.0] {
        let m = map.clone().with_lead_amplitude(amplitude).unwrap();
        let trace = lead_trace(&m, 1, 200.0);
        let (lo, hi) = speed_range(&trace, 2.0 * o.period_s);
        let range = hi - lo;
        assert!(
            (range - 2.0 * amplitude * gain).abs() <= 0.02 * 2.0 * amplitude + 1e-9,
            "amplitude {amplitude}: speeds {lo}–{hi}"
        );
        assert!(
            ((hi + lo) / 2.0 - v_mean).abs() < 0.05 + 1e-9,
            "centred on the schedule"
        );
    }
}

#[test]
fn random_oscillation_is_seeded_and_bounded() {
    let text = std::fs::read_to_string(maps_dir().join("disturbed/simple_unsteady.toml"))
        .unwrap()
        .replace("shape = \"sine\"", "shape = \"random\", seed = 5");
    let map = Map::from_toml_str(&text, "random.toml").unwrap();
    let a = lead_trace(&map, 1, 150.0);
    let b = lead_trace(&map, 1, 150.0);
    let c = lead_trace(&map, 2, 150.0);
    assert_eq!(a, b, "same seed, same trajectory");
    assert_ne!(a, c, "another run seed, another oscillation");
    let (lo, hi) = speed_range(&a, 5.0);
    let v = map.scripted[0].schedule.at(0.0);
    assert!(lo >= v - 2.0 - 1e-9 && hi <= v + 2.0 + 1e-9, "{lo}–{hi}");
    assert!(hi - lo > 1.0, "it moves: {lo}–{hi}");
}

fn invalid_field(text: &str) -> (String, String) {
    match Map::from_toml_str(text, "bad.toml").expect_err("must fail") {
        e @ MapError::Invalid { .. } => {
            let msg = e.to_string();
            let MapError::Invalid { field, .. } = e else {
                unreachable!()
            };
            (field, msg)
        }
        e => panic!("expected a semantic error, got {e}"),
    }
}

#[test]
fn bad_oscillation_and_braking_values_are_located_errors() {
    let unsteady =
        std::fs::read_to_string(maps_dir().join("disturbed/simple_unsteady.toml")).unwrap();
    let braking =
        std::fs::read_to_string(maps_dir().join("disturbed/simple_braking.toml")).unwrap();
    let (f, msg) = invalid_field(&unsteady.replace("amplitude_mps = 2.0", "amplitude_mps = -1.0"));
    assert_eq!(f, "scripted[0].oscillation.amplitude_mps");
    assert!(
        msg.contains("bad.toml") && msg.contains("0 to 10 m/s"),
        "{msg}"
    );
    let (f, _) = invalid_field(&unsteady.replace("period_s = 40.0", "period_s = 0.0"));
    assert_eq!(f, "scripted[0].oscillation.period_s");
    let (f, msg) = invalid_field(&braking.replacen("decel_mps2 = 3.0", "decel_mps2 = 12.0", 2));
    assert_eq!(f, "scripted[0].braking[0].decel_mps2");
    assert!(msg.contains("9 m/s²"), "{msg}");
    let (f, _) = invalid_field(
        &braking
            .replacen("hold_s = 5.0", "hold_s = 5.0\nat_s_m = 10.0", 2)
            .replacen("hold_s = 5.0\nat_s_m = 10.0", "hold_s = 5.0", 1),
    );
    assert_eq!(f, "scripted[0].braking[1]");
    let (f, _) = invalid_field(&braking.replacen("to_speed_kmh = 30.0", "to_speed_kmh = -3.0", 1));
    assert_eq!(f, "scripted[0].braking[0].to_speed_kmh");
    // unknown fields name the line
    let e = Map::from_toml_str(&unsteady.replace("period_s", "periode_s"), "bad.toml").unwrap_err();
    assert!(matches!(e, MapError::Parse { .. }), "{e}");
    // the sweep's override checks its value and that there is something to override
    let map = Map::load(maps_dir().join("disturbed/simple_unsteady.toml")).unwrap();
    let e = map
        .clone()
        .with_lead_amplitude(f64::NAN)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("simple_unsteady") && e.contains("0 to 10 m/s"),
        "{e}"
    );
    let simple = Map::load(maps_dir().join("simple.toml")).unwrap();
    let e = simple.with_lead_amplitude(2.0).unwrap_err().to_string();
    assert!(e.contains("no scripted vehicle has an oscillation"), "{e}");
}

/// A preset without background traffic but with the given models (for hand-placed vehicles).
fn bare(models: TrafficPreset) -> TrafficPreset {
    TrafficPreset {
        spacing_m: None,
        ..models
    }
}

fn first_vehicle(w: &World) -> Option<(f64, f64)> {
    w.vehicles().next().map(|v| (v.s_m, v.v_mps))
}

fn presets() -> multicruise_world::TrafficPresets {
    multicruise_world::TrafficPresets::load(maps_dir().join("traffic.toml")).unwrap()
}

/// Speed standard deviation [m/s] of each platoon member (0 = the scripted lead) over
/// 100–600 s, behind a lead at 15 m/s on a single lane, starting at the IDM's equilibrium gap.
fn platoon_speed_sd(preset: &TrafficPreset, seed: u64, n: usize) -> Vec<f64> {
    use multicruise_world::{SpawnSpec, VehicleKind};
    let text = "name = \"platoon\"\n[ego]\n[[segment]]\nkind = \"highway\"\nlength_m = 20000\nlanes = 1\nspeed_limit_kmh = 100\n[[scripted]]\nlane = 0\nstart_s_m = 3000\nspeed_kmh = 54\n";
    let map = Map::from_toml_str(text, "platoon.toml").unwrap();
    let mut w = World::new(&map, preset, seed);
    let idm = w.params().car_idm;
    let spacing = multicruise_world::map::CAR_LENGTH_M
        + multicruise_world::traffic::idm::equilibrium_gap(&idm, 15.0, kmh_to_mps(100.0));
    for k in 1..=n {
        w.spawn(SpawnSpec {
            lane: 0,
            s_m: 3000.0 - k as f64 * spacing,
            v_mps: 15.0,
            kind: VehicleKind::Car,
            desired_speed_factor: 1.0,
        })
        .unwrap();
    }
    let (mut s1, mut s2, mut c) = (vec![0.0; n + 1], vec![0.0; n + 1], 0.0);
    while w.time_s() < 600.0 {
        w.step(DT, None).unwrap();
        assert!(w.min_traffic_gap_m().unwrap() > 0.0, "no collision");
        if w.time_s() > 100.0 {
            let mut vs: Vec<_> = w.vehicles().collect();
            vs.sort_by(|a, b| b.s_m.total_cmp(&a.s_m));
            assert_eq!(vs.len(), n + 1);
            for (k, v) in vs.iter().enumerate() {
                s1[k] += v.v_mps;
                s2[k] += v.v_mps * v.v_mps;
            }
            c += 1.0;
        }
    }
    (0..=n)
        .map(|k| {
            let m = s1[k] / c;
            (s2[k] / c - m * m).max(0.0).sqrt()
        })
        .collect()
}

#[test]
fn driver_noise_makes_speed_variance_grow_from_the_front_to_the_back_of_a_platoon() {
    let sg = presets().get("stop_and_go").unwrap();
    let noisy = bare(sg.clone());
    let n = 40;
    let sd = platoon_speed_sd(&noisy, 1, n);
    assert_eq!(sd[0], 0.0, "the scripted lead is steady");
    let front: f64 = sd[1..=5].iter().sum::<f64>() / 5.0;
    let back: f64 = sd[n - 4..=n].iter().sum::<f64>() / 5.0;
    assert!(front > 0.1, "the noise perturbs: {front}");
    assert!(
        back > 2.0 * front,
        "waves grow upstream: front {front:.2}, back {back:.2} m/s"
    );
    // the same drivers without noise stay on the lead's speed: no disturbance at all
    let quiet = TrafficPreset {
        driver_noise: None,
        ..noisy.clone()
    };
    let sd0 = platoon_speed_sd(&quiet, 1, n);
    assert!(sd0.iter().all(|&x| x < 1e-3), "{sd0:?}");
    // deterministic for a seed, another seed differs
    assert_eq!(sd, platoon_speed_sd(&noisy, 1, n));
    assert_ne!(sd, platoon_speed_sd(&noisy, 2, n));
}

/// Share of vehicle samples below 5 m/s on a 6 km, 3-lane highway over 300–900 s (1 Hz).
fn slow_share(preset: &str, seed: u64) -> (f64, f64) {
    let text = "name = \"hw\"\n[ego]\n[[segment]]\nkind = \"highway\"\nlength_m = 6000\nlanes = 3\nspeed_limit_kmh = 105\n";
    let map = Map::from_toml_str(text, "hw.toml").unwrap();
    let mut w = World::new(&map, &presets().get(preset).unwrap(), seed);
    let (mut slow, mut total, mut min_gap) = (0usize, 0usize, f64::INFINITY);
    let mut k = 0u64;
    while w.time_s() < 900.0 {
        w.step(DT, None).unwrap();
        k += 1;
        min_gap = min_gap.min(w.min_traffic_gap_m().unwrap());
        if w.time_s() > 300.0 && k % 10 == 0 {
            for v in w.vehicles() {
                total += 1;
                slow += usize::from(v.v_mps < 5.0);
            }
        }
    }
    (slow as f64 / total as f64, min_gap)
}

#[test]
fn stop_and_go_preset_forms_stop_and_go_waves_where_heavy_does_not() {
    let (sg, gap_sg) = slow_share("stop_and_go", 1);
    let (heavy, _) = slow_share("heavy", 1);
    assert!(sg > 0.05, "stop-and-go: {sg:.3} of the samples below 5 m/s");
    assert_eq!(heavy, 0.0, "heavy is free-flowing: {heavy}");
    assert!(
        gap_sg > 0.0,
        "no collision in the waves: min gap {gap_sg} m"
    );
}

#[test]
fn power_limited_truck_slows_to_its_crawl_speed_on_a_4_percent_grade() {
    use multicruise_world::traffic::TruckPowerParams;
    use multicruise_world::traffic::power::crawl_speed_mps;
    use multicruise_world::units::grade_pct_to_rad;
    use multicruise_world::{SpawnSpec, VehicleKind};
    // flat for 1000 m, then 4 % up to the end
    let text = "name = \"grade\"\n[ego]\n[[segment]]\nkind = \"highway\"\nlength_m = 6000\nlanes = 1\nspeed_limit_kmh = 100\ngrade = [{ s_m = 1000, grade_pct = 0 }, { s_m = 1100, grade_pct = 4 }]\n";
    let map = Map::from_toml_str(text, "grade.toml").unwrap();
    let run = |truck_power: Option<TruckPowerParams>| {
        let preset = TrafficPreset {
            truck_power,
            ..TrafficPreset::none()
        };
        let mut w = World::new(&map, &preset, 1);
        w.spawn(SpawnSpec {
            lane: 0,
            s_m: 200.0,
            v_mps: 25.0,
            kind: VehicleKind::Truck,
            desired_speed_factor: 1.0,
        })
        .unwrap();
        let mut at = Vec::new();
        while let Some((s_m, v_mps)) = first_vehicle(&w) {
            if s_m > 4500.0 {
                break;
            }
            at.push((s_m, v_mps));
            w.step(DT, None).unwrap();
        }
        at
    };
    let p = TruckPowerParams::default();
    let crawl = crawl_speed_mps(&p, grade_pct_to_rad(4.0));
    let limited = run(Some(p));
    let free = run(None);
    let v_flat = limited.iter().find(|x| x.0 > 900.0).unwrap().1;
    assert!(
        (v_flat - 25.0).abs() < 0.05,
        "on the flat it holds 90 km/h: {v_flat}"
    );
    for &(s, v) in limited.iter().filter(|x| x.0 > 3500.0) {
        assert!(
            (v - crawl).abs() < 0.2,
            "at {s} m: {v} m/s, crawl speed {crawl} m/s"
        );
    }
    assert!(
        crawl < 25.0 - 5.0,
        "a real slow-down: crawl speed {crawl} m/s"
    );
    // without the power limit the IDM truck climbs at its desired speed
    for &(s, v) in free.iter().filter(|x| x.0 > 3500.0) {
        assert!((v - 25.0).abs() < 0.05, "at {s} m: {v} m/s");
    }
}

/// Over 120–600 s of heavy traffic on a 3-lane, 5 km highway (`extra` appended to the map):
/// (mean speed of lane-0 vehicles with their front in 2700–3400 m, share of the vehicles
/// crossing 3000 m that do so in lane 0, vehicles crossing 3000 m, min gap).
fn lane0_through_zone(extra: &str, seed: u64) -> (f64, f64, usize, f64) {
    let text = format!(
        "name = \"zone\"\n[ego]\n[[segment]]\nkind = \"highway\"\nlength_m = 5000\nlanes = 3\nspeed_limit_kmh = 105\n{extra}"
    );
    let map = Map::from_toml_str(&text, "zone.toml").unwrap();
    let mut w = World::new(&map, &presets().get("heavy").unwrap(), seed);
    let (mut vsum, mut vn) = (0.0f64, 0.0f64);
    let (mut cross0, mut cross) = (0usize, 0usize);
    let mut min_gap = f64::INFINITY;
    let mut prev: std::collections::BTreeMap<u32, f64> = Default::default();
    while w.time_s() < 600.0 {
        w.step(DT, None).unwrap();
        min_gap = min_gap.min(w.min_traffic_gap_m().unwrap());
        if w.time_s() < 120.0 {
            continue;
        }
        let mut now = std::collections::BTreeMap::new();
        for v in w.vehicles() {
            if v.lane == 0 && v.from_lane.is_none() && (2700.0..3400.0).contains(&v.s_m) {
                vsum += v.v_mps;
                vn += 1.0;
            }
            if prev.get(&v.id.0).is_some_and(|&s| s < 3000.0) && v.s_m >= 3000.0 {
                cross += 1;
                cross0 += usize::from(v.lane == 0);
            }
            now.insert(v.id.0, v.s_m);
        }
        prev = now;
    }
    (
        vsum / vn.max(1.0),
        cross0 as f64 / cross as f64,
        cross,
        min_gap,
    )
}

#[test]
fn lane_slowdown_slows_its_lane_and_mobil_moves_drivers_out() {
    let zone = "[[lane_slowdown]]\nname = \"incident\"\nlane = 0\nfrom_s_m = 2500\nto_s_m = 3500\nspeed_limit_kmh = 30\n";
    let (v_zone, share_zone, n_zone, gap_zone) = lane0_through_zone(zone, 1);
    let (v_free, share_free, n_free, _) = lane0_through_zone("", 1);
    assert!(
        v_zone <= kmh_to_mps(30.0) + 0.5,
        "in the zone lane 0 drives {v_zone} m/s"
    );
    assert!(v_free > 2.0 * kmh_to_mps(30.0), "without it {v_free} m/s");
    assert!(
        share_zone < 0.75 * share_free,
        "lane 0 carries {share_zone:.3} of the flow with the zone, {share_free:.3} without"
    );
    assert!(
        n_zone > n_free / 2,
        "the road still flows: {n_zone} vs {n_free} vehicles"
    );
    assert!(gap_zone > 0.0, "no collision: {gap_zone}");
    // a time window: before it starts, no effect at all (bit-identical to no zone)
    let late = format!("{zone}start_t_s = 10000\n");
    assert_eq!(lane0_through_zone(&late, 1), lane0_through_zone("", 1));
}

#[test]
fn a_stopped_vehicle_blocks_its_lane_and_traffic_changes_out_around_it() {
    let stopped = "[[scripted]]\nname = \"breakdown\"\nlane = 0\nstart_s_m = 3002\nspeed_kmh = 0\n";
    let (_, share, n, gap) = lane0_through_zone(stopped, 2);
    let (_, share_free, n_free, _) = lane0_through_zone("", 2);
    assert_eq!(share, 0.0, "nobody passes the stopped car in its lane");
    assert!(share_free > 0.1);
    assert!(
        n > n_free / 2,
        "traffic passes in the other lanes: {n} vs {n_free}"
    );
    assert!(
        gap > 0.0,
        "no collision with the stopped car: min gap {gap} m"
    );
}

#[test]
fn bad_lane_slowdowns_are_located_errors() {
    let base = "name = \"z\"\n[ego]\n[[segment]]\nkind = \"highway\"\nlength_m = 5000\nlanes = 2\nspeed_limit_kmh = 105\n";
    let ok = "[[lane_slowdown]]\nlane = 1\nfrom_s_m = 100\nto_s_m = 200\nspeed_limit_kmh = 30\n";
    let m = Map::from_toml_str(&format!("{base}{ok}"), "z.toml").unwrap();
    assert_eq!(m.lane_speed_limit_mps(1, 150.0, 0.0), kmh_to_mps(30.0));
    assert_eq!(m.lane_speed_limit_mps(0, 150.0, 0.0), kmh_to_mps(105.0));
    for (bad, field) in [
        (ok.replace("lane = 1", "lane = 2"), "lane_slowdown[0].lane"),
        (
            ok.replace("to_s_m = 200", "to_s_m = 50"),
            "lane_slowdown[0].to_s_m",
        ),
        (
            ok.replace("speed_limit_kmh = 30", "speed_limit_kmh = 0"),
            "lane_slowdown[0].speed_limit_kmh",
        ),
        (
            format!("{ok}start_t_s = 10\nend_t_s = 5\n"),
            "lane_slowdown[0].end_t_s",
        ),
    ] {
        let (f, msg) = invalid_field(&format!("{base}{bad}"));
        assert_eq!(f, field, "{msg}");
        assert!(msg.contains("bad.toml"), "{msg}");
    }
}

#[test]
fn the_shipped_disturbed_maps_load_and_run_without_collisions() {
    let dir = maps_dir().join("disturbed");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 3);
    let heavy = presets().get("heavy_disturbed").unwrap();
    for p in names {
        let map = Map::load(&p).unwrap_or_else(|e| panic!("{e}"));
        assert!(map.synthetic, "{}", p.display());
        let mut w = World::new(&map, &heavy, 1);
        for _ in 0..1500 {
            w.step(DT, None).unwrap();
            if let Some(g) = w.min_traffic_gap_m() {
                assert!(g > 0.0, "{}: gap {g} m at t = {}", p.display(), w.time_s());
            }
        }
    }
}

#[test]
fn ramp_vehicles_merge_only_into_gaps() {
    use multicruise_world::traffic::{RampMergeParams, Spacing};
    use multicruise_world::{SpawnSpec, VehicleKind};
    // 1-lane highway, an exit at 2000 m that nobody takes; its entry's acceleration lane is
    // 2100–2350 m. A dense platoon (lead scripted at 10 m/s, 30 cars at the IDM's equilibrium
    // gap) covers it for the first minute; then lane 0 is empty.
    let text = "name = \"merge\"\n[ego]\n[[segment]]\nkind = \"highway\"\nlength_m = 6000\nlanes = 1\nspeed_limit_kmh = 100\n[[segment.exit]]\nat_m = 2000\nexit_share = 0\n[[scripted]]\nlane = 0\nstart_s_m = 2400\nspeed_kmh = 36\n";
    let map = Map::from_toml_str(text, "merge.toml").unwrap();
    let far = 100_000.0;
    let preset = TrafficPreset {
        spacing_m: Some(Spacing {
            highway: far,
            on_ramp: far,
            off_ramp: far,
            arterial: far,
        }),
        ramp_merge: Some(RampMergeParams {
            arrival_headway_s: Some(3.0),
            ..RampMergeParams::default()
        }),
        ..TrafficPreset::none()
    };
    let mut w = World::new(&map, &preset, 1);
    let (entry, end) = w.acceleration_lanes()[0];
    assert_eq!((entry, end), (2100.0, 2350.0));
    let idm = w.params().car_idm;
    let spacing = multicruise_world::map::CAR_LENGTH_M
        + multicruise_world::traffic::idm::equilibrium_gap(&idm, 10.0, kmh_to_mps(100.0));
    for k in 1..=30 {
        w.spawn(SpawnSpec {
            lane: 0,
            s_m: 2400.0 - k as f64 * spacing,
            v_mps: 10.0,
            kind: VehicleKind::Car,
            desired_speed_factor: 1.0,
        })
        .unwrap();
    }
    let tail = |w: &World| {
        w.vehicles()
            .filter(|v| v.lane == 0)
            .map(|v| v.s_m - v.length_m)
            .fold(f64::INFINITY, f64::min)
    };
    let (mut waited, mut merged_during, mut t_free) = (0usize, 0u64, None);
    while w.time_s() < 240.0 {
        w.step(DT, None).unwrap();
        assert!(
            w.min_traffic_gap_m().unwrap_or(1.0) > 0.0,
            "t = {}",
            w.time_s()
        );
        for v in w.ramp_vehicles() {
            assert!(
                v.s_m <= end + 1e-6,
                "ramp vehicle past the lane's end: {v:?}"
            );
        }
        if tail(&w) < entry {
            // the platoon still covers the whole acceleration lane
            merged_during = w.stats().ramp_merges;
            waited = waited.max(w.ramp_vehicle_count());
        } else if t_free.is_none() {
            t_free = Some((w.time_s(), w.stats().ramp_merges));
        }
    }
    let (t_free, merged_before) = t_free.expect("the platoon passes");
    assert!(
        t_free > 30.0,
        "the platoon covered the lane for a while: {t_free} s"
    );
    assert_eq!(merged_during, 0, "no merge into the platoon's gaps");
    assert!(waited >= 2, "ramp vehicles queued: {waited}");
    let merged = w.stats().ramp_merges;
    assert!(
        merged >= merged_before + 10,
        "they merge once lane 0 is free: {merged}"
    );
}

#[test]
fn every_disturbance_model_is_deterministic_for_a_seed() {
    // map_d (grades up to about 4 %, exits with their on-ramps) with every model on, and the
    // incident map with a stopped car and a lane slowdown: same seed, same trajectory bits.
    let presets = presets();
    for (map, preset) in [
        ("map_d.toml", "stop_and_go"),
        ("map_c.toml", "heavy_disturbed"),
        ("disturbed/highway_incident.toml", "heavy_disturbed"),
    ] {
        let m = Map::load(maps_dir().join(map)).unwrap();
        let a = common::digest::digest_run(&m, &presets, preset, 1, 1500, true);
        let b = common::digest::digest_run(&m, &presets, preset, 1, 1500, true);
        let c = common::digest::digest_run(&m, &presets, preset, 2, 1500, true);
        assert_eq!(a, b, "{map} {preset}");
        assert_ne!(a, c, "{map} {preset}: another seed");
    }
    let m = Map::load(maps_dir().join("disturbed/simple_braking.toml")).unwrap();
    assert_eq!(lead_trace(&m, 1, 200.0), lead_trace(&m, 1, 200.0));
}

#[test]
fn on_the_graded_maps_b_and_d_power_limited_trucks_slow_down() {
    use multicruise_world::VehicleKind;
    use multicruise_world::map::SegmentKind;
    use multicruise_world::traffic::TruckPowerParams;
    let heavy = presets().get("heavy").unwrap();
    let powered = TrafficPreset {
        truck_power: Some(TruckPowerParams::default()),
        ..heavy.clone()
    };
    // 10th percentile of the trucks' highway speeds over 120–600 s [m/s], and the steepest
    // highway grade at a truck sample below 20 m/s.
    let run = |map: &Map, preset: &TrafficPreset| {
        let mut w = World::new(map, preset, 1);
        let mut vs = Vec::new();
        let mut k = 0u64;
        while w.time_s() < 600.0 {
            w.step(DT, None).unwrap();
            k += 1;
            if w.time_s() < 120.0 || k % 10 != 0 {
                continue;
            }
            for v in w.vehicles() {
                let road = map.road_at(v.s_m);
                if v.kind == VehicleKind::Truck && road.kind == SegmentKind::Highway {
                    vs.push((v.v_mps, road.grade_rad));
                }
            }
        }
        vs.sort_by(|a, b| a.0.total_cmp(&b.0));
        vs
    };
    // mean truck speed [m/s] on the climbs steeper than 2.5 % and on the rest of the highway
    let split = |v: &[(f64, f64)]| {
        let mean = |f: &dyn Fn(f64) -> bool| {
            let x: Vec<f64> = v.iter().filter(|x| f(x.1)).map(|x| x.0).collect();
            x.iter().sum::<f64>() / x.len() as f64
        };
        (mean(&|g| g > 0.025), mean(&|g| g <= 0.0))
    };
    for name in ["map_d", "map_b"] {
        let map = Map::load(maps_dir().join(format!("{name}.toml"))).unwrap();
        let (climb0, rest0) = split(&run(&map, &heavy));
        let (climb, rest) = split(&run(&map, &powered));
        eprintln!(
            "{name}: climbs {climb0:.2} -> {climb:.2}, level/downhill {rest0:.2} -> {rest:.2}"
        );
        assert!(
            climb < climb0 - 0.5,
            "{name}: trucks on climbs > 2.5 %: {climb} m/s with the power limit, {climb0} without"
        );
        assert!(
            rest > rest0 - 1.0,
            "{name}: on level and downhill road they keep up: {rest} vs {rest0} m/s"
        );
    }
}
