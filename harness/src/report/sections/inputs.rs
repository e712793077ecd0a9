//! The report's head and "What was run": maps, traffic levels, seeds and protocols of the
//! runs, the vehicle FMU and planner fuel table each run used, and the sign convention.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::Path;

use super::protocol_label;
use crate::report::data::SuiteData;
use crate::report::markup::{esc, list};
use crate::report::paper::PaperResults;
use crate::report::table::{Cell, Col, Table};
use crate::scenario::RunSummary;

const SIGN_CONVENTION: &str = "<p class=\"note\"><b>Sign convention.</b> Relative fuel = (fuel<sub>MultiCruise</sub> − \
     fuel<sub>lane following</sub>) / fuel<sub>lane following</sub> · 100 %, per seed, then mean ± sample \
     standard deviation over the seeds with an ok run of both protocols (n). <b>Negative = MultiCruise uses \
     less fuel.</b> The paper reports savings as positive percentages; they are shown here negated \
     (a reported 7.2 % saving appears as −7.2 %). “KE-corrected” uses fuel_g_ke_corrected: fuel adjusted \
     for the difference in kinetic energy between the start and end of the run, priced as the table \
     “Kinetic-energy correction” says.</p>\n";

/// Title, what was run, FMU and fuel table, sign convention.
pub fn section(h: &mut String, data: &SuiteData, paper: &PaperResults) {
    let recs: Vec<&RunSummary> = data.records().map(|(_, r)| r).collect();
    let _ = write!(
        h,
        "<h1>MultiCruise validation report</h1>\n<p class=\"note\">Suite folder <code>{}</code>. Eco-lane selection \
         (MultiCruise) against lane following on the paper's scenarios; paper figures from {}.</p>\n",
        esc(&data.dir.display().to_string()),
        esc(&paper.source)
    );
    h.push_str("<h2>What was run</h2>\n");
    h.push_str(&what_was_run(data, &recs).html());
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
    fmu_section(h, &recs);
    h.push_str("<h3>Planner fuel table</h3>\n");
    h.push_str(&fuel_tables(&recs).html());
    h.push_str("<h3>Kinetic-energy correction</h3>\n");
    h.push_str(&ke_prices(&recs).html());
    h.push_str(KE_PRICE_NOTE);
    h.push_str(SIGN_CONVENTION);
}

/// Runs (with how many failed), maps, traffic levels, seeds, protocols.
fn what_was_run(data: &SuiteData, recs: &[&RunSummary]) -> Table {
    let set =
        |f: &dyn Fn(&RunSummary) -> String| recs.iter().map(|r| f(r)).collect::<BTreeSet<_>>();
    let seeds: BTreeSet<u64> = recs.iter().map(|r| r.seed).collect();
    let ok = recs.iter().filter(|r| r.ok()).count();
    let total = data.runs.len() + data.runs_without_summary().len();
    let failed = total - ok;
    let mut runs = Cell::text(&format!("{total} ({ok} ok"));
    if failed > 0 {
        runs = runs.then(", ").then_bad(&format!("{failed} failed"));
    }
    let mut t = Table::new(Vec::new());
    let mut row = |label: &str, value: Cell| t.row(vec![Cell::text(label).th(), value]);
    row("runs", runs.then(")"));
    row("maps", Cell::text(&list(set(&|r| r.map.clone()))));
    row(
        "traffic levels",
        Cell::text(&list(set(&|r| r.traffic.clone()))),
    );
    row("seeds", Cell::text(&list(seeds)));
    let protocols = set(&|r| protocol_label(r.protocol).to_owned());
    row("protocols", Cell::text(&list(protocols)));
    row(
        "recording level",
        Cell::text(&list(set(&|r| r.record_level.as_str().to_owned()))),
    );
    row(
        "traffic window",
        Cell::text(&list(set(&traffic_window_label))),
    );
    t
}

/// How a run's background traffic was simulated: on the whole route, or in a window around
/// the ego (`--traffic-window on`).
fn traffic_window_label(r: &RunSummary) -> String {
    match r.traffic_window {
        None => "off (whole route)".to_owned(),
        Some(w) => format!(
            "on ({} m ahead, {} m behind the ego)",
            w.ahead_m, w.behind_m
        ),
    }
}

/// The FMU identities (path, model name, GUID, backend, variable mapping) with how many runs used each.
fn fmu_section(h: &mut String, recs: &[&RunSummary]) {
    // (path, GUID, model name, backend, mapping): the order the table lists them in.
    type Identity<'a> = (&'a Path, &'a str, &'a str, &'a str, String);
    let mut fmus: BTreeMap<Option<Identity>, usize> = BTreeMap::new();
    for r in recs {
        let id = r.fmu.as_ref().map(|f| {
            let backend = f.backend.as_str();
            (
                f.path.as_path(),
                f.guid.as_str(),
                f.model_name.as_str(),
                backend,
                r.fmu_map.as_ref().map_or_else(
                    || "bundled (harness/data/vdpt.map.toml)".to_owned(),
                    |m| format!("{} (digest {})", m.path.display(), m.digest),
                ),
            )
        });
        *fmus.entry(id).or_default() += 1;
    }
    h.push_str("<h3>Vehicle FMU</h3>\n");
    if fmus.keys().flatten().count() > 1 {
        h.push_str("<p class=\"warn\">The runs did not all use the same FMU.</p>\n");
    }
    let mut t = Table::new(vec![
        Col::text("path"),
        Col::text("model name"),
        Col::text("GUID"),
        Col::text("backend"),
        Col::text("variable mapping"),
        Col::plain("runs"),
    ])
    .id("fmu");
    for (f, n) in fmus {
        t.row(match f {
            Some((path, guid, model, backend, mapping)) => vec![
                Cell::code(&path.display().to_string()),
                Cell::text(model),
                Cell::code(guid),
                Cell::text(backend),
                Cell::code(&mapping),
                Cell::count(n),
            ],
            None => vec![
                Cell::text("none recorded (the run failed before the FMU was instantiated)")
                    .colspan(5),
                Cell::count(n),
            ],
        });
    }
    h.push_str(&t.html());
}

const KE_PRICE_NOTE: &str = "<p class=\"note\">KE-corrected fuel = fuel − ΔKE · price, ΔKE = ½ m \
     (v<sub>end</sub>² − v<sub>start</sub>²). Source “fuel_table”: the price is the marginal fuel cost \
     of kinetic energy in the fuel table the run planned with, ∫ ∂F/∂a dv / ΔKE over the run's start \
     and end speeds (∂F/∂a the least-squares slope over 0–1 m/s²); “fixed”: 1 / (43.4 kJ/g · 0.30) = \
     0.0768 g/kJ.</p>\n";

/// How the kinetic-energy correction was priced: per source, the runs, the price range
/// [g/kJ] and the vehicle mass range [kg].
fn ke_prices(recs: &[&RunSummary]) -> Table {
    // Per source: the runs, and the (price, mass) of those that recorded a price.
    type Priced = (usize, Vec<(f64, Option<f64>)>);
    let mut by: BTreeMap<&str, Priced> = BTreeMap::new();
    for r in recs {
        let source = match (r.ke_price_source, r.ke_price_g_per_kj) {
            (Some(s), Some(_)) => s.as_str(),
            _ => "not recorded (older summary or failed run)",
        };
        let e = by.entry(source).or_default();
        e.0 += 1;
        if let Some(p) = r.ke_price_g_per_kj {
            e.1.push((p, r.ke_mass_kg));
        }
    }
    let mut t = Table::new(vec![
        Col::text("price source"),
        Col::plain("runs"),
        Col::num("price min", "g/kJ"),
        Col::num("price max", "g/kJ"),
        Col::num("marginal efficiency", "–").second_line("1 / (43.4 kJ/g · mean price)"),
        Col::num("vehicle mass", "kg"),
    ])
    .id("ke-price");
    for (source, (runs, prices)) in by {
        let lo = prices.iter().map(|p| p.0).reduce(f64::min);
        let hi = prices.iter().map(|p| p.0).reduce(f64::max);
        let mean = crate::stats::spread::mean(prices.iter().map(|p| p.0));
        let masses: BTreeSet<String> = prices
            .iter()
            .filter_map(|p| p.1)
            .map(|m| format!("{m:.0}"))
            .collect();
        t.row(vec![
            Cell::text(source),
            Cell::count(runs),
            Cell::opt(lo, 4),
            Cell::opt(hi, 4),
            Cell::opt(
                mean.map(|p| 1.0 / (crate::stats::units::FUEL_LHV_J_PER_G * p / 1000.0)),
                3,
            ),
            Cell::text(&masses.into_iter().collect::<Vec<_>>().join(", ")).right(),
        ]);
    }
    t
}

/// The planner fuel tables with how many runs used each.
fn fuel_tables(recs: &[&RunSummary]) -> Table {
    let mut tables: BTreeMap<&str, usize> = BTreeMap::new();
    for r in recs {
        *tables.entry(r.fuel_table.as_str()).or_default() += 1;
    }
    let mut t = Table::new(vec![
        Col::num("fuel table F(v, a)", "g/s").left(),
        Col::plain("runs"),
    ]);
    for (name, n) in tables {
        let name = if name.is_empty() {
            "none recorded (run failed before loading it)"
        } else {
            name
        };
        t.row(vec![Cell::text(name), Cell::count(n)]);
    }
    t
}
