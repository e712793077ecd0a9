//! The report document: one HTML file with inline CSS and inline SVG.
//!
//! Sections: what was run (maps, traffic, seeds, protocols, FMU, fuel table), the simple
//! scenario (plots and headline numbers beside the paper's), Maps A–F (relative fuel and
//! Table I beside the paper's, bar chart), safety, timing. A section that has nothing to show
//! says why instead of failing.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use multicruise_world::{Map, SegmentKind};

use super::ReportParams;
use super::data::{FmuRecord, RunEntry, RunRecord, SuiteData};
use super::paper::PaperResults;
use super::plots::{self, Bar, BarChart, Curve};
use super::series::{self, RunSeries};
use super::stats::{self, LANE_FOLLOWING, MULTICRUISE, RelativeFuel};
use crate::stats::{Spread, relative_pct};

const CSS: &str = r#"
body{font-family:"DejaVu Sans",Helvetica,Arial,sans-serif;color:#1d1d1d;margin:24px auto;max-width:1180px;padding:0 16px;line-height:1.4;font-size:14px}
h1{font-size:24px;margin:0 0 4px}h2{font-size:19px;margin:28px 0 8px;border-bottom:2px solid #1f67b3;padding-bottom:3px}
h3{font-size:15px;margin:18px 0 6px}
table{border-collapse:collapse;margin:6px 0 12px;font-size:13px}
th,td{border:1px solid #c8c8c8;padding:3px 8px;text-align:right;vertical-align:top}
th{background:#eef2f7;font-weight:600}
td.l,th.l{text-align:left}
tr:nth-child(even) td{background:#fafafa}
.note{color:#555;font-size:12.5px;margin:4px 0 10px}
.warn{background:#fff4e0;border-left:4px solid #e08a00;padding:6px 10px;margin:8px 0}
.bad{color:#b00020;font-weight:600}
.plots{display:flex;flex-wrap:wrap;gap:10px}
.plots figure{margin:0}
figure svg{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:12px;color:#555}
code{font-size:12.5px;background:#f3f3f3;padding:0 3px}
"#;

/// Escapes text for HTML content and attribute values.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// A number with `prec` decimals, the minus sign typeset as U+2212.
fn num(x: f64, prec: usize) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    let s = format!("{x:.prec$}");
    // "-0.0" → "0.0"
    let s = if s
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_owned()
    } else {
        s
    };
    s.replace('-', "−")
}

fn opt(x: Option<f64>, prec: usize) -> String {
    x.map_or_else(|| "—".into(), |v| num(v, prec))
}

/// A number with an explicit sign ("+1.2", "−1.2"); a figure that rounds to zero has none.
fn signed(x: f64, prec: usize) -> String {
    let s = num(x, prec);
    let zero = s.chars().all(|c| c == '0' || c == '.');
    if x > 0.0 && !zero { format!("+{s}") } else { s }
}

fn spread_cell(s: &Spread) -> String {
    match (s.mean, s.sd) {
        (None, _) => "—".into(),
        (Some(mean), Some(sd)) => format!("{} ± {}", signed(mean, 2), num(sd, 2)),
        (Some(mean), None) => signed(mean, 2),
    }
}

fn protocol_label(p: &str) -> &str {
    match p {
        MULTICRUISE => "MultiCruise",
        LANE_FOLLOWING => "lane following (baseline)",
        other => other,
    }
}

/// Renders the whole report.
pub fn render(data: &SuiteData, paper: &PaperResults, params: &ReportParams) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n");
    h.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    h.push_str("<title>MultiCruise validation report</title>\n<style>");
    h.push_str(CSS);
    h.push_str("</style></head><body>\n");
    header(&mut h, data, paper);
    simple_section(&mut h, data, paper, params);
    maps_section(&mut h, data, paper, params);
    safety_section(&mut h, data, paper);
    timing_section(&mut h, data);
    h.push_str("</body></html>\n");
    h
}

fn header(h: &mut String, data: &SuiteData, paper: &PaperResults) {
    let recs: Vec<&RunRecord> = data.records().map(|(_, r)| r).collect();
    let set = |f: &dyn Fn(&RunRecord) -> String| recs.iter().map(|r| f(r)).collect::<BTreeSet<_>>();
    let maps = set(&|r| r.map.clone());
    let traffic = set(&|r| r.traffic.clone());
    let protocols = set(&|r| protocol_label(&r.protocol).to_owned());
    let seeds: BTreeSet<u64> = recs.iter().map(|r| r.seed).collect();
    let ok = recs.iter().filter(|r| r.ok()).count();
    let total = data.runs.len() + data.runs_without_summary().len();
    let failed = total - ok;
    let join = |s: &BTreeSet<String>| esc(&s.iter().cloned().collect::<Vec<_>>().join(", "));
    let _ = write!(
        h,
        "<h1>MultiCruise validation report</h1>\n<p class=\"note\">Suite folder <code>{}</code>. Eco-lane selection \
         (MultiCruise) against lane following on the paper's scenarios; paper figures from {}.</p>\n",
        esc(&data.dir.display().to_string()),
        esc(&paper.source)
    );
    h.push_str("<h2>What was run</h2>\n<table>\n");
    let _ = write!(
        h,
        "<tr><th class=\"l\">runs</th><td class=\"l\">{} ({} ok{})</td></tr>\n\
         <tr><th class=\"l\">maps</th><td class=\"l\">{}</td></tr>\n\
         <tr><th class=\"l\">traffic levels</th><td class=\"l\">{}</td></tr>\n\
         <tr><th class=\"l\">seeds</th><td class=\"l\">{}</td></tr>\n\
         <tr><th class=\"l\">protocols</th><td class=\"l\">{}</td></tr>\n",
        total,
        ok,
        if failed > 0 {
            format!(", <span class=\"bad\">{failed} failed</span>")
        } else {
            String::new()
        },
        join(&maps),
        join(&traffic),
        esc(&seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", ")),
        join(&protocols),
    );
    h.push_str("</table>\n");
    if let Some(res) = &data.results
        && !res.complete
    {
        let _ = writeln!(
            h,
            "<p class=\"warn\">The suite is incomplete: results.json lists {} of {} planned runs.</p>",
            res.runs.len(),
            res.runs_planned
        );
    }

    // FMU identities and fuel tables, with how many runs used each.
    let mut fmus: BTreeMap<Option<&FmuRecord>, usize> = BTreeMap::new();
    let mut tables: BTreeMap<&str, usize> = BTreeMap::new();
    for r in &recs {
        *fmus.entry(r.fmu.as_ref()).or_default() += 1;
        *tables.entry(r.fuel_table.as_str()).or_default() += 1;
    }
    h.push_str("<h3>Vehicle FMU</h3>\n");
    if fmus.keys().flatten().count() > 1 {
        h.push_str("<p class=\"warn\">The runs did not all use the same FMU.</p>\n");
    }
    h.push_str(
        "<table id=\"fmu\"><tr><th class=\"l\">path</th><th class=\"l\">model name</th><th class=\"l\">GUID</th>\
         <th class=\"l\">backend</th><th>runs</th></tr>\n",
    );
    for (f, n) in &fmus {
        match f {
            Some(f) => {
                let _ = writeln!(
                    h,
                    "<tr><td class=\"l\"><code>{}</code></td><td class=\"l\">{}</td><td class=\"l\"><code>{}</code></td>\
                     <td class=\"l\">{}</td><td>{n}</td></tr>",
                    esc(&f.path.display().to_string()),
                    esc(&f.model_name),
                    esc(&f.guid),
                    esc(&f.backend)
                );
            }
            None => {
                let _ = writeln!(
                    h,
                    "<tr><td class=\"l\" colspan=\"4\">none recorded (the run failed before the FMU was \
                     instantiated)</td><td>{n}</td></tr>"
                );
            }
        }
    }
    h.push_str("</table>\n<h3>Planner fuel table</h3>\n<table><tr><th class=\"l\">fuel table F(v, a) [g/s]</th><th>runs</th></tr>\n");
    for (t, n) in &tables {
        let name = if t.is_empty() {
            "none recorded (run failed before loading it)"
        } else {
            t
        };
        let _ = writeln!(h, "<tr><td class=\"l\">{}</td><td>{n}</td></tr>", esc(name));
    }
    h.push_str("</table>\n");
    h.push_str(
        "<p class=\"note\"><b>Sign convention.</b> Relative fuel = (fuel<sub>MultiCruise</sub> − \
         fuel<sub>lane following</sub>) / fuel<sub>lane following</sub> · 100 %, per seed, then mean ± sample \
         standard deviation over the seeds with an ok run of both protocols (n). <b>Negative = MultiCruise uses \
         less fuel.</b> The paper reports savings as positive percentages; they are shown here negated \
         (a reported 7.2 % saving appears as −7.2 %). “KE-corrected” uses fuel_g_ke_corrected: fuel adjusted \
         for the difference in kinetic energy between the start and end of the run.</p>\n",
    );
}

/// The runs of the simple scenario to plot: the configured seed (else the smallest), one per
/// protocol, from the first traffic level in name order that has that seed.
fn simple_runs<'a>(
    data: &'a SuiteData,
    params: &ReportParams,
) -> (Option<u64>, Vec<(&'a RunEntry, &'a RunRecord)>) {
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
    let mut by_protocol: BTreeMap<&str, (&RunEntry, &RunRecord)> = BTreeMap::new();
    for (e, r) in all.into_iter().filter(|(_, r)| r.seed == seed) {
        // Name order of the folders makes the traffic level chosen deterministic.
        by_protocol.entry(r.protocol.as_str()).or_insert((e, r));
    }
    // MultiCruise first, then the baseline, then anything else.
    let mut runs: Vec<_> = by_protocol.into_values().collect();
    runs.sort_by_key(|(_, r)| match r.protocol.as_str() {
        MULTICRUISE => 0,
        LANE_FOLLOWING => 1,
        _ => 2,
    });
    (Some(seed), runs)
}

fn simple_section(h: &mut String, data: &SuiteData, paper: &PaperResults, params: &ReportParams) {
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
    // Headline numbers.
    h.push_str(
        "<table id=\"simple-headline\"><tr><th class=\"l\">protocol</th><th class=\"l\">run</th><th class=\"l\">status</th>\
         <th>fuel [g]</th><th>KE-corrected fuel [g]</th><th>distance [m]</th><th>travel time [s]</th>\
         <th>lane changes [–]</th><th>fuel economy [L/100 km]</th></tr>\n",
    );
    for (e, r) in &runs {
        let l100 = if r.distance_m > 0.0 {
            crate::stats::units::l_per_100km(
                crate::stats::units::fuel_volume_l(
                    r.fuel_g,
                    crate::stats::units::FUEL_DENSITY_G_PER_L,
                ),
                r.distance_m,
            )
        } else {
            f64::NAN
        };
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(protocol_label(&r.protocol)),
            esc(&e.name()),
            status_cell(r),
            num(r.fuel_g, 1),
            num(r.fuel_g_ke_corrected, 1),
            num(r.distance_m, 0),
            opt(r.travel_time_s, 1),
            r.lane_changes,
            num(l100, 2)
        );
    }
    h.push_str("</table>\n");
    let mc = runs
        .iter()
        .find(|(_, r)| r.protocol == MULTICRUISE)
        .map(|(_, r)| *r);
    let lf = runs
        .iter()
        .find(|(_, r)| r.protocol == LANE_FOLLOWING)
        .map(|(_, r)| *r);
    match (mc, lf) {
        (Some(mc), Some(lf)) => {
            let raw = relative_pct(mc.fuel_g, lf.fuel_g);
            let ke = relative_pct(mc.fuel_g_ke_corrected, lf.fuel_g_ke_corrected);
            let paper_rel = -ps.fuel_saving_vs_lane_following_pct;
            let dt = mc.travel_time_s.zip(lf.travel_time_s).map(|(a, b)| a - b);
            let _ = writeln!(
                h,
                "<table id=\"simple-relative\"><tr><th class=\"l\">figure</th><th>measured</th><th>paper</th></tr>\n\
                 <tr><td class=\"l\">relative fuel, raw [%]</td><td>{}</td><td rowspan=\"2\">{} ({} % saving)</td></tr>\n\
                 <tr><td class=\"l\">relative fuel, KE-corrected [%]</td><td>{}</td></tr>\n\
                 <tr><td class=\"l\">travel time MultiCruise − baseline [s]</td><td>{}</td><td>MultiCruise arrives earlier</td></tr>\n\
                 <tr><td class=\"l\">MultiCruise lane changes [–]</td><td>{}</td><td>{}</td></tr></table>",
                raw.map_or("—".into(), |v| signed(v, 1)),
                signed(paper_rel, 0),
                num(ps.fuel_saving_vs_lane_following_pct, 0),
                ke.map_or("—".into(), |v| signed(v, 1)),
                dt.map_or("—".into(), |v| signed(v, 1)),
                mc.lane_changes,
                ps.multicruise_lane_changes
            );
            if !(mc.ok() && lf.ok()) {
                h.push_str("<p class=\"warn\">At least one of these runs failed: its figures stop at the failure.</p>\n");
            }
        }
        _ => h.push_str(
            "<p class=\"warn\">The simple scenario needs a run of both protocols for the relative fuel; only one was found.</p>\n",
        ),
    }
    // Plots.
    let mut series: Vec<(&RunRecord, RunSeries)> = Vec::new();
    for (e, r) in &runs {
        match series::read(&e.mcap_path(), params.sample_rate_hz) {
            Ok(s) => series.push((r, s)),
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
    if series.is_empty() {
        h.push_str("<p class=\"warn\">No run.mcap could be read: the paper's figures cannot be drawn.</p>\n");
        return;
    }
    let curves = |pick: fn(&RunSeries) -> &series::Points| -> Vec<Curve> {
        series
            .iter()
            .map(|(r, s)| Curve {
                label: protocol_label(&r.protocol).to_owned(),
                color: if r.protocol == MULTICRUISE {
                    plots::MULTICRUISE_COLOR
                } else {
                    plots::BASELINE_COLOR
                },
                dashed: r.protocol != MULTICRUISE,
                points: pick(s),
            })
            .collect()
    };
    let figs: [Figure; 4] = [
        (
            "plot-distance",
            "Distance over time",
            "distance along the route [m]",
            1.0,
            |s| &s.distance_m,
        ),
        (
            "plot-yaw",
            "Yaw over time",
            "yaw relative to the road [°]",
            1.0,
            |s| &s.yaw_deg,
        ),
        (
            "plot-fuel",
            "Cumulative fuel over time",
            "fuel burnt [g]",
            1.0,
            |s| &s.fuel_g,
        ),
        (
            "plot-fuel-rate",
            "Fuel rate over time",
            "fuel rate [g/s]",
            0.5,
            |s| &s.fuel_rate_gps,
        ),
    ];
    h.push_str("<div class=\"plots\">\n");
    for (id, title, y_label, span, pick) in figs {
        match plots::line_plot(title, y_label, &curves(pick), span, &params.plots) {
            Ok(svg) => {
                let _ = writeln!(h, "<figure id=\"{id}\">{}</figure>", strip_prolog(&svg));
            }
            Err(why) => {
                let _ = writeln!(h, "<p class=\"warn\">{}: {}</p>", esc(title), esc(&why));
            }
        }
    }
    h.push_str("</div>\n");
    let integrated = series.iter().any(|(_, s)| s.fuel_integrated);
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

/// A simple-scenario figure: element id, title, y-axis label with unit, smallest y span, and
/// which series it plots.
type Figure = (
    &'static str,
    &'static str,
    &'static str,
    f64,
    fn(&RunSeries) -> &series::Points,
);

/// The SVG element without an XML prolog, for inlining.
fn strip_prolog(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    }
}

fn status_cell(r: &RunRecord) -> String {
    if r.ok() {
        "ok".into()
    } else {
        format!("<span class=\"bad\">{}</span>", esc(&r.status))
    }
}

/// Display name of a map: the paper's letter where Table I has it.
fn map_label(paper: &PaperResults, map: &str) -> String {
    paper
        .letter(map)
        .map_or_else(|| map.to_owned(), |l| format!("{l} ({map})"))
}

fn maps_section(h: &mut String, data: &SuiteData, paper: &PaperResults, params: &ReportParams) {
    h.push_str("<h2 id=\"maps\">Maps A–F</h2>\n");
    let mut rel: Vec<RelativeFuel> = stats::relative_fuel(data)
        .into_iter()
        .filter(|c| c.map != params.simple_map)
        .collect();
    if let Some(res) = &data.results {
        stats::apply_suite_aggregates(&mut rel, res);
    }
    if rel.is_empty() {
        h.push_str(
            "<p class=\"warn\">No runs of maps other than the simple scenario in this suite.</p>\n",
        );
        return;
    }
    h.push_str(
        "<h3>Relative fuel of MultiCruise against lane following</h3>\n<table id=\"maps-table\"><tr><th class=\"l\">map</th>\
         <th class=\"l\">traffic</th><th>n [seeds]</th><th>mean fuel MultiCruise [g]</th><th>mean fuel baseline [g]</th>\
         <th>relative fuel, raw [%]<br>mean ± sd</th><th>relative fuel, KE-corrected [%]<br>mean ± sd</th>\
         <th>paper [%]</th><th class=\"l\">left out</th></tr>\n",
    );
    for c in &rel {
        let letter = paper.letter(&c.map);
        let reported = letter
            .as_deref()
            .and_then(|l| paper.reported_saving_pct(l, &c.traffic));
        let paper_cell = match (letter.is_some(), reported) {
            (_, Some(s)) => format!("{} ({} % saving)", signed(-s, 1), num(s, 1)),
            (true, None) => "not reported (saves fuel)".into(),
            (false, None) => "—".into(),
        };
        let left_out = if c.unpaired_seeds.is_empty() {
            String::new()
        } else {
            format!(
                "seeds {} (a protocol missing or failed)",
                c.unpaired_seeds
                    .iter()
                    .map(u64::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td></tr>",
            esc(&map_label(paper, &c.map)),
            esc(&c.traffic),
            c.paired_seeds.len(),
            opt(c.mean_fuel_g.map(|f| f.0), 1),
            opt(c.mean_fuel_g.map(|f| f.1), 1),
            spread_cell(&c.raw_pct),
            spread_cell(&c.ke_corrected_pct),
            paper_cell,
            esc(&left_out)
        );
    }
    h.push_str("</table>\n");
    let from_suite = rel.iter().filter(|c| c.from_suite).count();
    let _ = writeln!(
        h,
        "<p class=\"note\">Source of the relative figures: {}.</p>",
        match (from_suite, rel.len()) {
            (0, _) => "computed here from the runs' summary.json files".to_owned(),
            (n, m) if n == m => "the suite's aggregates (results.json)".to_owned(),
            (n, m) => format!(
                "the suite's aggregates (results.json) for {n} of {m} rows, the others computed here from summary.json"
            ),
        }
    );
    if !paper.reported_qualitative.is_empty() {
        h.push_str("<p class=\"note\">The paper also states: ");
        h.push_str(&esc(&paper.reported_qualitative.join("; ")));
        h.push_str(".</p>\n");
    }
    bar_chart(h, &rel, paper);
    table_one(h, data, paper, &rel);
}

fn bar_chart(h: &mut String, rel: &[RelativeFuel], paper: &PaperResults) {
    let maps: Vec<String> = rel
        .iter()
        .map(|c| c.map.clone())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    let traffic: Vec<String> = rel
        .iter()
        .map(|c| c.traffic.clone())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    // Moderate before heavy, as in the paper; other levels after, by name.
    let mut traffic = traffic;
    traffic.sort_by_key(|t| match t.as_str() {
        "moderate" => (0, t.clone()),
        "heavy" => (1, t.clone()),
        _ => (2, t.clone()),
    });
    let find = |m: &str, t: &str| rel.iter().find(|c| c.map == m && c.traffic == t);
    let chart = BarChart {
        title: "Relative fuel of MultiCruise vs lane following (raw; negative = saving)".into(),
        y_label: "relative fuel [%]".into(),
        categories: maps
            .iter()
            .map(|m| paper.letter(m).unwrap_or_else(|| m.clone()))
            .collect(),
        series: traffic
            .iter()
            .map(|t| {
                let bars = maps
                    .iter()
                    .map(|m| {
                        find(m, t).and_then(|c| {
                            c.raw_pct.mean.map(|value| Bar {
                                value,
                                spread: c.raw_pct.sd,
                            })
                        })
                    })
                    .collect();
                (format!("{t} traffic (mean ± sd)"), bars)
            })
            .collect(),
        markers: Some((
            "paper's reported figure".into(),
            maps.iter()
                .map(|m| {
                    traffic
                        .iter()
                        .map(|t| {
                            paper
                                .letter(m)
                                .and_then(|l| paper.reported_saving_pct(&l, t))
                                .map(|s| -s)
                        })
                        .collect()
                })
                .collect(),
        )),
    };
    match plots::bar_chart(&chart, &super::plots::PlotParams::default()) {
        Ok(svg) => {
            let _ = writeln!(
                h,
                "<figure id=\"plot-maps\">{}</figure>",
                strip_prolog(&svg)
            );
        }
        Err(why) => {
            let _ = writeln!(h, "<p class=\"warn\">bar chart: {}</p>", esc(&why));
        }
    }
}

/// Figures of a map file read here (the summaries do not carry them).
struct MapFigures {
    highway_km: f64,
    highway_limit_kmh: Option<f64>,
    intersections: usize,
}

fn map_figures(file: &std::path::Path) -> Result<MapFigures, String> {
    let map = Map::load(file).map_err(|e| e.to_string())?;
    let limit = map
        .segments
        .iter()
        .filter(|s| s.kind == SegmentKind::Highway)
        .map(|s| s.speed_limit_mps * 3.6)
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
    Ok(MapFigures {
        highway_km: map.length_of_kind_m(SegmentKind::Highway) / 1000.0,
        highway_limit_kmh: limit,
        intersections: map.signals.len(),
    })
}

fn table_one(h: &mut String, data: &SuiteData, paper: &PaperResults, rel: &[RelativeFuel]) {
    h.push_str(
        "<h3>Maps against the paper's Table I</h3>\n<table id=\"table-one\"><tr><th class=\"l\">map</th>\
         <th>overall, paper [km]</th><th>route length, map [km]</th><th>distance driven, mean [km]</th>\
         <th>highway, paper [km]</th><th>highway, map [km]</th><th>highway limit, paper [km/h]</th>\
         <th>highway limit, map [km/h]</th><th>intersections, paper [–]</th><th>signals, map [–]</th></tr>\n",
    );
    let maps: BTreeSet<&str> = rel.iter().map(|c| c.map.as_str()).collect();
    let mut problems = Vec::new();
    for m in maps {
        let recs: Vec<&RunRecord> = data
            .records()
            .map(|(_, r)| r)
            .filter(|r| r.map == m)
            .collect();
        let route_km = recs
            .iter()
            .map(|r| r.route_length_m)
            .find(|l| *l > 0.0)
            .map(|l| l / 1000.0);
        let driven: Vec<f64> = recs
            .iter()
            .filter(|r| r.ok())
            .map(|r| r.distance_m / 1000.0)
            .collect();
        let file = recs.iter().find_map(|r| r.map_file.clone());
        let figs = match &file {
            Some(f) => map_figures(f)
                .map_err(|e| problems.push(format!("{m}: {e}")))
                .ok(),
            None => None,
        };
        let p = paper.letter(m).and_then(|l| paper.maps.get(&l).cloned());
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&map_label(paper, m)),
            opt(p.as_ref().map(|p| p.overall_km), 2),
            opt(route_km, 2),
            opt(crate::stats::spread::mean(driven.iter().copied()), 2),
            opt(p.as_ref().map(|p| p.highway_km), 2),
            opt(figs.as_ref().map(|f| f.highway_km), 2),
            opt(p.as_ref().map(|p| p.highway_limit_kmh), 0),
            opt(figs.as_ref().and_then(|f| f.highway_limit_kmh), 0),
            p.as_ref()
                .map_or("—".into(), |p| p.intersections.to_string()),
            figs.as_ref()
                .map_or("—".into(), |f| f.intersections.to_string()),
        );
    }
    h.push_str("</table>\n");
    for p in problems {
        let _ = writeln!(
            h,
            "<p class=\"warn\">Map file not readable from here (map columns left empty): {}</p>",
            esc(&p)
        );
    }
}

fn safety_section(h: &mut String, data: &SuiteData, paper: &PaperResults) {
    h.push_str(
        "<h2 id=\"safety\">Safety</h2>\n<table id=\"safety-table\"><tr><th class=\"l\">map</th><th class=\"l\">traffic</th>\
         <th class=\"l\">protocol</th><th>runs [–]</th><th>failed runs [–]</th><th>collisions [–]</th><th>min gap [m]</th>\
         <th>min TTC [s]</th><th>fallback ticks [–]<br>(of planner ticks)</th><th>lane changes [–]</th>\
         <th>aborted lane changes [–]</th></tr>\n",
    );
    for r in stats::safety(data) {
        let bad = |n: u64| {
            if n > 0 {
                format!("<span class=\"bad\">{n}</span>")
            } else {
                n.to_string()
            }
        };
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} ({})</td><td>{}</td><td>{}</td></tr>",
            esc(&map_label(paper, &r.map)),
            esc(&r.traffic),
            esc(protocol_label(&r.protocol)),
            r.runs,
            bad(r.failed as u64),
            bad(r.collisions as u64),
            opt(r.min_gap_m, 1),
            opt(r.min_ttc_s, 1),
            r.fallback_ticks,
            r.planner_ticks,
            r.lane_changes,
            r.aborted_lane_changes
        );
    }
    h.push_str("</table>\n<p class=\"note\">Over the seeds of each row: collisions, fallback ticks and lane changes summed; \
                min gap (to the vehicle ahead) and min TTC (time to collision) the smallest of any run; “—” = never a vehicle \
                ahead closing in.</p>\n");
    let failed: Vec<(String, String)> = data
        .runs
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
        .collect();
    h.push_str("<h3>Failed runs</h3>\n");
    if failed.is_empty() {
        h.push_str("<p>None: every run finished with status ok.</p>\n");
    } else {
        h.push_str("<table id=\"failed-runs\"><tr><th class=\"l\">run</th><th class=\"l\">error</th></tr>\n");
        for (name, why) in failed {
            let _ = writeln!(
                h,
                "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
                esc(&name),
                esc(&why)
            );
        }
        h.push_str("</table>\n");
    }
}

fn timing_section(h: &mut String, data: &SuiteData) {
    h.push_str(
        "<h2 id=\"timing\">Timing</h2>\n<table id=\"timing-table\"><tr><th class=\"l\">run</th><th class=\"l\">status</th>\
         <th>simulated time [s]</th><th>wall time [s]</th><th>real-time factor [–]</th></tr>\n",
    );
    let (mut sim, mut wall) = (0.0, 0.0);
    for e in &data.runs {
        match &e.record {
            Ok(r) => {
                sim += r.sim_time_s;
                wall += r.wall_time_s;
                let _ = writeln!(
                    h,
                    "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                    esc(&e.name()),
                    status_cell(r),
                    num(r.sim_time_s, 1),
                    num(r.wall_time_s, 2),
                    if r.real_time_factor > 0.0 {
                        num(r.real_time_factor, 1)
                    } else {
                        "—".into()
                    }
                );
            }
            Err(_) => {
                let _ = writeln!(
                    h,
                    "<tr><td class=\"l\">{}</td><td class=\"l bad\">unreadable summary</td><td>—</td><td>—</td><td>—</td></tr>",
                    esc(&e.name())
                );
            }
        }
    }
    let _ = writeln!(
        h,
        "<tr><th class=\"l\">sum of runs</th><th></th><th>{}</th><th>{}</th><th>{}</th></tr></table>",
        num(sim, 1),
        num(wall, 2),
        if wall > 0.0 {
            num(sim / wall, 1)
        } else {
            "—".into()
        }
    );
    match (&data.results, &data.results_json_problem) {
        (_, Some(why)) => {
            let _ = writeln!(h, "<p class=\"warn\">results.json not used: {}</p>", esc(why));
        }
        (Some(res), None) => {
            let t = &res.timing;
            let _ = writeln!(
                h,
                "<h3>Suite totals (results.json)</h3>\n<table id=\"suite-totals\"><tr><th>parallel jobs [–]</th>\
                 <th>suite wall time [s]</th><th>sum of run wall times [s]</th><th>parallel efficiency [%]</th>\
                 <th>runs executed [–]</th><th>runs reused [–]</th><th>runs finished / planned [–]</th></tr>\n\
                 <tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} / {}</td></tr></table>",
                t.jobs,
                num(t.suite_wall_time_s, 1),
                num(t.sum_run_wall_time_s, 1),
                num(100.0 * t.parallel_efficiency, 0),
                t.runs_executed,
                t.runs_skipped,
                res.runs.len(),
                res.runs_planned
            );
            h.push_str(
                "<p class=\"note\">Parallel efficiency = Σ run wall time / (jobs × suite wall time), of the suite \
                 invocation that last wrote results.json.</p>\n",
            );
        }
        (None, None) => h.push_str(
            "<p class=\"note\">No suite totals: DIR/results.json is absent (runs made without `multicruise suite`).</p>\n",
        ),
    }
    h.push_str("<p class=\"note\">Wall times depend on the machine and its load; they are the only non-reproducible figures of this report.</p>\n");
}
