//! `multicruise regress --baseline OLD/results.json DIR`: compares a suite's results with a
//! baseline run by run (key: map, traffic, protocol, seed) and fails when a run got worse.
//!
//! A run **regresses** when (thresholds in [`RegressParams`]):
//! - it was ok in the baseline and is now failed or missing;
//! - its fuel rose by more than `--tolerance-pct` (default 1 %). The metric is the
//!   kinetic-energy corrected fuel `fuel_g_ke_corrected` by default (`--fuel-metric raw` for
//!   `fuel_g`): a planner change that makes a run end at another speed (e.g. behind a slower
//!   lead) moves raw fuel by the kinetic energy it did not spend or store, which is not an
//!   efficiency change. Fuel per distance is not offered: every ok run drives the whole route;
//! - its travel time rose by more than `--time-tolerance-pct` (default 5 %), or it no longer
//!   reaches the end. Fuel alone cannot judge a planner: driving slower always burns less, so a
//!   change that stops overtaking (e.g. `cost_threshold_g = 1e9`) *saves* fuel on the simple
//!   scenario while arriving ≈80 % later — a regression this rule catches;
//! - a safety figure got worse: more collisions; more fallback ticks; the min gap [m] or min
//!   TTC [s] fell below its floor (2 m, 1.5 s) from above it (or fell further below it), or
//!   fell by more than `--safety-margin-pct` (20 %) while below its relevance limit (10 m, 4 s) —
//!   a gap going from 116 m to 38 m behind a lead is not a safety regression, 8 m to 5 m is.
//!
//! Not regressions, but reported: new runs (no baseline), runs failed in both, runs fixed
//! (failed → ok), failed baseline runs that are gone.
//!
//! Exit status: 0 when nothing regressed, 1 when something did (after printing the table and
//! writing the JUnit file), 2 when the results cannot be compared (unreadable or malformed
//! files, unwritable JUnit file; the error is printed as `multicruise: error: …`). `main`
//! therefore ends the process itself with [`std::process::exit`] for 1 and 2, once everything
//! is printed and written; clap's usage errors also exit 2.
//!
//! The JUnit file (`--junit FILE`) has one `<testsuite name="multicruise regress">` with one
//! `<testcase classname="regress.<map>.<traffic>" name="<run id>">` per run: a `<failure>`
//! (message: the reasons) for a regressed run, `<skipped>` for a new run or one failed in both.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::suite::results::{Results, RunKey, RunMetrics, RunRecord};

/// Command-line arguments of `multicruise regress`.
#[derive(Debug, clap::Args)]
pub struct RegressArgs {
    /// The baseline's results.json (from an earlier `multicruise suite`).
    #[arg(long, value_name = "OLD/results.json")]
    pub baseline: PathBuf,
    /// The suite folder to check (its results.json), or the results.json itself.
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// Largest allowed relative fuel increase per run [%].
    #[arg(long, default_value_t = RegressParams::default().fuel_tolerance_pct, value_name = "X")]
    pub tolerance_pct: f64,
    /// Largest allowed relative travel-time increase per run [%].
    #[arg(long, default_value_t = RegressParams::default().time_tolerance_pct, value_name = "X")]
    pub time_tolerance_pct: f64,
    /// Fuel figure compared: ke-corrected (fuel_g_ke_corrected) or raw (fuel_g).
    #[arg(long, value_enum, default_value_t = FuelMetric::KeCorrected)]
    pub fuel_metric: FuelMetric,
    /// Min-gap floor [m]: a run whose min gap falls below it regresses.
    #[arg(long, default_value_t = RegressParams::default().min_gap_floor_m, value_name = "M")]
    pub min_gap_floor_m: f64,
    /// Min-TTC floor [s]: a run whose min TTC falls below it regresses.
    #[arg(long, default_value_t = RegressParams::default().min_ttc_floor_s, value_name = "S")]
    pub min_ttc_floor_s: f64,
    /// Largest allowed relative drop of min gap / min TTC below their relevance limits [%].
    #[arg(long, default_value_t = RegressParams::default().safety_margin_pct, value_name = "X")]
    pub safety_margin_pct: f64,
    /// Write a JUnit XML report here (one testcase per run).
    #[arg(long, value_name = "FILE.xml")]
    pub junit: Option<PathBuf>,
}

/// Which fuel figure a fuel regression is judged on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FuelMetric {
    /// `fuel_g_ke_corrected` [g] (default).
    KeCorrected,
    /// `fuel_g` [g].
    Raw,
}

impl FuelMetric {
    fn of(self, m: &RunMetrics) -> f64 {
        match self {
            FuelMetric::KeCorrected => m.fuel_g_ke_corrected,
            FuelMetric::Raw => m.fuel_g,
        }
    }
    fn name(self) -> &'static str {
        match self {
            FuelMetric::KeCorrected => "fuel_g_ke_corrected",
            FuelMetric::Raw => "fuel_g",
        }
    }
}

/// Regression thresholds.
#[derive(Debug, Clone, PartialEq)]
pub struct RegressParams {
    /// Largest allowed relative fuel increase [%], default 1 %.
    pub fuel_tolerance_pct: f64,
    /// Largest allowed relative travel-time increase [%], default 5 %.
    pub time_tolerance_pct: f64,
    /// Fuel figure compared, default KE-corrected.
    pub fuel_metric: FuelMetric,
    /// Min-gap floor [m], default 2 m (the planner's and IDM's standstill gap s0).
    pub min_gap_floor_m: f64,
    /// Min-TTC floor [s], default 1.5 s (the usual critical TTC of rear-end conflict analysis).
    pub min_ttc_floor_s: f64,
    /// Largest allowed relative drop of min gap / min TTC while below the relevance limits
    /// [%], default 20 %.
    pub safety_margin_pct: f64,
    /// Min gap [m] below which the relative margin applies, default 10 m.
    pub min_gap_relevant_m: f64,
    /// Min TTC [s] below which the relative margin applies, default 4 s (a common forward
    /// collision warning horizon).
    pub min_ttc_relevant_s: f64,
}

impl Default for RegressParams {
    fn default() -> Self {
        Self {
            fuel_tolerance_pct: 1.0,
            time_tolerance_pct: 5.0,
            fuel_metric: FuelMetric::KeCorrected,
            min_gap_floor_m: 2.0,
            min_ttc_floor_s: 1.5,
            safety_margin_pct: 20.0,
            min_gap_relevant_m: 10.0,
            min_ttc_relevant_s: 4.0,
        }
    }
}

/// Errors that make a comparison impossible (exit status 2).
#[derive(Debug, thiserror::Error)]
pub enum RegressError {
    #[error("baseline: {0}")]
    Baseline(#[source] crate::suite::SuiteError),
    #[error("results: {0}")]
    Current(#[source] crate::suite::SuiteError),
    #[error("cannot write the JUnit file {path}: {source}")]
    Junit {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("--{option} must be a finite number ≥ 0, got {value}")]
    BadOption { option: &'static str, value: f64 },
}

/// Outcome of one run's comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Ok in both, nothing worse than the thresholds.
    Pass,
    /// Worse: see the reasons.
    Regressed,
    /// Failed in the baseline, ok now.
    Fixed,
    /// Failed in both.
    StillFailed,
    /// Not in the baseline.
    New,
    /// In the baseline (failed there), not in the new results.
    GoneFailed,
}

impl Verdict {
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Regressed => "REGRESSED",
            Verdict::Fixed => "fixed",
            Verdict::StillFailed => "still failed",
            Verdict::New => "new",
            Verdict::GoneFailed => "gone (was failed)",
        }
    }
}

/// One run compared.
#[derive(Debug, Clone)]
pub struct RunComparison {
    pub key: RunKey,
    pub id: String,
    pub old: Option<RunRecord>,
    pub new: Option<RunRecord>,
    pub verdict: Verdict,
    /// Why it regressed (empty unless `Regressed`), one sentence each.
    pub reasons: Vec<String>,
}

/// The whole comparison.
#[derive(Debug, Clone)]
pub struct Comparison {
    pub params: RegressParams,
    /// Sorted by key.
    pub runs: Vec<RunComparison>,
    /// Inputs that differ between baseline and new results (`field: old → new`).
    pub input_changes: Vec<String>,
}

impl Comparison {
    pub fn regressed(&self) -> usize {
        self.runs
            .iter()
            .filter(|r| r.verdict == Verdict::Regressed)
            .count()
    }
}

fn rel_pct(old: f64, new: f64) -> f64 {
    if old.abs() > 0.0 {
        (new - old) / old.abs() * 100.0
    } else if new == old {
        0.0
    } else {
        f64::INFINITY
    }
}

/// A drop of a safety distance/time (`what`, `unit`) from `old` to `new`, judged against the
/// floor and, below `relevant`, the relative margin.
fn safety_drop(
    what: &str,
    unit: &str,
    old: Option<f64>,
    new: Option<f64>,
    floor: f64,
    relevant: f64,
    margin_pct: f64,
) -> Option<String> {
    let n = new?;
    if n < floor && old.is_none_or(|o| o >= floor || n < o) {
        let was = old.map_or("none".into(), |o| format!("{o:.2} {unit}"));
        return Some(format!(
            "{what} {n:.2} {unit} below the floor {floor} {unit} (was {was})"
        ));
    }
    let o = old?;
    if n < relevant && n < o * (1.0 - margin_pct / 100.0) {
        return Some(format!(
            "{what} dropped {o:.2} → {n:.2} {unit} ({:+.1} %, more than {margin_pct} % below {relevant} {unit})",
            rel_pct(o, n)
        ));
    }
    None
}

fn compare_metrics(p: &RegressParams, o: &RunMetrics, n: &RunMetrics) -> Vec<String> {
    let mut reasons = Vec::new();
    let (fo, fn_) = (p.fuel_metric.of(o), p.fuel_metric.of(n));
    let df = rel_pct(fo, fn_);
    if df > p.fuel_tolerance_pct {
        reasons.push(format!(
            "fuel ({}) {fo:.2} → {fn_:.2} g ({df:+.2} %, tolerance {} %)",
            p.fuel_metric.name(),
            p.fuel_tolerance_pct
        ));
    }
    match (o.travel_time_s, n.travel_time_s) {
        (Some(to), Some(tn)) => {
            let dt = rel_pct(to, tn);
            if dt > p.time_tolerance_pct {
                reasons.push(format!(
                    "travel time {to:.1} → {tn:.1} s ({dt:+.1} %, tolerance {} %)",
                    p.time_tolerance_pct
                ));
            }
        }
        (Some(to), None) => reasons.push(format!(
            "no longer reaches the end of the route (was {to:.1} s)"
        )),
        _ => {}
    }
    if n.collisions > o.collisions {
        reasons.push(format!("collisions {} → {}", o.collisions, n.collisions));
    }
    if n.fallback_ticks > o.fallback_ticks {
        reasons.push(format!(
            "fallback ticks {} → {}",
            o.fallback_ticks, n.fallback_ticks
        ));
    }
    reasons.extend(safety_drop(
        "min gap",
        "m",
        o.min_gap_m,
        n.min_gap_m,
        p.min_gap_floor_m,
        p.min_gap_relevant_m,
        p.safety_margin_pct,
    ));
    reasons.extend(safety_drop(
        "min TTC",
        "s",
        o.min_ttc_s,
        n.min_ttc_s,
        p.min_ttc_floor_s,
        p.min_ttc_relevant_s,
        p.safety_margin_pct,
    ));
    reasons
}

fn compare_run(
    p: &RegressParams,
    old: Option<&RunRecord>,
    new: Option<&RunRecord>,
) -> (Verdict, Vec<String>) {
    match (old, new) {
        (None, _) => (Verdict::New, Vec::new()),
        (Some(o), None) if o.is_ok() => (
            Verdict::Regressed,
            vec!["missing from the new results (was ok)".into()],
        ),
        (Some(_), None) => (Verdict::GoneFailed, Vec::new()),
        (Some(o), Some(n)) => match (o.is_ok(), n.is_ok()) {
            (true, false) => (
                Verdict::Regressed,
                vec![format!(
                    "was ok, now failed: {}",
                    n.error.as_deref().unwrap_or("unknown error")
                )],
            ),
            (false, true) => (Verdict::Fixed, Vec::new()),
            (false, false) => (Verdict::StillFailed, Vec::new()),
            (true, true) => {
                let reasons = match (&o.metrics, &n.metrics) {
                    (Some(om), Some(nm)) => compare_metrics(p, om, nm),
                    (Some(_), None) => vec!["no figures in the new results".into()],
                    _ => Vec::new(),
                };
                if reasons.is_empty() {
                    (Verdict::Pass, reasons)
                } else {
                    (Verdict::Regressed, reasons)
                }
            }
        },
    }
}

fn input_changes(old: &Results, new: &Results) -> Vec<String> {
    let show = |v: &dyn erased::Show| v.show();
    let (a, b) = (&old.inputs, &new.inputs);
    let mut out = Vec::new();
    let mut diff = |name: &str, x: String, y: String| {
        if x != y {
            out.push(format!("{name}: {x} → {y}"));
        }
    };
    diff(
        "harness_version",
        old.harness_version.clone(),
        new.harness_version.clone(),
    );
    diff("fmu guid", a.fmu.guid.clone(), b.fmu.guid.clone());
    diff("fmu file", show(&a.fmu.file), show(&b.fmu.file));
    diff("fmu backend", a.fmu.backend.clone(), b.fmu.backend.clone());
    diff("fmu mapping", show(&a.fmu.mapping), show(&b.fmu.mapping));
    diff("fuel table", show(&a.fuel_table), show(&b.fuel_table));
    diff(
        "planner params",
        show(&a.planner_params),
        show(&b.planner_params),
    );
    diff(
        "traffic presets",
        show(&a.traffic_presets),
        show(&b.traffic_presets),
    );
    out
}

/// Short textual forms of inputs for the "inputs changed" lines.
mod erased {
    use crate::suite::inputs::FileDigest;

    pub trait Show {
        fn show(&self) -> String;
    }
    impl Show for FileDigest {
        fn show(&self) -> String {
            format!("{} ({})", self.path.display(), self.digest)
        }
    }
    impl Show for Option<FileDigest> {
        fn show(&self) -> String {
            self.as_ref().map_or("default".into(), Show::show)
        }
    }
}

/// Compares `new` against `baseline`.
pub fn compare(baseline: &Results, new: &Results, params: &RegressParams) -> Comparison {
    let mut keys: std::collections::BTreeMap<RunKey, (Option<&RunRecord>, Option<&RunRecord>)> =
        Default::default();
    for r in &baseline.runs {
        keys.entry(r.key.clone()).or_default().0 = Some(r);
    }
    for r in &new.runs {
        keys.entry(r.key.clone()).or_default().1 = Some(r);
    }
    let runs = keys
        .into_iter()
        .map(|(key, (o, n))| {
            let (verdict, reasons) = compare_run(params, o, n);
            RunComparison {
                id: key.id(),
                key,
                old: o.cloned(),
                new: n.cloned(),
                verdict,
                reasons,
            }
        })
        .collect();
    Comparison {
        params: params.clone(),
        runs,
        input_changes: input_changes(baseline, new),
    }
}

fn pair(o: Option<f64>, n: Option<f64>, prec: usize) -> String {
    let f = |v: Option<f64>| v.map_or("—".into(), |x| format!("{x:.prec$}"));
    format!("{} → {}", f(o), f(n))
}

fn delta(o: Option<f64>, n: Option<f64>) -> String {
    match (o, n) {
        (Some(o), Some(n)) => format!("{:+.2}", rel_pct(o, n)),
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
    for line in &c.input_changes {
        let _ = writeln!(s, "inputs changed: {line}");
    }
    let _ = writeln!(
        s,
        "{:<42} {:>19} {:>8} {:>17} {:>8} {:>7} {:>15} {:>13} {:>9}  verdict",
        format!("run (fuel: {})", p.fuel_metric.name()),
        "fuel g old → new",
        "Δ%",
        "time s old → new",
        "Δ%",
        "coll",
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
        let fb = pair(
            metric(&r.old, |m| Some(m.fallback_ticks as f64)),
            metric(&r.new, |m| Some(m.fallback_ticks as f64)),
            0,
        );
        let _ = writeln!(
            s,
            "{:<42} {:>19} {:>8} {:>17} {:>8} {:>7} {:>15} {:>13} {:>9}  {}",
            r.id,
            pair(fuel(&r.old), fuel(&r.new), 2),
            delta(fuel(&r.old), fuel(&r.new)),
            pair(time(&r.old), time(&r.new), 1),
            delta(time(&r.old), time(&r.new)),
            coll,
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
        let _ = writeln!(s, "REGRESSED {}: {}", r.id, r.reasons.join("; "));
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
        if c.regressed() == 0 { "PASS" } else { "FAIL" }
    );
    s
}

fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            // XML 1.0 forbids most control characters, even escaped.
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// The JUnit XML document: one testsuite, one testcase per run.
pub fn junit_xml(c: &Comparison) -> String {
    let failures = c.regressed();
    let skipped = c
        .runs
        .iter()
        .filter(|r| {
            matches!(
                r.verdict,
                Verdict::New | Verdict::StillFailed | Verdict::GoneFailed
            )
        })
        .count();
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        s,
        "<testsuite name=\"multicruise regress\" tests=\"{}\" failures=\"{failures}\" errors=\"0\" skipped=\"{skipped}\">",
        c.runs.len()
    );
    for r in &c.runs {
        let _ = write!(
            s,
            "  <testcase classname=\"regress.{}.{}\" name=\"{}\"",
            xml_escape(&r.key.map),
            xml_escape(&r.key.traffic),
            xml_escape(&r.id)
        );
        match r.verdict {
            Verdict::Regressed => {
                let msg = r.reasons.join("; ");
                let _ = writeln!(
                    s,
                    ">\n    <failure type=\"regression\" message=\"{}\">{}</failure>\n  </testcase>",
                    xml_escape(&msg),
                    xml_escape(&r.reasons.join("\n"))
                );
            }
            Verdict::New | Verdict::StillFailed | Verdict::GoneFailed => {
                let _ = writeln!(
                    s,
                    ">\n    <skipped message=\"{}\"/>\n  </testcase>",
                    xml_escape(r.verdict.as_str())
                );
            }
            Verdict::Pass | Verdict::Fixed => {
                let _ = writeln!(s, "/>");
            }
        }
    }
    s.push_str("</testsuite>\n");
    s
}

fn results_path(p: &Path) -> PathBuf {
    if p.is_dir() {
        p.join("results.json")
    } else {
        p.to_owned()
    }
}

fn check_option(option: &'static str, value: f64) -> Result<f64, RegressError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(RegressError::BadOption { option, value })
    }
}

/// Parameters from the command line.
pub fn params(args: &RegressArgs) -> Result<RegressParams, RegressError> {
    Ok(RegressParams {
        fuel_tolerance_pct: check_option("tolerance-pct", args.tolerance_pct)?,
        time_tolerance_pct: check_option("time-tolerance-pct", args.time_tolerance_pct)?,
        fuel_metric: args.fuel_metric,
        min_gap_floor_m: check_option("min-gap-floor-m", args.min_gap_floor_m)?,
        min_ttc_floor_s: check_option("min-ttc-floor-s", args.min_ttc_floor_s)?,
        safety_margin_pct: check_option("safety-margin-pct", args.safety_margin_pct)?,
        ..RegressParams::default()
    })
}

/// Reads both files, compares, prints the table and writes the JUnit file.
pub fn run(args: &RegressArgs) -> Result<Comparison, RegressError> {
    let p = params(args)?;
    let baseline = Results::read(&args.baseline).map_err(RegressError::Baseline)?;
    let new = Results::read(&results_path(&args.dir)).map_err(RegressError::Current)?;
    let c = compare(&baseline, &new, &p);
    print!("{}", render_table(&c));
    if let Some(path) = &args.junit {
        crate::suite::results::write_atomic(path, junit_xml(&c).as_bytes()).map_err(
            |e| match e {
                crate::suite::SuiteError::Write { path, source } => {
                    RegressError::Junit { path, source }
                }
                other => RegressError::Junit {
                    path: path.clone(),
                    source: std::io::Error::other(other.to_string()),
                },
            },
        )?;
    }
    Ok(c)
}

/// Runs `multicruise regress`: exits the process with 1 if a run regressed and with 2 if the
/// comparison was impossible (see the module documentation); returns only on success.
pub fn main(args: RegressArgs) -> Result<(), RegressError> {
    match run(&args) {
        Ok(c) if c.regressed() == 0 => Ok(()),
        Ok(_) => {
            let _ = std::io::stdout().flush();
            std::process::exit(1)
        }
        Err(e) => {
            let _ = std::io::stdout().flush();
            eprintln!("multicruise: error: {}", crate::cli::error_chain(&e));
            std::process::exit(2)
        }
    }
}
