//! The shipped maps load and match the paper's Table I (data/paper_results.json, a copy of
//! shared/reference/paper_results.json).

use std::path::PathBuf;

use multicruise_world::map::{LaneEnd, SegmentKind};
use multicruise_world::units::{kmh_to_mps, mps_to_kmh};
use multicruise_world::{Map, TrafficPresets};

fn maps_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps")
}

fn paper() -> serde_json::Value {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/paper_results.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn maps_a_to_f_match_table_one() {
    let paper = paper();
    let maps = paper["maps"].as_object().unwrap();
    assert_eq!(maps.len(), 6);
    for (letter, fig) in maps {
        let file = maps_dir().join(format!("map_{}.toml", letter.to_lowercase()));
        let map = Map::load(&file).unwrap_or_else(|e| panic!("{e}"));
        let overall = fig["overall_km"].as_f64().unwrap() * 1000.0;
        let highway = fig["highway_km"].as_f64().unwrap() * 1000.0;
        let limit = fig["highway_limit_kmh"].as_f64().unwrap();
        let n = fig["intersections"].as_u64().unwrap() as usize;
        assert!(
            (map.length_m() - overall).abs() < 1.0,
            "{letter}: {} m",
            map.length_m()
        );
        assert!(
            (map.length_of_kind_m(SegmentKind::Highway) - highway).abs() < 1.0,
            "{letter}"
        );
        let hw: Vec<_> = map
            .segments
            .iter()
            .filter(|s| s.kind == SegmentKind::Highway)
            .collect();
        assert_eq!(hw.len(), 1, "{letter}: one highway segment");
        assert!(
            (mps_to_kmh(hw[0].speed_limit_mps) - limit).abs() < 1e-9,
            "{letter}"
        );
        assert_eq!(map.signals.len(), n, "{letter}: intersections");
        assert!(map.synthetic, "{letter} must declare itself synthetic");
        for seg in map
            .segments
            .iter()
            .filter(|s| s.kind == SegmentKind::Arterial)
        {
            let v = mps_to_kmh(seg.speed_limit_mps);
            assert!(
                (40.0..=72.0).contains(&v),
                "{letter}: arterial limit {v} km/h"
            );
        }
        // on-ramp and off-ramp around the highway
        let kinds: Vec<_> = map.segments.iter().map(|s| s.kind).collect();
        let h = kinds
            .iter()
            .position(|&k| k == SegmentKind::Highway)
            .unwrap();
        assert_eq!(kinds[h - 1], SegmentKind::OnRamp);
        assert_eq!(kinds[h + 1], SegmentKind::OffRamp);
        // D_NAV on the highway points at the off-ramp, allowing only the right lane
        let d = map.nav_deadline(hw[0].start_m + 10.0).unwrap();
        assert!((d.at_m - hw[0].end_m).abs() < 1e-9);
        assert_eq!(d.allowed_lanes, 1);
        assert_eq!(d.kind, LaneEnd::Diverge);
        // grade and curvature are really there and bounded
        let prev = map.preview(0.0, map.length_m(), 50.0);
        assert!(
            prev.iter().any(|p| p.grade_rad.abs() > 0.005),
            "{letter}: some grade"
        );
        assert!(
            prev.iter().any(|p| p.curvature_1pm.abs() > 1e-4),
            "{letter}: some curvature"
        );
        assert!(prev.iter().all(|p| p.grade_rad.abs() < 0.06));
    }
}

#[test]
fn simple_map_is_the_papers_simple_scenario() {
    let paper = paper();
    let sc = &paper["simple_scenario"];
    let map = Map::load(maps_dir().join("simple.toml")).unwrap();
    assert!((map.length_m() - sc["road_length_m"].as_f64().unwrap()).abs() < 1e-9);
    assert_eq!(map.segments.len(), 1);
    assert_eq!(map.segments[0].lanes, 3);
    assert!(
        (map.segments[0].speed_limit_mps - kmh_to_mps(sc["speed_limit_kmh"].as_f64().unwrap()))
            .abs()
            < 1e-9
    );
    assert!(!map.background_traffic);
    assert_eq!(map.scripted.len(), 1);
    let lead = &map.scripted[0];
    assert_eq!(lead.lane, map.ego_start.lane, "lead in the ego's lane");
    assert!(lead.start_s_m > map.ego_start.s_m, "lead ahead of the ego");
    let v = mps_to_kmh(lead.schedule.at(0.0));
    assert!((v - sc["slow_lead_speed_kmh"].as_f64().unwrap()).abs() < 5.0);
    assert!(map.signals.is_empty());
    assert!(map.nav_deadline(0.0).is_none());
}

#[test]
fn traffic_presets_have_the_papers_highway_spacings() {
    let paper = paper();
    let presets = TrafficPresets::load(maps_dir().join("traffic.toml")).unwrap();
    for name in ["moderate", "heavy"] {
        let p = presets.get(name).unwrap();
        let sp = p.spacing_m.unwrap();
        let want = paper["traffic_levels"][name]["spacing_m_per_vehicle"]
            .as_f64()
            .unwrap();
        assert_eq!(sp.highway, want);
        assert!(sp.arterial > sp.highway, "arterials lighter");
        assert!(p.truck_share > 0.0 && p.desired_speed_factor_sd > 0.0);
    }
    assert!(presets.get("none").unwrap().spacing_m.is_none());
    let err = presets.get("jam").unwrap_err().to_string();
    assert!(
        err.contains("jam") && err.contains("heavy") && err.contains("moderate"),
        "{err}"
    );
}

/// Every preview sample is `road_at` at its position, bit for bit (the preview walks the
/// segments and profiles forward instead of searching them), on every shipped map, from
/// starts before, inside and at the end of the route, with steps finer and coarser than the
/// breakpoint spacing.
#[test]
fn preview_samples_equal_road_at_bit_for_bit() {
    let mut maps = 0;
    for entry in std::fs::read_dir(maps_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let Ok(map) = Map::load(&path) else { continue };
        maps += 1;
        let len = map.length_m();
        for s0 in [
            -5.0,
            0.0,
            0.3,
            len * 0.37,
            len * 0.5 + 0.125,
            len - 15.0,
            len,
        ] {
            for step in [0.7, 10.0, 33.3, 250.0] {
                let prev = map.preview(s0, 1200.0, step);
                assert!(!prev.is_empty());
                for p in &prev {
                    let r = map.road_at(p.s_m);
                    assert_eq!(p.segment, r.segment, "{}: s {}", path.display(), p.s_m);
                    assert_eq!(p.grade_rad.to_bits(), r.grade_rad.to_bits());
                    assert_eq!(p.curvature_1pm.to_bits(), r.curvature_1pm.to_bits());
                    assert_eq!(p, &r);
                }
            }
        }
    }
    assert!(maps >= 4, "only {maps} maps read");
}
