//! The paper's simple scenario (Section V-C): the plotted runs' headline figures, relative
//! fuel beside the paper's, and the time-series plots from their MCAP files.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use multicruise_planner::Protocol;

use super::protocol_label;
use crate::report::ReportParams;
use crate::report::data::{RunEntry, SuiteData};
use crate::report::figure::{self, SIMPLE_FIGURES};
use crate::report::markup::{esc, num};
use crate::report::paper::{PaperResults, PaperSimple};
use crate::report::series;
use crate::report::table::{Cell, Col, Table};
use crate::scenario::RunSummary;
use crate::stats::relative_pct;

type Run<'a> = (&'a RunEntry, &'a RunSummary);

/// The runs of the simple scenario to plot: the configured seed (else the smallest), one per
/// protocol, from the first traffic level in name order that has that seed.
fn simple_runs<'a>(data: &'a SuiteData, params: &ReportParams) -> (Option<u64>, Vec<Run<'a>>) {
    let all: Vec<_> = data
        .records()
        .filter(|(_, r)| r.map == params.simple_map)
        .collect();
    let seeds: BTreeSet<u64> = all.iter().map(|(_, r)| r.seed).collect();
    let Some(seed) = seeds
        .contains(&params.simple_seed)
        .then_some(params.simple_seed)
        .or(seeds.first().copied())
    else {
        return (None, Vec::new());
    };
    let mut by_protocol: BTreeMap<&str, Run> = BTreeMap::new();
    for (e, r) in all.into_iter().filter(|(_, r)| r.seed == seed) {
        // Name order of the folders makes the traffic level chosen deterministic.
        by_protocol.entry(r.protocol.as_str()).or_insert((e, r));
    }
    // MultiCruise first, then the baseline.
    let mut runs: Vec<_> = by_protocol.into_values().collect();
    runs.sort_by_key(|(_, r)| match r.protocol {
        Protocol::MultiCruise => 0,
        Protocol::LaneFollowing => 1,
        Protocol::LaneFollowingAcc => 2,
    });
    (Some(seed), runs)
}

/// The whole section.
pub fn section(h: &mut String, data: &SuiteData, paper: &PaperResults, params: &ReportParams) {
    let ps = &paper.simple_scenario;
    let _ = write!(
        h,
        "<h2 id=\"simple\">Simple scenario</h2>\n<p class=\"note\">Paper (Section V-C): {} m straight road, {} km/h \
         limit, a slow lead at {} km/h; MultiCruise overtakes with {} lane changes and saves {} % fuel against lane \
         following.</p>\n",
        num(ps.road_length_m, 0),
        num(ps.speed_limit_kmh, 0),
        num(ps.slow_lead_speed_kmh, 0),
        ps.multicruise_lane_changes,
        num(ps.fuel_saving_vs_lane_following_pct, 0)
    );
    let (seed, runs) = simple_runs(data, params);
    let Some(seed) = seed else {
        let _ = writeln!(
            h,
            "<p class=\"warn\">No runs of map “{}” in this suite: the simple scenario's figures cannot be shown.</p>",
            esc(&params.simple_map)
        );
        return;
    };
    if seed != params.simple_seed {
        let _ = writeln!(
            h,
            "<p class=\"warn\">No simple-scenario run with seed {}; showing seed {seed}.</p>",
            params.simple_seed
        );
    }
    h.push_str(&headline(&runs).html());
    relative(h, &runs, ps);
    plots(h, &runs, seed, params);
}

/// Fuel, distance, travel time, lane changes, fuel economy and friction braking of each plotted
/// run.
fn headline(runs: &[Run]) -> Table {
    let mut t = Table::new(vec![
        Col::text("protocol"),
        Col::text("run"),
        Col::text("status"),
        Col::num("fuel", "g"),
        Col::num("KE-corrected fuel", "g"),
        Col::num("distance", "m"),
        Col::num("travel time", "s"),
        Col::num("lane changes", "–"),
        Col::num("fuel economy", "L/100 km"),
        Col::num("friction braking", "kJ"),
    ])
    .id("simple-headline");
    for (e, r) in runs {
        t.row(vec![
            Cell::text(protocol_label(r.protocol)),
            Cell::text(&e.name()),
            Cell::status(&r.status),
            Cell::num(r.fuel_g, 1),
            Cell::num(r.fuel_g_ke_corrected, 1),
            Cell::num(r.distance_m, 0),
            Cell::opt(r.travel_time_s, 1),
            Cell::count(r.lane_changes),
            Cell::opt((r.distance_m > 0.0).then_some(r.l_per_100km), 2),
            Cell::opt(r.brake_energy_j.map(|e| e / 1000.0), 0),
        ]);
    }
    t
}

/// MultiCruise against the baseline beside the paper's figures.
fn relative(h: &mut String, runs: &[Run], ps: &PaperSimple) {
    let of = |p: Protocol| runs.iter().find(|(_, r)| r.protocol == p).map(|(_, r)| *r);
    let (Some(mc), Some(lf)) = (of(Protocol::MultiCruise), of(Protocol::LaneFollowing)) else {
        h.push_str(
            "<p class=\"warn\">The simple scenario needs a run of both protocols for the relative fuel; only one was found.</p>\n",
        );
        return;
    };
    let mut t = Table::new(vec![
        Col::text("figure"),
        Col::plain("measured"),
        Col::plain("paper"),
    ])
    .id("simple-relative")
    .tight_end();
    let paper_rel = format!(
        "{} ({} % saving)",
        crate::report::markup::signed(-ps.fuel_saving_vs_lane_following_pct, 0),
        num(ps.fuel_saving_vs_lane_following_pct, 0)
    );
    t.row(vec![
        Cell::text("relative fuel, raw [%]"),
        Cell::signed(relative_pct(mc.fuel_g, lf.fuel_g), 1),
        Cell::text(&paper_rel).right().rowspan(2),
    ]);
    t.row(vec![
        Cell::text("relative fuel, KE-corrected [%]"),
        Cell::signed(
            relative_pct(mc.fuel_g_ke_corrected, lf.fuel_g_ke_corrected),
            1,
        ),
    ]);
    let dt_s = mc.travel_time_s.zip(lf.travel_time_s).map(|(a, b)| a - b);
    t.row(vec![
        Cell::text("travel time MultiCruise − baseline [s]"),
        Cell::signed(dt_s, 1),
        Cell::text("MultiCruise arrives earlier").right(),
    ]);
    t.row(vec![
        Cell::text("MultiCruise lane changes [–]"),
        Cell::count(mc.lane_changes),
        Cell::count(ps.multicruise_lane_changes),
    ]);
    h.push_str(&t.html());
    if !(mc.ok() && lf.ok()) {
        h.push_str("<p class=\"warn\">At least one of these runs failed: its figures stop at the failure.</p>\n");
    }
}

/// The time-series plots of the runs, from their MCAP files.
fn plots(h: &mut String, runs: &[Run], seed: u64, params: &ReportParams) {
    let mut curves = Vec::new();
    for (e, r) in runs {
        match series::read(&e.mcap_path(), params.sample_rate_hz) {
            Ok(s) => curves.push((r.protocol, s)),
            Err(why) => {
                let _ = writeln!(
                    h,
                    "<p class=\"warn\">No curves for {}: {}</p>",
                    esc(&e.name()),
                    esc(&why)
                );
            }
        }
    }
    if curves.is_empty() {
        h.push_str("<p class=\"warn\">No run.mcap could be read: the paper's figures cannot be drawn.</p>\n");
        return;
    }
    h.push_str("<div class=\"plots\">\n");
    for f in &SIMPLE_FIGURES {
        let svg = figure::series_plot(f, &curves, &params.plots);
        figure::embed(h, f.id, f.title, svg);
    }
    h.push_str("</div>\n");
    let integrated = curves.iter().any(|(_, s)| s.fuel_integrated);
    let _ = writeln!(
        h,
        "<p class=\"note\">Seed {seed}; curves from each run's run.mcap (/ego/state, /ego/fmu) at {} Hz: position, yaw and \
         cumulative fuel sampled at the end of each interval, fuel rate averaged over it.{}</p>",
        num(params.sample_rate_hz, 0),
        if integrated {
            " Cumulative fuel is the integral of fuel_rate (the FMU has no fuel_mass output)."
        } else {
            ""
        }
    );
}
