//! The report's figures: what each SVG plot shows (built from the runs' series and the
//! relative-fuel figures) and how a plot is embedded (inline SVG, or a warning naming why it
//! could not be drawn).

use std::collections::BTreeSet;
use std::fmt::Write as _;

use multicruise_planner::Protocol;

use super::markup::esc;
use super::paper::PaperResults;
use super::plots::{self, Bar, BarChart, Curve, PlotParams};
use super::sections::protocol_label;
use super::series::{Points, RunSeries};
use super::stats::RelativeFuel;

/// Appends `<figure id>` with the SVG, or a warning "`what`: why".
pub fn embed(h: &mut String, id: &str, what: &str, svg: Result<String, String>) {
    match svg {
        Ok(svg) => {
            let _ = writeln!(
                h,
                "<figure id=\"{}\">{}</figure>",
                esc(id),
                strip_prolog(&svg)
            );
        }
        Err(why) => {
            let _ = writeln!(h, "<p class=\"warn\">{}: {}</p>", esc(what), esc(&why));
        }
    }
}

/// The SVG element without an XML prolog, for inlining.
fn strip_prolog(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    }
}

/// A time-series figure of the simple scenario.
#[derive(Debug, Clone, Copy)]
pub struct SeriesFigure {
    pub id: &'static str,
    pub title: &'static str,
    /// Y-axis label with its unit.
    pub y_label: &'static str,
    /// Smallest y span drawn, in the y unit.
    pub y_min_span: f64,
    pub pick: fn(&RunSeries) -> &Points,
}

/// The simple scenario's figures (the paper's Fig. 4 panels), in order.
pub const SIMPLE_FIGURES: [SeriesFigure; 4] = [
    SeriesFigure {
        id: "plot-distance",
        title: "Distance over time",
        y_label: "distance along the route [m]",
        y_min_span: 1.0,
        pick: |s| &s.distance_m,
    },
    SeriesFigure {
        id: "plot-yaw",
        title: "Yaw over time",
        y_label: "yaw relative to the road [°]",
        y_min_span: 1.0,
        pick: |s| &s.yaw_deg,
    },
    SeriesFigure {
        id: "plot-fuel",
        title: "Cumulative fuel over time",
        y_label: "fuel burnt [g]",
        y_min_span: 1.0,
        pick: |s| &s.fuel_g,
    },
    SeriesFigure {
        id: "plot-fuel-rate",
        title: "Fuel rate over time",
        y_label: "fuel rate [g/s]",
        y_min_span: 0.5,
        pick: |s| &s.fuel_rate_gps,
    },
];

/// Draws figure `f` with one curve per run: MultiCruise solid, the baseline dashed.
pub fn series_plot(
    f: &SeriesFigure,
    runs: &[(Protocol, RunSeries)],
    p: &PlotParams,
) -> Result<String, String> {
    let curves: Vec<Curve> = runs
        .iter()
        .map(|(protocol, s)| {
            let mc = *protocol == Protocol::MultiCruise;
            Curve {
                label: protocol_label(*protocol).to_owned(),
                color: if mc {
                    plots::MULTICRUISE_COLOR
                } else {
                    plots::BASELINE_COLOR
                },
                dashed: !mc,
                points: (f.pick)(s),
            }
        })
        .collect();
    plots::line_plot(f.title, f.y_label, &curves, f.y_min_span, p)
}

/// Traffic levels in the paper's order: moderate before heavy, others after, by name.
fn traffic_order(rel: &[RelativeFuel]) -> Vec<String> {
    let mut traffic: Vec<String> = rel
        .iter()
        .map(|c| c.traffic.clone())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    traffic.sort_by_key(|t| match t.as_str() {
        "moderate" => (0, t.clone()),
        "heavy" => (1, t.clone()),
        _ => (2, t.clone()),
    });
    traffic
}

/// The bar chart of raw relative fuel per map (groups) and traffic level (bars), with the
/// paper's reported figures as markers.
pub fn relative_fuel_chart(rel: &[RelativeFuel], paper: &PaperResults) -> BarChart {
    let maps: Vec<String> = rel
        .iter()
        .map(|c| c.map.clone())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    let traffic = traffic_order(rel);
    let find = |m: &str, t: &str| rel.iter().find(|c| c.map == m && c.traffic == t);
    let bar = |m: &str, t: &str| {
        let c = find(m, t)?;
        let value = c.raw_pct.mean?;
        Some(Bar {
            value,
            spread: c.raw_pct.sd,
        })
    };
    let reported = |m: &str, t: &str| {
        let letter = paper.letter(m)?;
        paper.reported_saving_pct(&letter, t).map(|s| -s)
    };
    BarChart {
        title: "Relative fuel of MultiCruise vs lane following (raw; negative = saving)".into(),
        y_label: "relative fuel [%]".into(),
        categories: maps
            .iter()
            .map(|m| paper.letter(m).unwrap_or_else(|| m.clone()))
            .collect(),
        series: traffic
            .iter()
            .map(|t| {
                let bars = maps.iter().map(|m| bar(m, t)).collect();
                (format!("{t} traffic (mean ± sd)"), bars)
            })
            .collect(),
        markers: Some((
            "paper's reported figure".into(),
            maps.iter()
                .map(|m| traffic.iter().map(|t| reported(m, t)).collect())
                .collect(),
        )),
    }
}
