//! Maps A–F: MultiCruise's relative fuel per map × traffic level beside the paper's reported
//! figures, the bar chart of it, the comparison against each baseline ([`super::versus`]) and
//! the maps against the paper's Table I.

use std::fmt::Write as _;

use super::map_label;
use crate::report::ReportParams;
use crate::report::data::SuiteData;
use crate::report::figure;
use crate::report::markup::{esc, list, num, signed};
use crate::report::paper::PaperResults;
use crate::report::plots::{self, PlotParams};
use crate::report::stats::{self, RelativeFuel};
use crate::report::table::{Cell, Col, Table};

/// The whole section.
pub fn section(h: &mut String, data: &SuiteData, paper: &PaperResults, params: &ReportParams) {
    h.push_str("<h2 id=\"maps\">Maps A–F</h2>\n");
    let swept: std::collections::BTreeSet<String> = data
        .records()
        .filter(|(_, r)| r.lead_amplitude_mps.is_some())
        .map(|(_, r)| r.map.clone())
        .collect();
    let mut rel: Vec<RelativeFuel> = stats::relative_fuel(data)
        .into_iter()
        // A sweep's runs differ by more than map × traffic: shown per amplitude in
        // `disturbed` (which also compares maps outside the paper against every baseline).
        .filter(|c| c.map != params.simple_map && !swept.contains(&c.map))
        .collect();
    if let Some(res) = &data.results {
        stats::apply_suite_aggregates(&mut rel, res);
    }
    if rel.is_empty() {
        h.push_str("<p class=\"warn\">No runs of maps other than the simple scenario (and the unsteady-lead sweep) in this suite.</p>\n");
        return;
    }
    h.push_str("<h3>Relative fuel of MultiCruise against lane following</h3>\n");
    h.push_str(&relative_fuel_table(&rel, paper).html());
    let _ = writeln!(
        h,
        "<p class=\"note\">Source of the relative figures: {}.</p>",
        source_of_figures(&rel)
    );
    if !paper.reported_qualitative.is_empty() {
        h.push_str("<p class=\"note\">The paper also states: ");
        h.push_str(&esc(&paper.reported_qualitative.join("; ")));
        h.push_str(".</p>\n");
    }
    // The default geometry, not `params.plots`: as the report has always drawn it.
    let chart = plots::bar_chart(
        &figure::relative_fuel_chart(&rel, paper),
        &PlotParams::default(),
    );
    figure::embed(h, "plot-maps", "bar chart", chart);
    super::versus::section(h, data, paper, &params.simple_map);
    super::table_one::section(h, data, paper, &rel);
}

/// The paper's figure for a map × traffic level: its reported saving negated, or why none.
pub(super) fn paper_cell(paper: &PaperResults, map: &str, traffic: &str) -> String {
    let letter = paper.letter(map);
    let reported = letter
        .as_deref()
        .and_then(|l| paper.reported_saving_pct(l, traffic));
    match (letter.is_some(), reported) {
        (_, Some(s)) => format!("{} ({} % saving)", signed(-s, 1), num(s, 1)),
        (true, None) => "not reported (saves fuel)".into(),
        (false, None) => "—".into(),
    }
}

fn relative_fuel_table(rel: &[RelativeFuel], paper: &PaperResults) -> Table {
    let mut t = Table::new(vec![
        Col::text("map"),
        Col::text("traffic"),
        Col::num("n", "seeds"),
        Col::num("mean fuel MultiCruise", "g"),
        Col::num("mean fuel baseline", "g"),
        Col::num("relative fuel, raw", "%").second_line("mean ± sd"),
        Col::num("relative fuel, KE-corrected", "%").second_line("mean ± sd"),
        Col::num("paper", "%"),
        Col::text("left out"),
    ])
    .id("maps-table");
    for c in rel {
        let left_out = if c.unpaired_seeds.is_empty() {
            String::new()
        } else {
            format!(
                "seeds {} (a protocol missing or failed)",
                list(&c.unpaired_seeds)
            )
        };
        t.row(vec![
            Cell::text(&map_label(paper, &c.map)),
            Cell::text(&c.traffic),
            Cell::count(c.paired_seeds.len()),
            Cell::opt(c.mean_fuel_g.map(|f| f.0), 1),
            Cell::opt(c.mean_fuel_g.map(|f| f.1), 1),
            Cell::spread(&c.raw_pct, 2),
            Cell::spread(&c.ke_corrected_pct, 2),
            Cell::text(&paper_cell(paper, &c.map, &c.traffic)).right(),
            Cell::text(&left_out),
        ]);
    }
    t
}

/// Where the relative figures come from: the suite's aggregates or the summaries.
fn source_of_figures(rel: &[RelativeFuel]) -> String {
    let from_suite = rel.iter().filter(|c| c.from_suite).count();
    match (from_suite, rel.len()) {
        (0, _) => "computed here from the runs' summary.json files".to_owned(),
        (n, m) if n == m => "the suite's aggregates (results.json)".to_owned(),
        (n, m) => format!(
            "the suite's aggregates (results.json) for {n} of {m} rows, the others computed here from summary.json"
        ),
    }
}
