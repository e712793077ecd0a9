//! Scenarios outside the paper (the disturbed maps of `maps/disturbed/`, any other map that is
//! neither the simple scenario nor one of Maps A–F) and the unsteady-lead sweep
//! (`suite --lead-amplitudes-mps`): MultiCruise against each baseline, raw and KE-corrected,
//! with travel time and friction-brake energy; for a sweep, relative fuel against the lead's
//! amplitude as a plot (one curve per baseline) and a table.
//!
//! The relative figures are the suite's aggregates (results.json `aggregates[].versus`, computed
//! in `crate::suite::aggregate` through `crate::stats`), grouped per map × traffic × amplitude;
//! without a results.json the section says so. Brake energy is the mean of the ok runs'
//! `brake_energy_j` of the same group.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use multicruise_planner::Protocol;
use plotters::style::RGBColor;

use super::protocol_label;
use crate::lead_amplitude::LeadAmplitude;
use crate::report::ReportParams;
use crate::report::data::SuiteData;
use crate::report::figure;
use crate::report::markup::esc;
use crate::report::paper::PaperResults;
use crate::report::plots::{self, Curve};
use crate::report::series::Points;
use crate::report::table::{Cell, Col, Table};
use crate::stats::spread::mean;
use crate::suite::aggregate::{Aggregate, Versus};
use crate::suite::results::Results;

/// Colours of the baselines' curves, in `Protocol::ALL` order of the baselines.
const BASELINE_COLORS: [RGBColor; 2] = [plots::BASELINE_COLOR, RGBColor(46, 139, 87)];

/// Whether `map` (a file stem of results.json) is outside the paper's scenarios.
fn outside_paper(map: &str, paper: &PaperResults, params: &ReportParams) -> bool {
    map != params.simple_map && paper.letter(map).is_none()
}

/// The whole section (nothing when the suite ran no such scenario).
pub fn section(h: &mut String, data: &SuiteData, paper: &PaperResults, params: &ReportParams) {
    let names: Vec<&str> = data
        .records()
        .map(|(_, r)| r.map.as_str())
        .filter(|m| outside_paper(m, paper, params))
        .collect();
    let Some(res) = &data.results else {
        if !names.is_empty() {
            h.push_str("<h2 id=\"disturbed\">Disturbed and other scenarios</h2>\n");
            h.push_str(
                "<p class=\"warn\">This folder has runs of maps outside the paper but no \
                 readable results.json: their comparison needs the suite's aggregates.</p>\n",
            );
        }
        return;
    };
    let aggs: Vec<&Aggregate> = res
        .aggregates
        .iter()
        .filter(|a| outside_paper(&a.map, paper, params))
        .collect();
    if aggs.is_empty() {
        return;
    }
    h.push_str("<h2 id=\"disturbed\">Disturbed and other scenarios</h2>\n");
    h.push_str(
        "<p class=\"note\">Maps outside the paper's simple scenario and Maps A–F (e.g. \
         <code>maps/disturbed/</code>): MultiCruise against each baseline over the seeds both \
         finished, mean ± sd; relative fuel = (MultiCruise − baseline) / baseline, \
         <b>negative = MultiCruise saves fuel</b>. Δt &gt; 0: MultiCruise arrives later. Brake \
         energy: mean friction-brake energy of the ok runs.</p>\n",
    );
    let plain: Vec<&Aggregate> = aggs
        .iter()
        .copied()
        .filter(|a| a.lead_amplitude_mps.is_none())
        .collect();
    if !plain.is_empty() {
        h.push_str("<h3>Scenarios</h3>\n");
        h.push_str(&versus_table("disturbed-table", &plain, res, false).html());
    }
    let mut sweeps: BTreeMap<(&str, &str), Vec<&Aggregate>> = BTreeMap::new();
    for a in aggs.iter().filter(|a| a.lead_amplitude_mps.is_some()) {
        sweeps.entry((&a.map, &a.traffic)).or_default().push(a);
    }
    for ((map, traffic), group) in sweeps {
        sweep(h, map, traffic, &group, res, params);
    }
}

/// One sweep (a map × traffic level over amplitudes): the plot and the table.
fn sweep(
    h: &mut String,
    map: &str,
    traffic: &str,
    group: &[&Aggregate],
    res: &Results,
    params: &ReportParams,
) {
    let _ = writeln!(
        h,
        "<h3>Unsteady-lead sweep: {} ({})</h3>",
        esc(map),
        esc(traffic)
    );
    h.push_str(
        "<p class=\"note\">The scripted lead's speed oscillates with the amplitude on the \
         x axis (0 = steady; <code>multicruise suite --lead-amplitudes-mps</code>). Solid: raw \
         fuel; dashed: KE-corrected.</p>\n",
    );
    let curves = sweep_points(group);
    let drawn: Vec<Curve> = curves
        .iter()
        .enumerate()
        .flat_map(|(i, (label, raw, ke))| {
            let color = BASELINE_COLORS[i % BASELINE_COLORS.len()];
            [
                Curve {
                    label: format!("vs {label}, raw"),
                    color,
                    dashed: false,
                    points: raw,
                },
                Curve {
                    label: format!("vs {label}, KE-corrected"),
                    color,
                    dashed: true,
                    points: ke,
                },
            ]
        })
        .collect();
    let svg = plots::points_plot(
        "Relative fuel of MultiCruise against the lead's amplitude",
        "lead speed amplitude [m/s]",
        "relative fuel [%] (negative = saving)",
        &drawn,
        2.0,
        &params.plots,
    );
    let id = format!("plot-sweep-{map}-{traffic}");
    figure::embed(h, &id, "sweep plot", svg);
    let table_id = format!("sweep-table-{map}-{traffic}");
    h.push_str(&versus_table(&table_id, group, res, true).html());
}

/// One baseline's curves: (label, raw points, KE-corrected points), x = amplitude [m/s].
type BaselineCurves = (String, Points, Points);

/// Per baseline (in `Protocol::ALL` order) the mean relative fuel at each amplitude.
fn sweep_points(group: &[&Aggregate]) -> Vec<BaselineCurves> {
    let mut out: Vec<BaselineCurves> = Vec::new();
    for p in Protocol::ALL
        .into_iter()
        .filter(|p| *p != Protocol::MultiCruise)
    {
        let (mut raw, mut ke) = (Points::new(), Points::new());
        for a in group {
            let (Some(x), Some(v)) = (a.lead_amplitude_mps, baseline(a, p)) else {
                continue;
            };
            if let Some(y) = v.rel_fuel_pct.mean {
                raw.push((x.mps(), y));
            }
            if let Some(y) = v.rel_fuel_ke_pct.mean {
                ke.push((x.mps(), y));
            }
        }
        if !raw.is_empty() || !ke.is_empty() {
            out.push((protocol_label(p).to_owned(), raw, ke));
        }
    }
    out
}

fn baseline(a: &Aggregate, p: Protocol) -> Option<&Versus> {
    a.versus.iter().find(|v| v.baseline == p.as_str())
}

/// Mean friction-brake energy [kJ] of the ok runs of `protocol` in the group of `a`.
fn brake_kj(res: &Results, a: &Aggregate, protocol: &str) -> Option<f64> {
    mean(
        res.runs
            .iter()
            .filter(|r| r.is_ok())
            .filter(|r| {
                r.key.map == a.map
                    && r.key.traffic == a.traffic
                    && r.key.lead_amplitude_mps == a.lead_amplitude_mps
                    && r.key.protocol == protocol
            })
            .filter_map(|r| r.metrics.as_ref()?.brake_energy_j),
    )
    .map(|j| j / 1000.0)
}

/// One row per aggregate × baseline: MultiCruise against it.
fn versus_table(id: &str, aggs: &[&Aggregate], res: &Results, by_amplitude: bool) -> Table {
    let mut cols = vec![Col::text("map"), Col::text("traffic")];
    if by_amplitude {
        cols.push(Col::num("lead amplitude", "m/s"));
    }
    cols.extend([
        Col::text("baseline"),
        Col::num("n", "seeds"),
        Col::num("fuel MultiCruise", "g"),
        Col::num("fuel baseline", "g"),
        Col::num("relative fuel, raw", "%").second_line("mean ± sd"),
        Col::num("relative fuel, KE-corrected", "%").second_line("mean ± sd"),
        Col::num("Δt MultiCruise − baseline", "s"),
        Col::num("brake energy MultiCruise", "kJ"),
        Col::num("brake energy baseline", "kJ"),
        Col::num("failed runs", "–"),
    ]);
    let mut t = Table::new(cols).id(id);
    let mc = Protocol::MultiCruise.as_str();
    for a in aggs {
        for v in &a.versus {
            let base = a.protocols.get(&v.baseline);
            let mut row = vec![Cell::text(&a.map), Cell::text(&a.traffic)];
            if by_amplitude {
                row.push(Cell::opt(a.lead_amplitude_mps.map(LeadAmplitude::mps), 1));
            }
            let label = Protocol::ALL
                .into_iter()
                .find(|p| p.as_str() == v.baseline)
                .map_or_else(|| v.baseline.clone(), |p| protocol_label(p).to_owned());
            row.extend([
                Cell::text(&label),
                Cell::count(v.paired_seeds.len()),
                Cell::opt(a.multicruise.fuel_g_mean, 1),
                Cell::opt(base.and_then(|b| b.fuel_g_mean), 1),
                Cell::spread(&v.rel_fuel_pct, 2),
                Cell::spread(&v.rel_fuel_ke_pct, 2),
                Cell::spread(&v.travel_time_diff_s, 1),
                Cell::opt(brake_kj(res, a, mc), 0),
                Cell::opt(brake_kj(res, a, &v.baseline), 0),
                Cell::count(a.failed_runs),
            ]);
            t.row(row);
        }
    }
    t
}
