//! Maps A–F against each baseline: MultiCruise's relative fuel against lane following and
//! against lane following with ACC side by side with the paper's figure, raw, KE-corrected and
//! on the highway segments alone, with the travel-time difference and the fuel–time trade; and
//! the lane changes per segment kind. Every figure is the suite's (results.json `aggregates`,
//! computed in `crate::stats`); without results.json the section says so.

use multicruise_planner::{LanePolicy, Protocol};

use super::map_label;
use super::protocol_label;
use crate::report::data::SuiteData;
use crate::report::paper::PaperResults;
use crate::report::table::{Cell, Col, Table};
use crate::suite::aggregate::{Aggregate, Versus};

/// The baselines, in `Protocol::ALL` order.
fn baselines() -> Vec<Protocol> {
    Protocol::ALL
        .into_iter()
        .filter(|p| p.lane_policy() == LanePolicy::StayInLane)
        .collect()
}

/// The whole section; `simple_map` is left out (it has its own section).
pub fn section(h: &mut String, data: &SuiteData, paper: &PaperResults, simple_map: &str) {
    h.push_str("<h3>MultiCruise against each baseline</h3>\n");
    let Some(res) = &data.results else {
        h.push_str(
            "<p class=\"warn\">No results.json in this folder: the comparison against each \
             baseline, highway-only fuel and the fuel–time trade come from the suite's \
             aggregates.</p>\n",
        );
        return;
    };
    let aggs: Vec<&Aggregate> = res
        .aggregates
        .iter()
        .filter(|a| a.map != simple_map)
        .collect();
    if aggs.is_empty() {
        h.push_str("<p class=\"warn\">No aggregates of maps other than the simple scenario.</p>\n");
        return;
    }
    h.push_str(&versus_table(&aggs, paper).html());
    h.push_str(
        "<p class=\"note\">Relative fuel per seed against the baseline named, mean ± sd over the \
         seeds where both finished ok (negative = MultiCruise uses less fuel). “Highway only”: \
         fuel burnt on the route's highway segments alone. Δt = t<sub>MultiCruise</sub> − \
         t<sub>baseline</sub>. Trade = mean Δfuel / (−mean Δt), raw fuel, in g per second of \
         travel time saved: positive = MultiCruise pays fuel for time (or saves fuel by arriving \
         later), negative = it saves both; empty when |mean Δt| &lt; 1 s.</p>\n",
    );
    h.push_str("<h3>Lane changes per segment kind</h3>\n");
    h.push_str(&lane_change_table(&aggs, paper).html());
    h.push_str(
        "<p class=\"note\">Mean completed lane changes per run, discretionary / mandatory, by the \
         kind of segment where the change started.</p>\n",
    );
}

fn against(a: &Aggregate, b: Protocol) -> Option<&Versus> {
    a.versus.iter().find(|v| v.baseline == b.as_str())
}

fn versus_table(aggs: &[&Aggregate], paper: &PaperResults) -> Table {
    let mut cols = vec![
        Col::text("map"),
        Col::text("traffic"),
        Col::num("paper", "%"),
    ];
    for b in baselines() {
        let name = protocol_label(b);
        cols.extend([
            Col::num("n", "seeds").second_line(name),
            Col::num("raw", "%").second_line(name),
            Col::num("KE-corrected", "%").second_line(name),
            Col::num("highway only", "%").second_line(name),
            Col::num("Δt", "s").second_line(name),
            Col::num("trade", "g/s").second_line(name),
        ]);
    }
    let mut t = Table::new(cols).id("versus-table");
    for a in aggs {
        let mut row = vec![
            Cell::text(&map_label(paper, &a.map)),
            Cell::text(&a.traffic),
            Cell::text(&super::maps::paper_cell(paper, &a.map, &a.traffic)).right(),
        ];
        for b in baselines() {
            match against(a, b) {
                Some(v) => row.extend([
                    Cell::count(v.paired_seeds.len()),
                    Cell::spread(&v.rel_fuel_pct, 2),
                    Cell::spread(&v.rel_fuel_ke_pct, 2),
                    Cell::spread(&v.rel_fuel_highway_pct, 2),
                    Cell::signed(v.travel_time_diff_s.mean, 1),
                    Cell::signed(v.fuel_per_time_saved_g_per_s, 3),
                ]),
                None => {
                    row.push(Cell::text("not run").colspan(6));
                }
            }
        }
        t.row(row);
    }
    t
}

fn lane_change_table(aggs: &[&Aggregate], paper: &PaperResults) -> Table {
    const KINDS: [&str; 4] = ["arterial", "on_ramp", "highway", "off_ramp"];
    let mut cols = vec![
        Col::text("map"),
        Col::text("traffic"),
        Col::text("protocol"),
    ];
    cols.extend(KINDS.map(|k| Col::plain(k).second_line("discr. / mand.")));
    let mut t = Table::new(cols).id("lane-changes-by-kind");
    for a in aggs {
        for p in Protocol::ALL {
            let Some(s) = a.protocols.get(p.as_str()) else {
                continue;
            };
            let mut row = vec![
                Cell::text(&map_label(paper, &a.map)),
                Cell::text(&a.traffic),
                Cell::text(protocol_label(p)),
            ];
            for k in KINDS {
                row.push(match s.lane_changes_by_kind_mean.get(k) {
                    Some(c) => {
                        Cell::text(&format!("{:.1} / {:.1}", c.discretionary, c.mandatory)).right()
                    }
                    None => Cell::empty(),
                });
            }
            t.row(row);
        }
    }
    t
}
