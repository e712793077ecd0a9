//! Timing: simulated and wall time of each run and their sum, and the suite's totals from
//! results.json (parallel jobs and efficiency). The only non-reproducible figures.

use std::fmt::Write as _;

use crate::report::data::SuiteData;
use crate::report::markup::{MISSING, esc};
use crate::report::table::{Cell, Col, Table};
use crate::suite::results::Results;

/// The whole section.
pub fn section(h: &mut String, data: &SuiteData) {
    h.push_str("<h2 id=\"timing\">Timing</h2>\n");
    h.push_str(&runs_table(data).html());
    match (&data.results, &data.results_json_problem) {
        (_, Some(why)) => {
            let _ = writeln!(h, "<p class=\"warn\">results.json not used: {}</p>", esc(why));
        }
        (Some(res), None) => {
            h.push_str("<h3>Suite totals (results.json)</h3>\n");
            h.push_str(&suite_totals(res).html());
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

/// Simulated time over wall time, "—" without wall time.
fn real_time_factor(sim_s: f64, wall_s: f64) -> Cell {
    if wall_s > 0.0 {
        Cell::num(sim_s / wall_s, 1)
    } else {
        Cell::count(MISSING)
    }
}

/// One row per run folder and the sum over the runs.
fn runs_table(data: &SuiteData) -> Table {
    let mut t = Table::new(vec![
        Col::text("run"),
        Col::text("status"),
        Col::num("simulated time", "s"),
        Col::num("wall time", "s"),
        Col::num("real-time factor", "–"),
    ])
    .id("timing-table")
    .tight_end();
    let (mut sim_s, mut wall_s) = (0.0, 0.0);
    for e in &data.runs {
        t.row(match &e.record {
            Ok(r) => {
                sim_s += r.sim_time_s;
                wall_s += r.wall_time_s;
                let rtf = if r.real_time_factor > 0.0 {
                    Cell::num(r.real_time_factor, 1)
                } else {
                    Cell::count(MISSING)
                };
                let times = [Cell::num(r.sim_time_s, 1), Cell::num(r.wall_time_s, 2), rtf];
                [Cell::text(&e.name()), Cell::status(&r.status)]
                    .into_iter()
                    .chain(times)
                    .collect()
            }
            Err(_) => vec![
                Cell::text(&e.name()),
                Cell::failure("unreadable summary"),
                Cell::count(MISSING),
                Cell::count(MISSING),
                Cell::count(MISSING),
            ],
        });
    }
    let sum = [
        Cell::text("sum of runs"),
        Cell::empty(),
        Cell::num(sim_s, 1),
        Cell::num(wall_s, 2),
        real_time_factor(sim_s, wall_s),
    ];
    t.row(sum.into_iter().map(Cell::th).collect());
    t
}

/// The suite invocation's totals.
fn suite_totals(res: &Results) -> Table {
    let t = &res.timing;
    let mut table = Table::new(vec![
        Col::num("parallel jobs", "–"),
        Col::num("suite wall time", "s"),
        Col::num("sum of run wall times", "s"),
        Col::num("parallel efficiency", "%"),
        Col::num("runs executed", "–"),
        Col::num("runs reused", "–"),
        Col::num("runs finished / planned", "–"),
    ])
    .id("suite-totals")
    .tight_end();
    table.row(vec![
        Cell::count(t.jobs),
        Cell::num(t.suite_wall_time_s, 1),
        Cell::num(t.sum_run_wall_time_s, 1),
        Cell::num(100.0 * t.parallel_efficiency, 0),
        Cell::count(t.runs_executed),
        Cell::count(t.runs_skipped),
        Cell::count(format!("{} / {}", res.runs.len(), res.runs_planned)),
    ]);
    table
}
