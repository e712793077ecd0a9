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
//! - a safety figure got worse: more collisions; more red lights run (stop lines crossed on
//!   red, judged whenever both records have figures, also for runs failed in both, and
//!   against 0 for a new run); more fallback ticks; the min gap [m] or min
//!   TTC [s] fell below its floor (2 m, 1.5 s) from above it (or fell further below it), or
//!   fell by more than `--safety-margin-pct` (20 %) while below its relevance limit (10 m, 4 s) —
//!   a gap going from 116 m to 38 m behind a lead is not a safety regression, 8 m to 5 m is.
//!
//! - its fuel fell by more than `--max-fuel-drop-pct` (default 25 %): a drop that large from one
//!   build to the next is implausible for a planner change and is how a broken FMU output, a
//!   lost fuel signal or a unit error shows (fuel → 0 is −100 %); the reason says so;
//! - it failed in both (`still failed`), or it is new and failed: a gate passes only runs that
//!   finished.
//!
//! The gate also fails, whatever the runs say, when an input that decides the figures changed
//! between the two results — the FMU (its content digest or GUID), the variable mapping, the
//! fuel table, the planner parameters, the traffic presets or a map's content — unless
//! `--allow-input-change` is given (a path that moved with the same content is only reported).
//!
//! Not regressions, but reported: new runs that finished, runs fixed (failed → ok), failed
//! baseline runs that are gone.
//!
//! Exit status: 0 when the gate passes, 1 when it fails (after printing the table and
//! writing the JUnit file), 2 when the results cannot be compared: unreadable or malformed
//! files, an unwritable JUnit file, or a results file that is empty or incomplete
//! (`complete: false`, a suite still running or interrupted). The command layer
//! (`commands::regress`) maps a [`Comparison`] and a [`RegressError`] to them. clap's usage
//! errors also exit 2.
//!
//! The JUnit file (`--junit FILE`) has one `<testsuite name="multicruise regress">` with one
//! `<testcase classname="regress.<map>.<traffic>" name="<run id>">` per run: a `<failure>`
//! (message: the reasons) for a regressed or still-failed run, `<skipped>` for a new run that
//! finished or a failed baseline run that is gone, and one `<testcase name="inputs">` that fails
//! when a gating input changed without `--allow-input-change`.

use std::path::{Path, PathBuf};

pub mod junit;
pub mod table;

pub use junit::junit_xml;
pub use table::render_table;

use crate::stats::relative_pct;
use crate::suite::results::{Results, RunKey, RunMetrics, RunRecord};

/// Which fuel figure a fuel regression is judged on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FuelMetric {
    /// `fuel_g_ke_corrected` [g] (default).
    KeCorrected,
    /// `fuel_g` [g].
    Raw,
}

impl FuelMetric {
    pub fn of(self, m: &RunMetrics) -> f64 {
        match self {
            FuelMetric::KeCorrected => m.fuel_g_ke_corrected,
            FuelMetric::Raw => m.fuel_g,
        }
    }
    pub fn name(self) -> &'static str {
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
    /// Largest plausible relative fuel drop per run [%], default 25 %: more is flagged as a
    /// regression (a broken output, not an improvement).
    pub max_fuel_drop_pct: f64,
    /// Whether a changed gating input (FMU, mapping, fuel table, planner parameters, presets,
    /// maps) is allowed; default false.
    pub allow_input_change: bool,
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
            max_fuel_drop_pct: 25.0,
            allow_input_change: false,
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
    #[error(
        "{which} {path}: cannot compare: {why} (finish or rerun the suite; a gate compares complete results only)"
    )]
    Incomplete {
        which: &'static str,
        path: PathBuf,
        why: String,
    },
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
    /// Whether this verdict fails the gate.
    pub fn fails(self) -> bool {
        matches!(self, Verdict::Regressed | Verdict::StillFailed)
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Regressed => "REGRESSED",
            Verdict::Fixed => "fixed",
            Verdict::StillFailed => "STILL FAILED",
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
    /// Inputs that differ between baseline and new results.
    pub input_changes: Vec<InputChange>,
}

/// An input that differs between the baseline and the new results.
#[derive(Debug, Clone, PartialEq)]
pub struct InputChange {
    /// `what: old → new`.
    pub text: String,
    /// Whether it decides the figures (content of the FMU, mapping, fuel table, planner
    /// parameters, presets or a map); paths, backend and harness version do not.
    pub gating: bool,
}

impl Comparison {
    /// Runs that fail the gate: regressed, or failed in both.
    pub fn regressed(&self) -> usize {
        self.runs.iter().filter(|r| r.verdict.fails()).count()
    }

    /// Gating input changes that are not allowed.
    pub fn blocking_input_changes(&self) -> Vec<&InputChange> {
        if self.params.allow_input_change {
            return Vec::new();
        }
        self.input_changes.iter().filter(|c| c.gating).collect()
    }

    /// Whether the gate passes: no failing run and no blocking input change.
    pub fn passes(&self) -> bool {
        self.regressed() == 0 && self.blocking_input_changes().is_empty()
    }
}

/// Relative change new against old [%] (positive = the new run is worse for fuel and time);
/// against a zero or missing reference, 0 when equal and +∞ otherwise, so that it fails.
fn change_pct(old: f64, new: f64) -> f64 {
    relative_pct(new, old).unwrap_or(if new == old { 0.0 } else { f64::INFINITY })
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
            change_pct(o, n)
        ));
    }
    None
}

fn compare_metrics(p: &RegressParams, o: &RunMetrics, n: &RunMetrics) -> Vec<String> {
    let mut reasons = Vec::new();
    let (fo, fn_) = (p.fuel_metric.of(o), p.fuel_metric.of(n));
    let df = change_pct(fo, fn_);
    if df > p.fuel_tolerance_pct {
        reasons.push(format!(
            "fuel ({}) {fo:.2} → {fn_:.2} g ({df:+.2} %, tolerance {} %)",
            p.fuel_metric.name(),
            p.fuel_tolerance_pct
        ));
    }
    if df < -p.max_fuel_drop_pct {
        reasons.push(format!(
            "fuel ({}) {fo:.2} → {fn_:.2} g ({df:+.2} %): an implausible drop (more than {} %); \
             check the FMU's fuel outputs and the mapping before trusting it",
            p.fuel_metric.name(),
            p.max_fuel_drop_pct
        ));
    }
    match (o.travel_time_s, n.travel_time_s) {
        (Some(to), Some(tn)) => {
            let dt = change_pct(to, tn);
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
    reasons.extend(red_lights_reason(o.red_lights_run, n.red_lights_run));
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

/// The red-light rule: more stop lines crossed on red than in the baseline (`old`; 0 for a
/// new run).
fn red_lights_reason(old: u64, new: u64) -> Option<String> {
    (new > old).then(|| format!("red lights run {old} → {new}"))
}

/// Red lights of a record (0 without figures).
fn red_lights_of(r: &RunRecord) -> u64 {
    r.metrics.as_ref().map_or(0, |m| m.red_lights_run)
}

fn compare_run(
    p: &RegressParams,
    old: Option<&RunRecord>,
    new: Option<&RunRecord>,
) -> (Verdict, Vec<String>) {
    match (old, new) {
        (None, Some(n)) if !n.is_ok() => (
            Verdict::StillFailed,
            std::iter::once(format!(
                "new run failed: {}",
                n.error.as_deref().unwrap_or("unknown error")
            ))
            .chain(red_lights_reason(0, red_lights_of(n)))
            .collect(),
        ),
        (None, _) => (Verdict::New, Vec::new()),
        (Some(o), None) if o.is_ok() => (
            Verdict::Regressed,
            vec!["missing from the new results (was ok)".into()],
        ),
        (Some(_), None) => (Verdict::GoneFailed, Vec::new()),
        (Some(o), Some(n)) => match (o.is_ok(), n.is_ok()) {
            (true, false) => (
                Verdict::Regressed,
                std::iter::once(format!(
                    "was ok, now failed: {}",
                    n.error.as_deref().unwrap_or("unknown error")
                ))
                .chain(red_lights_reason(red_lights_of(o), red_lights_of(n)))
                .collect(),
            ),
            (false, true) => (Verdict::Fixed, Vec::new()),
            (false, false) => (
                Verdict::StillFailed,
                std::iter::once(format!(
                    "failed in the baseline and still failed: {}",
                    n.error.as_deref().unwrap_or("unknown error")
                ))
                .chain(red_lights_reason(red_lights_of(o), red_lights_of(n)))
                .collect(),
            ),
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

fn input_changes(old: &Results, new: &Results) -> Vec<InputChange> {
    let show = |v: &dyn erased::Show| v.show();
    let digest = |v: &dyn erased::Show| v.digest();
    let (a, b) = (&old.inputs, &new.inputs);
    let mut out = Vec::new();
    let mut diff = |name: &str, x: String, y: String, gating: bool| {
        if x != y {
            out.push(InputChange {
                text: format!("{name}: {x} → {y}"),
                gating,
            });
        }
    };
    diff(
        "harness_version",
        old.harness_version.clone(),
        new.harness_version.clone(),
        false,
    );
    diff("fmu guid", a.fmu.guid.clone(), b.fmu.guid.clone(), true);
    diff(
        "fmu content",
        digest(&a.fmu.file),
        digest(&b.fmu.file),
        true,
    );
    diff("fmu path", show(&a.fmu.file), show(&b.fmu.file), false);
    diff(
        "fmu backend",
        a.fmu.backend.clone(),
        b.fmu.backend.clone(),
        false,
    );
    for (name, x, y) in [
        ("fmu mapping", &a.fmu.mapping, &b.fmu.mapping),
        ("fuel table", &a.fuel_table, &b.fuel_table),
        ("planner params", &a.planner_params, &b.planner_params),
    ] {
        let gating = digest(x) != digest(y);
        diff(name, show(x), show(y), gating);
    }
    let window = |i: &crate::suite::inputs::SuiteInputs| match i.traffic_window {
        None => "off".to_owned(),
        Some(w) => format!("on ({} m behind, {} m ahead)", w.0.behind_m, w.0.ahead_m),
    };
    let (wa, wb) = (window(a), window(b));
    let gating = wa != wb;
    diff("traffic window", wa, wb, gating);
    let gating = a.traffic_presets.digest != b.traffic_presets.digest;
    diff(
        "traffic presets",
        show(&a.traffic_presets),
        show(&b.traffic_presets),
        gating,
    );
    let maps =
        |i: &crate::suite::inputs::SuiteInputs| -> std::collections::BTreeMap<String, String> {
            i.maps
                .iter()
                .map(|m| {
                    let stem = m.path.file_stem().map(|s| s.to_string_lossy().into_owned());
                    (stem.unwrap_or_default(), m.digest.clone())
                })
                .collect()
        };
    let (ma, mb) = (maps(a), maps(b));
    for (stem, da) in &ma {
        if let Some(db) = mb.get(stem).filter(|db| *db != da) {
            diff(&format!("map {stem}"), da.clone(), db.clone(), true);
        }
    }
    out
}

/// Short textual forms of inputs for the "inputs changed" lines.
mod erased {
    use crate::suite::inputs::FileDigest;

    pub trait Show {
        fn show(&self) -> String;
        /// The content digest alone ("default" for the bundled input).
        fn digest(&self) -> String;
    }
    impl Show for FileDigest {
        fn show(&self) -> String {
            format!("{} ({})", self.path.display(), self.digest)
        }
        fn digest(&self) -> String {
            self.digest.clone()
        }
    }
    impl Show for Option<FileDigest> {
        fn show(&self) -> String {
            self.as_ref().map_or("default".into(), Show::show)
        }
        fn digest(&self) -> String {
            self.as_ref().map_or("default".into(), Show::digest)
        }
    }
}

/// Why `r` cannot be compared: no runs, or not complete.
pub fn incompleteness(r: &Results) -> Option<String> {
    if r.runs.is_empty() {
        Some("it holds no runs".into())
    } else if !r.complete || r.runs.len() < r.runs_planned {
        Some(format!(
            "incomplete: {} of {} planned runs finished (complete: {})",
            r.runs.len(),
            r.runs_planned,
            r.complete
        ))
    } else {
        None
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

/// The results.json of `p`: `p` itself, or `p/results.json` for a suite folder.
pub fn results_path(p: &Path) -> PathBuf {
    if p.is_dir() {
        p.join("results.json")
    } else {
        p.to_owned()
    }
}

/// Checks a threshold given on the command line: finite and ≥ 0.
pub fn check_threshold(option: &'static str, value: f64) -> Result<f64, RegressError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(RegressError::BadOption { option, value })
    }
}

/// Reads the baseline and the new results (a results.json or a suite folder) and compares them.
pub fn compare_files(
    baseline: &Path,
    new: &Path,
    params: &RegressParams,
) -> Result<Comparison, RegressError> {
    let new_path = results_path(new);
    let old = Results::read(baseline).map_err(RegressError::Baseline)?;
    let new = Results::read(&new_path).map_err(RegressError::Current)?;
    for (which, path, r) in [
        ("baseline", baseline, &old),
        ("results", new_path.as_path(), &new),
    ] {
        if let Some(why) = incompleteness(r) {
            return Err(RegressError::Incomplete {
                which,
                path: path.to_owned(),
                why,
            });
        }
    }
    Ok(compare(&old, &new, params))
}

/// Writes the JUnit XML of `c` to `path`, atomically.
pub fn write_junit(c: &Comparison, path: &Path) -> Result<(), RegressError> {
    crate::suite::results::write_atomic(path, junit::junit_xml(c).as_bytes()).map_err(|e| match e {
        crate::suite::SuiteError::Write { path, source } => RegressError::Junit { path, source },
        other => RegressError::Junit {
            path: path.to_owned(),
            source: std::io::Error::other(other.to_string()),
        },
    })
}
