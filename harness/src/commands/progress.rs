//! Progress on a terminal: one indicatif bar style for every command, and the suite's
//! per-run lines. Nothing is drawn when stderr is not a terminal.

use std::io::{IsTerminal, Write};

use indicatif::{ProgressBar, ProgressStyle};

use crate::suite::{Finished, SuiteProgress};

/// A bar of `len` steps drawn with `template`, or `None` when stderr is not a terminal.
pub fn bar(len: u64, template: &str, msg: String) -> Option<ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let bar = ProgressBar::new(len);
        bar.set_style(
            ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_message(msg);
        bar
    })
}

/// A bar of a simulation's progress in per mille (`run`, `cycle`).
pub fn permille(what: &str, msg: String) -> Option<ProgressBar> {
    bar(
        1000,
        &format!(
            "{{spinner}} {what} {{msg}} [{{bar:40}}] {{percent}}% ({{elapsed}} / {{eta}} left)"
        ),
        msg,
    )
}

/// Sets a per-mille bar to `done / total`.
pub fn set_fraction(bar: &Option<ProgressBar>, done: f64, total: f64) {
    if let Some(b) = bar {
        b.set_position((1000.0 * done / total.max(1e-9)).clamp(0.0, 1000.0) as u64);
    }
}

/// Clears a bar.
pub fn finish(bar: Option<ProgressBar>) {
    if let Some(b) = bar {
        b.finish_and_clear();
    }
}

/// The suite's progress: a bar (runs done / total, failures, ETA) when stderr is a terminal,
/// else one plain line per finished run on stdout.
#[derive(Default)]
pub struct SuiteBar {
    bar: Option<ProgressBar>,
    total: usize,
    done: usize,
    failed: usize,
}

impl SuiteProgress for SuiteBar {
    fn planned(&mut self, runs: usize) {
        self.total = runs;
        self.bar = bar(
            runs as u64,
            "{spinner} suite [{bar:40}] {pos}/{len} runs, {msg} ({elapsed} / {eta} left)",
            "0 failed".into(),
        );
        if let Some(b) = &self.bar {
            b.enable_steady_tick(std::time::Duration::from_millis(200));
        }
    }

    fn finished(&mut self, f: &Finished) {
        self.done += 1;
        if !f.record.is_ok() {
            self.failed += 1;
        }
        let r = &f.record;
        let what = if f.skipped {
            "skipped (finished earlier, same inputs)".to_owned()
        } else if r.is_ok() {
            let m = r.metrics.as_ref();
            format!(
                "ok — fuel {:.1} g, {} s, {} lane changes, {} collisions ({:.1} s wall)",
                m.map_or(0.0, |m| m.fuel_g),
                m.and_then(|m| m.travel_time_s)
                    .map_or("—".into(), |t| format!("{t:.1}")),
                m.map_or(0, |m| m.lane_changes),
                m.map_or(0, |m| m.collisions),
                f.wall_time_s
            )
        } else {
            format!("FAILED — {}", r.error.as_deref().unwrap_or("unknown error"))
        };
        let line = format!("[{}/{}] {}: {what}", self.done, self.total, r.id);
        match &self.bar {
            Some(b) => {
                b.set_message(format!("{} failed", self.failed));
                b.inc(1);
                if !r.is_ok() {
                    b.println(line);
                }
            }
            None => {
                // A closed stdout (e.g. piped into `head`) must not stop the suite.
                let _ = writeln!(std::io::stdout(), "{line}");
            }
        }
    }
}

impl SuiteBar {
    /// Clears the bar.
    pub fn finish(self) {
        finish(self.bar);
    }
}
