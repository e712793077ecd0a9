//! The text table `multicruise regress` prints: one line per run, then the reasons.

use std::fmt::Write as _;

use super::{Comparison, Verdict, change_pct};
use crate::suite::results::{RunMetrics, RunRecord};

fn pair(o: Option<f64>, n: Option<f64>, prec: usize) -> String {
    let f = |v: Option<f64>| v.map_or("—".into(), |x| format!("{x:.prec$}"));
    format!("{} → {}", f(o), f(n))
}

fn delta(o: Option<f64>, n: Option<f64>) -> String {
    match (o, n) {
        (Some(o), Some(n)) => format!("{:+.2}", change_pct(o, n)),
        _ => "—".into(),
    }
}

/// The table printed by `regress`: one line per run, then the reasons of each regression.
pub fn render_table(c: &Comparison) -> String {
    let mut s = String::new();
    let p = &c.params;
    let fuel = |r: &Option<RunRecord>| {
        r.as_ref()
            .and_then(|r| r.metrics.as_ref())
            .map(|m| p.fuel_metric.of(m))
    };
    let time = |r: &Option<RunRecord>| {
        r.as_ref()
            .and_then(|r| r.metrics.as_ref())
            .and_then(|m| m.travel_time_s)
    };
    let metric = |r: &Option<RunRecord>, f: fn(&RunMetrics) -> Option<f64>| {
        r.as_ref().and_then(|r| r.metrics.as_ref()).and_then(f)
    };
    for change in &c.input_changes {
        let tag = match (change.gating, p.allow_input_change) {
            (true, false) => {
                " (FAILS the gate: the figures are not comparable; --allow-input-change to accept)"
            }
            (true, true) => " (allowed by --allow-input-change)",
            (false, _) => "",
        };
        let _ = writeln!(s, "inputs changed: {}{tag}", change.text);
    }
    let _ = writeln!(
        s,
        "{:<42} {:>19} {:>8} {:>17} {:>8} {:>7} {:>7} {:>15} {:>13} {:>9}  verdict",
        format!("run (fuel: {})", p.fuel_metric.name()),
        "fuel g old → new",
        "Δ%",
        "time s old → new",
        "Δ%",
        "coll",
        "red",
        "min gap m",
        "min TTC s",
        "fallback"
    );
    for r in &c.runs {
        let coll = pair(
            metric(&r.old, |m| Some(m.collisions as f64)),
            metric(&r.new, |m| Some(m.collisions as f64)),
            0,
        );
        let red = pair(
            metric(&r.old, |m| Some(m.red_lights_run as f64)),
            metric(&r.new, |m| Some(m.red_lights_run as f64)),
            0,
        );
        let fb = pair(
            metric(&r.old, |m| Some(m.fallback_ticks as f64)),
            metric(&r.new, |m| Some(m.fallback_ticks as f64)),
            0,
        );
        let _ = writeln!(
            s,
            "{:<42} {:>19} {:>8} {:>17} {:>8} {:>7} {:>7} {:>15} {:>13} {:>9}  {}",
            r.id,
            pair(fuel(&r.old), fuel(&r.new), 2),
            delta(fuel(&r.old), fuel(&r.new)),
            pair(time(&r.old), time(&r.new), 1),
            delta(time(&r.old), time(&r.new)),
            coll,
            red,
            pair(
                metric(&r.old, |m| m.min_gap_m),
                metric(&r.new, |m| m.min_gap_m),
                1
            ),
            pair(
                metric(&r.old, |m| m.min_ttc_s),
                metric(&r.new, |m| m.min_ttc_s),
                1
            ),
            fb,
            r.verdict.as_str()
        );
    }
    for r in c.runs.iter().filter(|r| !r.reasons.is_empty()) {
        let tag = if r.verdict == Verdict::StillFailed {
            "STILL FAILED"
        } else {
            "REGRESSED"
        };
        let _ = writeln!(s, "{tag} {}: {}", r.id, r.reasons.join("; "));
    }
    let count = |v: Verdict| c.runs.iter().filter(|r| r.verdict == v).count();
    let _ = writeln!(
        s,
        "regress: {} runs: {} pass, {} regressed, {} new, {} fixed, {} still failed, {} gone (were failed) — {}",
        c.runs.len(),
        count(Verdict::Pass),
        count(Verdict::Regressed),
        count(Verdict::New),
        count(Verdict::Fixed),
        count(Verdict::StillFailed),
        count(Verdict::GoneFailed),
        if c.passes() { "PASS" } else { "FAIL" }
    );
    s
}
