use multicruise_world::traffic::{DriverNoiseParams, Spacing, TrafficPreset};
use multicruise_world::{Map, SpawnSpec, VehicleKind, World};
fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let (sd, tau, vlead, n, a) = (args[0], args[1], args[2], args[3] as usize, args[4]);
    let text = format!(
        "name = \"p\"\n[ego]\n[[segment]]\nkind = \"highway\"\nlength_m = 20000\nlanes = 1\nspeed_limit_kmh = 100\n[[scripted]]\nlane = 0\nstart_s_m = 3000\nspeed_kmh = {}\n",
        vlead * 3.6
    );
    let map = Map::from_toml_str(&text, "p.toml").unwrap();
    let preset = TrafficPreset {
        name: "p".into(),
        spacing_m: Some(Spacing {
            highway: 100000.0,
            on_ramp: 100000.0,
            off_ramp: 100000.0,
            arterial: 100000.0,
        }),
        truck_share: 0.0,
        desired_speed_factor_mean: 1.0,
        desired_speed_factor_sd: 0.0,
        truck_max_speed_mps: 25.0,
        driver_noise: (sd > 0.0).then_some(DriverNoiseParams {
            accel_sd_mps2: sd,
            correlation_time_s: tau,
        }),
        truck_power: None,
        ramp_merge: None,
        car_idm: None,
    };
    let mut params = multicruise_world::TrafficParams::default();
    params.car_idm.max_accel_mps2 = a;
    let mut w = World::with_params(&map, &preset, 1, params);
    let spacing = args[5];
    for k in 1..=n {
        w.spawn(SpawnSpec {
            lane: 0,
            s_m: 3000.0 - k as f64 * spacing,
            v_mps: vlead,
            kind: VehicleKind::Car,
            desired_speed_factor: 1.0,
        })
        .unwrap();
    }
    let mut sum = vec![0.0; n + 2];
    let mut sum2 = vec![0.0; n + 2];
    let mut vmin = vec![f64::INFINITY; n + 2];
    let mut cnt = 0.0;
    while w.time_s() < 600.0 {
        w.step(0.1, None).unwrap();
        if w.time_s() > 100.0 {
            let mut vs: Vec<_> = w.vehicles().collect();
            vs.sort_by(|a, b| b.s_m.total_cmp(&a.s_m));
            for (k, v) in vs.iter().enumerate().take(n + 1) {
                sum[k] += v.v_mps;
                sum2[k] += v.v_mps * v.v_mps;
                vmin[k] = vmin[k].min(v.v_mps);
            }
            cnt += 1.0;
        }
    }
    for k in (0..=n).step_by(5) {
        let m = sum[k] / cnt;
        println!(
            "{k:3} mean {m:6.2} sd {:5.2} min {:5.2}",
            (sum2[k] / cnt - m * m).max(0.0).sqrt(),
            vmin[k]
        );
    }
    println!("min gap {:?}", w.min_traffic_gap_m());
}
