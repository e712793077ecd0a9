use multicruise_world::{Map, TrafficPresets, World};
fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps");
    let presets = TrafficPresets::load(dir.join("traffic.toml")).unwrap();
    let p = presets.get(&a[0]).unwrap();
    let len: f64 = a[1].parse().unwrap();
    let text = format!(
        "name = \"hw\"\n[ego]\n[[segment]]\nkind = \"highway\"\nlength_m = {len}\nlanes = 3\nspeed_limit_kmh = 105\n"
    );
    let map = Map::from_toml_str(&text, "hw.toml").unwrap();
    let mut w = World::new(&map, &p, 1);
    let mut slow = 0usize;
    let mut total = 0usize;
    let mut min_gap = f64::INFINITY;
    let bins = 10;
    let bl = len / bins as f64;
    let mut s1 = vec![0.0; bins];
    let mut s2 = vec![0.0; bins];
    let mut c = vec![0.0; bins];
    while w.time_s() < 900.0 {
        w.step(0.1, None).unwrap();
        if let Some(g) = w.min_traffic_gap_m() {
            min_gap = min_gap.min(g);
        }
        if w.time_s() > 300.0 && (w.time_s() * 10.0).round() as i64 % 10 == 0 {
            for v in w.vehicles() {
                total += 1;
                if v.v_mps < 5.0 {
                    slow += 1;
                }
                let b = ((v.s_m / bl) as usize).min(bins - 1);
                s1[b] += v.v_mps;
                s2[b] += v.v_mps * v.v_mps;
                c[b] += 1.0;
            }
        }
    }
    println!(
        "{} slow(<5 m/s) share {:.3} min_gap {min_gap:.2} n {}",
        a[0],
        slow as f64 / total as f64,
        w.vehicle_count()
    );
    for b in 0..bins {
        let m = s1[b] / c[b];
        println!(
            "  bin {b} mean {m:5.1} sd {:4.2}",
            (s2[b] / c[b] - m * m).max(0.0).sqrt()
        );
    }
}
