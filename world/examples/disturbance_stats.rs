//! The world alone on the shipped maps with background traffic, per preset: what the
//! disturbance models change on the highway segments. Prints one line per map × preset.
//! `cargo run --release -p multicruise-world --example disturbance_stats [SECONDS] [PRESET…]`
//! (default 1200 s; presets heavy, heavy_disturbed, stop_and_go; seed 1, no ego; samples
//! at 1 Hz after the first 300 s).

use std::path::PathBuf;

use multicruise_world::map::SegmentKind;
use multicruise_world::{Map, TrafficPresets, VehicleKind, World};

fn main() {
    let mut args = std::env::args().skip(1);
    let seconds: f64 = args.next().map_or(1200.0, |s| s.parse().expect("SECONDS"));
    let mut names: Vec<String> = args.collect();
    if names.is_empty() {
        names = ["heavy", "heavy_disturbed", "stop_and_go"]
            .map(String::from)
            .to_vec();
    }
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps");
    let presets = TrafficPresets::load(dir.join("traffic.toml")).unwrap();
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter(|p| p.file_name().is_some_and(|n| n != "traffic.toml"))
        .collect();
    files.sort();
    println!(
        "map preset hw_mean_speed_mps hw_speed_sd_mps hw_share_below_5mps hw_truck_p10_speed_mps ramp_merges lane_changes min_gap_m"
    );
    for f in files {
        let map = Map::load(&f).unwrap();
        if !map.background_traffic {
            continue;
        }
        for name in &names {
            let preset = presets.get(name).unwrap();
            let mut w = World::new(&map, &preset, 1);
            let (mut n, mut s1, mut s2, mut slow) = (0.0, 0.0, 0.0, 0.0);
            let mut trucks: Vec<f64> = Vec::new();
            let mut min_gap = f64::INFINITY;
            let mut k = 0u64;
            while w.time_s() < seconds {
                w.step(0.1, None).unwrap();
                k += 1;
                if let Some(g) = w.min_traffic_gap_m() {
                    min_gap = min_gap.min(g);
                }
                if w.time_s() < 300.0 || k % 10 != 0 {
                    continue;
                }
                for v in w.vehicles() {
                    if map.road_at(v.s_m).kind != SegmentKind::Highway {
                        continue;
                    }
                    n += 1.0;
                    s1 += v.v_mps;
                    s2 += v.v_mps * v.v_mps;
                    slow += f64::from(u8::from(v.v_mps < 5.0));
                    if v.kind == VehicleKind::Truck {
                        trucks.push(v.v_mps);
                    }
                }
            }
            trucks.sort_by(f64::total_cmp);
            let p10 = trucks.get(trucks.len() / 10).copied().unwrap_or(f64::NAN);
            let m = s1 / n;
            let st = w.stats();
            println!(
                "{} {name} {m:.2} {:.2} {:.4} {p10:.2} {} {} {min_gap:.2}",
                map.name,
                (s2 / n - m * m).max(0.0).sqrt(),
                slow / n,
                st.ramp_merges,
                st.lane_changes
            );
        }
    }
}
