//! Planner tick latency: MultiCruise on a 3-lane highway with a lead and a rear vehicle in every
//! lane and a graded, curved road preview (the heavy-traffic case of docs/design.md §8).
//!
//! `cargo bench -p multicruise-planner --bench tick` — criterion's statistics, then a plain
//! sampled run printing the median, p90 and p99 of single ticks of both planners (criterion
//! reports means and confidence intervals, not tail percentiles), then the candidate counts.
//!
//! `TICK_PROFILE=mc:200` (or `mc3:200`, `lf:200`) runs only 200 ticks of one planner, for
//! callgrind.
//!
//! Figures (before/after, side by side) are in the README's "Performance" table and in
//! planner/README.md; on this shared machine instruction counts (callgrind) are the steadier
//! measure, and p99 is often scheduler preemption.

use criterion::{Criterion, criterion_group};
use multicruise_planner::observation::{Observation, VehicleObservation};
use multicruise_planner::testing::{curved_graded_preview, empty_road, kmh, synthetic_fuel_table};
use multicruise_planner::{LaneFollowing, MultiCruise, Planner, PlannerParams};
use std::hint::black_box;
use std::time::Instant;

fn veh(gap_m: f64, v_mps: f64, a_mps2: f64) -> Option<VehicleObservation> {
    Some(VehicleObservation {
        gap_m,
        v_mps,
        a_mps2,
        length_m: 4.5,
    })
}

/// Heavy traffic: ego in the middle lane at 28 m/s, leads 45–70 m ahead, rears 30–50 m behind,
/// preview every 10 m over 500 m with grade and curvature varying.
fn heavy_observation() -> Observation {
    let mut o = empty_road(3, 1, 28.0, kmh(112.0));
    o.current_lane.lead = veh(48.0, 26.0, -0.3);
    o.current_lane.rear = veh(35.0, 28.5, 0.1);
    let left = o.left_lane.as_mut().unwrap();
    left.lead = veh(70.0, 30.0, 0.2);
    left.rear = veh(52.0, 29.0, 0.0);
    let right = o.right_lane.as_mut().unwrap();
    right.lead = veh(45.0, 24.0, 0.0);
    right.rear = veh(40.0, 25.0, -0.2);
    o.road_preview = curved_graded_preview(o.ego.s_m);
    o
}

/// The heavy observation with a vehicle right beside the ego in each adjacent lane (rear
/// bumper 2 m behind the ego's front), so that the space checker refuses every change: the
/// planner stays idle and every tick plans the three lanes and compares them. In
/// [`heavy_observation`] it starts a change at the first tick and, the time never advancing,
/// is mid-change at every later one (it plans its lane and the corridor of both lanes; the
/// adjacent lanes only with `lane_selection.explain_unused_lanes`).
fn heavy_observation_change_refused() -> Observation {
    let mut o = heavy_observation();
    o.left_lane.as_mut().unwrap().rear = veh(2.0, 28.0, 0.0);
    o.right_lane.as_mut().unwrap().rear = veh(2.0, 28.0, 0.0);
    o
}

fn bench_tick(c: &mut Criterion) {
    let obs = heavy_observation();
    let table = synthetic_fuel_table();
    let mut mc = MultiCruise::new(PlannerParams::default(), table.clone()).unwrap();
    c.bench_function("multicruise_tick_heavy_3_lanes", |b| {
        b.iter(|| mc.plan(black_box(&obs)))
    });
    let refused = heavy_observation_change_refused();
    let mut idle = MultiCruise::new(PlannerParams::default(), table.clone()).unwrap();
    c.bench_function("multicruise_tick_heavy_3_lanes_compared", |b| {
        b.iter(|| idle.plan(black_box(&refused)))
    });
    let mut lf = LaneFollowing::new(PlannerParams::default(), table).unwrap();
    c.bench_function("lane_following_tick_heavy", |b| {
        b.iter(|| lf.plan(black_box(&obs)))
    });
}

criterion_group!(benches, bench_tick);

/// Median and p99 of single-tick latencies of `planner` over `n` ticks [µs].
fn percentiles(name: &str, planner: &mut dyn Planner, obs: &Observation, n: usize) {
    for _ in 0..100 {
        black_box(planner.plan(black_box(obs)));
    }
    let mut us: Vec<f64> = (0..n)
        .map(|_| {
            let t0 = Instant::now();
            black_box(planner.plan(black_box(obs)));
            t0.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    us.sort_by(f64::total_cmp);
    let q = |p: f64| us[((n - 1) as f64 * p).round() as usize];
    println!(
        "{name} tick (heavy), {n} samples: median {:.1} µs, p90 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        q(0.5),
        q(0.9),
        q(0.99),
        us[n - 1]
    );
}

/// Median and p99 of single ticks of both planners on the heavy observation.
fn sampled_percentiles(n: usize) {
    let obs = heavy_observation();
    let mut mc = MultiCruise::new(PlannerParams::default(), synthetic_fuel_table()).unwrap();
    percentiles("multicruise (3 lanes)", &mut mc, &obs, n);
    let mut idle = MultiCruise::new(PlannerParams::default(), synthetic_fuel_table()).unwrap();
    percentiles(
        "multicruise (3 lanes compared, change refused)",
        &mut idle,
        &heavy_observation_change_refused(),
        n,
    );
    let mut lf = LaneFollowing::new(PlannerParams::default(), synthetic_fuel_table()).unwrap();
    percentiles("lane-following", &mut lf, &obs, n);
}

/// Where a tick's time goes: the lane-independent velocity-keeping family vs one lane's plan.
fn breakdown(n: usize) {
    use multicruise_planner::eco_cruise::CruiseContext;
    let obs = heavy_observation();
    let (params, table) = (PlannerParams::default(), synthetic_fuel_table());
    let t0 = Instant::now();
    let mut generated = 0;
    let mut costed = 0;
    for _ in 0..n {
        let ctx = CruiseContext::new(&params, &table, black_box(&obs));
        let mut vk = ctx.velocity_keeping();
        for lane in [
            &obs.current_lane,
            obs.left_lane.as_ref().unwrap(),
            obs.right_lane.as_ref().unwrap(),
        ] {
            black_box(ctx.plan(&mut vk, &ctx.lane_leads(lane)));
        }
        generated = vk.generated();
        costed = vk.costed();
    }
    let us = t0.elapsed().as_secs_f64() * 1e6 / n as f64;
    println!(
        "breakdown: Eco-Cruise on 3 lanes {us:.1} µs; velocity keeping: {generated} generated, {costed} costed (exact Γ)"
    );
    let mut mc = MultiCruise::new(params, table).unwrap();
    let d = mc.plan(&obs);
    let lanes: Vec<String> = d
        .explanation
        .lanes
        .iter()
        .map(|l| {
            format!(
                "lane {}: {} generated, {} checked",
                l.lane, l.candidates, l.checked_candidates
            )
        })
        .collect();
    println!(
        "multicruise tick: {}; {}",
        lanes.join("; "),
        d.explanation.reason_text
    );
    for (name, obs) in [
        ("first tick", heavy_observation()),
        ("later ticks", heavy_observation()),
        ("change refused", heavy_observation_change_refused()),
    ] {
        if name != "later ticks" {
            mc = MultiCruise::new(PlannerParams::default(), synthetic_fuel_table()).unwrap();
        }
        let d = mc.plan(&obs);
        println!(
            "multicruise, {name}: {} lanes planned; {}",
            d.explanation.lanes.len(),
            d.explanation.reason_text
        );
    }
}

/// `TICK_PROFILE=mc:N`, `mc3:N` or `lf:N`: only `N` ticks of one planner (MultiCruise on the
/// heavy observation, MultiCruise with three lanes compared and the change refused, or
/// lane-following), for `valgrind --tool=callgrind` (instructions of `N` ticks minus those of
/// 0 ticks, over `N`); `None` without the variable or with another value.
fn profile_ticks() -> Option<()> {
    let spec = std::env::var("TICK_PROFILE").ok()?;
    let (which, n) = spec.split_once(':')?;
    let n: usize = n.parse().ok()?;
    let (params, table) = (PlannerParams::default(), synthetic_fuel_table());
    let (obs, mut planner): (Observation, Box<dyn Planner>) = match which {
        "mc" => (
            heavy_observation(),
            Box::new(MultiCruise::new(params, table).ok()?),
        ),
        "mc3" => (
            heavy_observation_change_refused(),
            Box::new(MultiCruise::new(params, table).ok()?),
        ),
        "lf" => (
            heavy_observation(),
            Box::new(LaneFollowing::new(params, table).ok()?),
        ),
        _ => return None,
    };
    for _ in 0..n {
        black_box(planner.plan(black_box(&obs)));
    }
    Some(())
}

fn main() {
    if std::env::var_os("TICK_PROFILE").is_some() {
        if profile_ticks().is_none() {
            eprintln!("TICK_PROFILE must be mc:N, mc3:N or lf:N (N ticks)");
            std::process::exit(2);
        }
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
    sampled_percentiles(5000);
    breakdown(500);
}
