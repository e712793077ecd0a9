//! Captures the FMU logger lines of native instances.
//!
//! The `fmi` crate installs its own C logger callback, which formats the FMU's message and
//! forwards it to the `log` facade with the record's `target` set to the instance name and its
//! module path set to `"logger"`. This module installs a `log::Log` that files those records
//! under their instance (each native instance gets a unique name), keeping the last
//! [`MAX_LINES`] per instance, so that errors can quote what the FMU said. Records from anywhere
//! else are dropped unless `MULTICRUISE_LOG=1`, which echoes them to stderr.
//!
//! FMI 3.0 log records carry no instance name (the `fmi` crate passes no instance environment
//! and files them under module path `"fmu"`, target = the category); they go to the instance
//! whose call is running on this thread ([`LogCapture::scoped`]).

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};

/// Lines kept per instance (the most recent ones).
pub const MAX_LINES: usize = 200;

type Registry = Mutex<BTreeMap<String, Vec<String>>>;

thread_local! {
    /// The instance whose FMI 3.0 call runs on this thread.
    static CURRENT: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

fn registry() -> &'static Registry {
    static REG: OnceLock<Registry> = OnceLock::new();
    REG.get_or_init(|| Mutex::new(BTreeMap::new()))
}

struct CaptureLogger {
    echo: bool,
}

impl log::Log for CaptureLogger {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }

    fn log(&self, record: &log::Record) {
        let fmi3_owner = if record.module_path() == Some("fmu") {
            CURRENT.with(|c| c.borrow().clone())
        } else {
            None
        };
        let owner = match (&fmi3_owner, record.module_path()) {
            (Some(name), _) => Some(name.as_str()),
            (None, Some("logger")) => Some(record.target()),
            _ => None,
        };
        if let Some(owner) = owner {
            let mut reg = registry().lock().unwrap_or_else(|p| p.into_inner());
            if let Some(lines) = reg.get_mut(owner) {
                if lines.len() >= MAX_LINES {
                    lines.remove(0);
                }
                lines.push(format!("[{}] {}", record.level(), record.args()));
                return;
            }
        }
        if self.echo {
            eprintln!("{} {}: {}", record.level(), record.target(), record.args());
        }
    }

    fn flush(&self) {}
}

/// Whether the capturing logger is installed (false if the program installed another one first).
fn install() -> bool {
    static INSTALLED: OnceLock<bool> = OnceLock::new();
    *INSTALLED.get_or_init(|| {
        let echo = std::env::var_os("MULTICRUISE_LOG").is_some_and(|v| v == "1");
        let ok = log::set_boxed_logger(Box::new(CaptureLogger { echo })).is_ok();
        if ok {
            log::set_max_level(log::LevelFilter::Trace);
        }
        ok
    })
}

/// A registered capture buffer; unregisters on drop.
#[derive(Debug)]
pub struct LogCapture {
    name: String,
    installed: bool,
}

impl LogCapture {
    /// Registers a fresh, unique instance name (`"{prefix}-{n}"`).
    pub fn register(prefix: &str) -> Self {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let installed = install();
        let name = format!("{prefix}-{}", COUNTER.fetch_add(1, Ordering::Relaxed));
        registry()
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(name.clone(), Vec::new());
        Self { name, installed }
    }

    /// The instance name to pass to `fmi2Instantiate`.
    pub fn instance_name(&self) -> &str {
        &self.name
    }

    /// Runs `f` (an FMI 3.0 call of this instance), filing the log records it causes here.
    pub fn scoped<T>(&self, f: impl FnOnce() -> T) -> T {
        let previous = CURRENT.with(|c| c.replace(Some(self.name.clone())));
        let r = f();
        CURRENT.with(|c| *c.borrow_mut() = previous);
        r
    }

    /// The captured lines so far.
    pub fn lines(&self) -> Vec<String> {
        if !self.installed {
            return vec!["(FMU log not captured: another `log` logger is installed)".into()];
        }
        registry()
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .get(&self.name)
            .cloned()
            .unwrap_or_default()
    }
}

impl Drop for LogCapture {
    fn drop(&mut self) {
        registry()
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .remove(&self.name);
    }
}
