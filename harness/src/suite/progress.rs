//! Progress of a suite: an indicatif bar (runs done / total, failures, ETA) when stderr is a
//! terminal, else one plain line per finished run on stdout.

use std::io::{IsTerminal, Write};

use super::child::Finished;

/// Progress display.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: usize,
    done: usize,
    failed: usize,
}

impl Progress {
    pub fn new(total: usize) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} suite [{bar:40}] {pos}/{len} runs, {msg} ({elapsed} / {eta} left)",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b.set_message("0 failed");
            b.enable_steady_tick(std::time::Duration::from_millis(200));
            b
        });
        Self {
            bar,
            total,
            done: 0,
            failed: 0,
        }
    }

    /// Reports a finished (or skipped) run.
    pub fn finished(&mut self, f: &Finished) {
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

    pub fn finish(self) {
        if let Some(b) = self.bar {
            b.finish_and_clear();
        }
    }
}
