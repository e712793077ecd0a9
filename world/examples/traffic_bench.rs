//! Traffic-alone throughput: vehicle updates per second of wall time on a straight multi-lane
//! highway at a given density (docs/design.md §8; `scripts/bench-traffic` runs it beside Eclipse SUMO).
//!
//! ```text
//! cargo run --release -p multicruise-world --example traffic_bench -- \
//!     [--length-m 12000] [--lanes 3] [--spacing-m 50] [--limit-kmh 105] [--seconds 720] [--dt 0.1] [--seed 1]
//! ```
//! Cars only (IDM: T 1.5 s, s0 2 m, δ 4, a 1.0–1.5 m/s², b 1.5–2.0 m/s², desired speed factor
//! N(1, 0.08) truncated at ±2 sd), MOBIL lane changes on, initial population and inflow at the
//! spacing. Prints `key=value` lines; the wall clock is used only for the figure printed here.

use std::time::Instant;

use multicruise_world::traffic::{Spacing, TrafficPreset};
use multicruise_world::{Map, World};

fn arg(args: &[String], name: &str, default: f64) -> Result<f64, String> {
    match args.iter().position(|a| a == name) {
        None => Ok(default),
        Some(i) => args
            .get(i + 1)
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|v| v.is_finite() && *v > 0.0)
            .ok_or_else(|| format!("{name} needs a positive number")),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let length = arg(&args, "--length-m", 12_000.0)?;
    let lanes = arg(&args, "--lanes", 3.0)? as u8;
    let spacing = arg(&args, "--spacing-m", 50.0)?;
    let limit = arg(&args, "--limit-kmh", 105.0)?;
    let seconds = arg(&args, "--seconds", 720.0)?;
    let dt = arg(&args, "--dt", 0.1)?;
    let seed = arg(&args, "--seed", 1.0)? as u64;

    let text = format!(
        "name = \"bench\"\n[ego]\nstart_s_m = 0\n[[segment]]\nkind = \"highway\"\nlength_m = {length}\nlanes = {lanes}\nspeed_limit_kmh = {limit}\n"
    );
    let map = Map::from_toml_str(&text, "bench.toml")?;
    let preset = TrafficPreset {
        name: "bench".into(),
        spacing_m: Some(Spacing {
            highway: spacing,
            on_ramp: spacing,
            off_ramp: spacing,
            arterial: spacing,
        }),
        truck_share: 0.0,
        desired_speed_factor_mean: 1.0,
        desired_speed_factor_sd: 0.08,
        truck_max_speed_mps: 25.0,
        ..TrafficPreset::none()
    };
    let mut world = World::new(&map, &preset, seed);
    let initial = world.vehicle_count();
    let steps = (seconds / dt).round() as u64;
    let t0 = Instant::now();
    for _ in 0..steps {
        world.step(dt, None)?;
    }
    let wall = t0.elapsed().as_secs_f64();
    let st = world.stats();
    let mean_speed =
        world.vehicles().map(|v| v.v_mps).sum::<f64>() / world.vehicle_count().max(1) as f64;
    println!(
        "road_m={length} lanes={lanes} spacing_m={spacing} limit_kmh={limit} dt_s={dt} sim_s={seconds}"
    );
    println!("initial_vehicles={initial}");
    println!("final_vehicles={}", world.vehicle_count());
    println!(
        "mean_vehicles={:.1}",
        st.vehicle_updates as f64 / steps as f64
    );
    println!("final_mean_speed_mps={mean_speed:.2}");
    println!("lane_changes={}", st.lane_changes);
    println!("vehicle_updates={}", st.vehicle_updates);
    println!("wall_s={wall:.3}");
    println!(
        "vehicle_updates_per_s={:.0}",
        st.vehicle_updates as f64 / wall
    );
    Ok(())
}
