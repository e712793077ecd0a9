//! The maps against the paper's Table I: route length, highway length and speed limit and
//! signalised intersections, as each run's summary records its map's route
//! ([`crate::scenario::RouteFacts`]), beside the paper's figures and the distance driven.

use std::collections::BTreeSet;
use std::fmt::Write as _;

use super::map_label;
use crate::report::data::SuiteData;
use crate::report::markup::{esc, list};
use crate::report::paper::{PaperMap, PaperResults};
use crate::report::stats::RelativeFuel;
use crate::report::table::{Cell, Col, Table};
use crate::scenario::{RouteFacts, RunSummary};
use crate::stats::spread::mean;
use crate::stats::units::{M_PER_KM, mps_to_kmh};

/// The Table I comparison of every map that has a relative-fuel row.
pub fn section(h: &mut String, data: &SuiteData, paper: &PaperResults, rel: &[RelativeFuel]) {
    h.push_str("<h3>Maps against the paper's Table I</h3>\n");
    let mut t = Table::new(vec![
        Col::text("map"),
        Col::num("overall, paper", "km"),
        Col::num("route length, map", "km"),
        Col::num("distance driven, mean", "km"),
        Col::num("highway, paper", "km"),
        Col::num("highway, map", "km"),
        Col::num("highway limit, paper", "km/h"),
        Col::num("highway limit, map", "km/h"),
        Col::num("intersections, paper", "–"),
        Col::num("signals, map", "–"),
    ])
    .id("table-one");
    let maps: BTreeSet<&str> = rel.iter().map(|c| c.map.as_str()).collect();
    let mut without_route = Vec::new();
    for m in maps {
        let recs: Vec<&RunSummary> = data
            .records()
            .map(|(_, r)| r)
            .filter(|r| r.map == m)
            .collect();
        if recs.iter().all(|r| r.route.is_none()) {
            without_route.push(m);
        }
        let p = paper.letter(m).and_then(|l| paper.maps.get(&l).cloned());
        t.row(row(&map_label(paper, m), &recs, p.as_ref()));
    }
    h.push_str(&t.html());
    if !without_route.is_empty() {
        let _ = writeln!(
            h,
            "<p class=\"warn\">No route facts (summary.json “route”) in the summaries of {}: \
             written by an older version, or the map did not load; map columns left empty.</p>",
            esc(&list(without_route))
        );
    }
}

/// One map's row from its runs' summaries and the paper's Table I entry.
fn row(label: &str, recs: &[&RunSummary], p: Option<&PaperMap>) -> Vec<Cell> {
    let route: Option<&RouteFacts> = recs.iter().find_map(|r| r.route.as_ref());
    // Summaries older than `route` still carry the route length.
    let route_m = route
        .map(|f| f.length_m)
        .or_else(|| recs.iter().map(|r| r.route_length_m).find(|l| *l > 0.0));
    let driven_km = mean(
        recs.iter()
            .filter(|r| r.ok())
            .map(|r| r.distance_m / M_PER_KM),
    );
    vec![
        Cell::text(label),
        Cell::opt(p.map(|p| p.overall_km), 2),
        Cell::opt(route_m.map(|l| l / M_PER_KM), 2),
        Cell::opt(driven_km, 2),
        Cell::opt(p.map(|p| p.highway_km), 2),
        Cell::opt(route.map(|f| f.highway_m / M_PER_KM), 2),
        Cell::opt(p.map(|p| p.highway_limit_kmh), 0),
        Cell::opt(
            route
                .and_then(|f| f.highway_speed_limit_mps)
                .map(mps_to_kmh),
            0,
        ),
        p.map_or_else(|| Cell::count("—"), |p| Cell::count(p.intersections)),
        route.map_or_else(|| Cell::count("—"), |f| Cell::count(f.signals)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A summary as an older version wrote it: only the fields every version has.
    fn summary(extra: &str) -> RunSummary {
        let json = format!(
            r#"{{"map": "map_b", "traffic": "heavy", "protocol": "lane-following", "seed": 1,
                "status": "ok", "fuel_g": 900.0, "fuel_g_ke_corrected": 890.0,
                "distance_m": 17330.0, "route_length_m": 17330.0 {extra}}}"#
        );
        serde_json::from_str(&json).expect("summary parses")
    }

    fn texts(cells: &[Cell]) -> Vec<String> {
        let mut t = Table::default();
        t.row(cells.to_vec());
        let h = t.html();
        h.split("</td>")
            .filter_map(|c| c.rsplit('>').next())
            .map(str::to_owned)
            .filter(|c| !c.trim().is_empty())
            .collect()
    }

    #[test]
    fn the_map_columns_come_from_the_summarys_route_facts() {
        let r = summary(
            r#", "route": {"length_m": 17330.0, "highway_m": 9860.0,
                "highway_speed_limit_mps": 29.166666666666664, "signals": 10}"#,
        );
        let cells = texts(&row("B (map_b)", &[&r], None));
        assert_eq!(
            cells,
            [
                "B (map_b)",
                "—",
                "17.33",
                "17.33",
                "—",
                "9.86",
                "—",
                "105",
                "—",
                "10"
            ]
        );
    }

    #[test]
    fn an_older_summary_without_route_facts_leaves_the_map_columns_empty() {
        let r = summary("");
        assert!(r.route.is_none());
        let cells = texts(&row("B (map_b)", &[&r], None));
        assert_eq!(
            cells,
            [
                "B (map_b)",
                "—",
                "17.33",
                "17.33",
                "—",
                "—",
                "—",
                "—",
                "—",
                "—"
            ]
        );
    }
}
