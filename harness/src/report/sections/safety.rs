//! Safety per map × traffic × protocol (collisions, red lights run, smallest gap and time to collision,
//! fallback ticks, lane changes) and the list of failed runs with their errors.

use super::{map_label, protocol_label};
use crate::report::data::SuiteData;
use crate::report::paper::PaperResults;
use crate::report::stats;
use crate::report::table::{Cell, Col, Table};

const NOTE: &str = "<p class=\"note\">Over the seeds of each row: collisions, red lights run (stop lines crossed on red; such a run is failed), fallback ticks and lane changes summed; \
     min gap (to the vehicle ahead) and min TTC (time to collision) the smallest of any run; “—” = never a vehicle \
     ahead closing in.</p>\n";

/// The whole section.
pub fn section(h: &mut String, data: &SuiteData, paper: &PaperResults) {
    h.push_str("<h2 id=\"safety\">Safety</h2>\n");
    h.push_str(&safety_table(data, paper).html());
    h.push_str(NOTE);
    h.push_str("<h3>Failed runs</h3>\n");
    let failed = failed_runs(data);
    if failed.is_empty() {
        h.push_str("<p>None: every run finished with status ok.</p>\n");
        return;
    }
    let mut t = Table::new(vec![Col::text("run"), Col::text("error")]).id("failed-runs");
    for (name, why) in failed {
        t.row(vec![Cell::text(&name), Cell::text(&why)]);
    }
    h.push_str(&t.html());
}

fn safety_table(data: &SuiteData, paper: &PaperResults) -> Table {
    let mut t = Table::new(vec![
        Col::text("map"),
        Col::text("traffic"),
        Col::text("protocol"),
        Col::num("runs", "–"),
        Col::num("failed runs", "–"),
        Col::num("collisions", "–"),
        Col::num("red lights run", "–"),
        Col::num("min gap", "m"),
        Col::num("min TTC", "s"),
        Col::num("fallback ticks", "–").second_line("(of planner ticks)"),
        Col::num("lane changes", "–"),
        Col::num("aborted lane changes", "–"),
    ])
    .id("safety-table");
    for r in stats::safety(data) {
        t.row(vec![
            Cell::text(&map_label(paper, &r.map)),
            Cell::text(&r.traffic),
            Cell::text(protocol_label(r.protocol)),
            Cell::count(r.runs),
            Cell::flagged(r.failed as u64),
            Cell::flagged(r.collisions as u64),
            Cell::flagged(r.red_lights_run),
            Cell::opt(r.min_gap_m, 1),
            Cell::opt(r.min_ttc_s, 1),
            Cell::text(&format!("{} ({})", r.fallback_ticks, r.planner_ticks)).right(),
            Cell::count(r.lane_changes),
            Cell::count(r.aborted_lane_changes),
        ]);
    }
    t
}

/// Every run that did not finish ok, with why: failed summaries, unreadable summaries and
/// runs the suite recorded without a summary.
fn failed_runs(data: &SuiteData) -> Vec<(String, String)> {
    data.runs
        .iter()
        .filter_map(|e| match &e.record {
            Ok(r) if r.ok() => None,
            Ok(r) => Some((
                e.name(),
                r.error
                    .clone()
                    .unwrap_or_else(|| format!("status “{}”, no error recorded", r.status)),
            )),
            Err(why) => Some((e.name(), why.clone())),
        })
        .chain(data.runs_without_summary())
        .collect()
}
