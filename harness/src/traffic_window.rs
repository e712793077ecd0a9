//! The traffic window option: `run`, `suite` and `plan --traffic-window on|off`. On, the traffic
//! world simulates background traffic only in a stretch around the ego
//! ([`multicruise_world::TrafficWindow`] at its defaults, `world/src/world/window.rs`); off (the
//! default), on the whole route, as before the option.
//!
//! A windowed run carries its window (extents in metres) in its inputs (fingerprint, so that
//! `merge` and `regress` never mix windowed with unwindowed runs), in results.json's `inputs`
//! and in its summary.json (`traffic_window`); a run without the window carries none of these,
//! so its files are those of a version without the option.

use multicruise_world::TrafficWindow;

/// A run's window as its inputs store it (results.json, suite_inputs.json, the fingerprint):
/// the extents \[m\], compared bit by bit (a window is validated finite, so this is a total
/// equality).
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct StoredWindow(pub TrafficWindow);

impl PartialEq for StoredWindow {
    fn eq(&self, other: &Self) -> bool {
        let bits = |w: &TrafficWindow| [w.ahead_m, w.behind_m, w.edge_sample_m].map(f64::to_bits);
        bits(&self.0) == bits(&other.0)
    }
}

impl Eq for StoredWindow {}

/// `--traffic-window`: whether the traffic world is windowed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TrafficWindowMode {
    /// The whole route is simulated.
    #[default]
    Off,
    /// Only [`TrafficWindow::default`] around the ego.
    On,
}

impl TrafficWindowMode {
    /// Both values, as `--traffic-window` takes them.
    pub const ALL: [TrafficWindowMode; 2] = [Self::Off, Self::On];

    /// The name on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Off => "off",
            Self::On => "on",
        }
    }

    /// The window the traffic world gets (`None`: the whole route).
    pub fn window(self) -> Option<TrafficWindow> {
        match self {
            Self::Off => None,
            Self::On => Some(TrafficWindow::default()),
        }
    }

    /// The window as the inputs store it.
    pub fn stored(self) -> Option<StoredWindow> {
        self.window().map(StoredWindow)
    }

    /// The mode of a run's stored window (`None`: off).
    pub fn of(window: Option<StoredWindow>) -> Self {
        if window.is_some() {
            Self::On
        } else {
            Self::Off
        }
    }
}

impl std::fmt::Display for TrafficWindowMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for TrafficWindowMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|m| m.as_str() == s)
            .ok_or_else(|| format!("unknown traffic window {s:?}: allowed are on, off"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_bad_names_are_refused() {
        for m in TrafficWindowMode::ALL {
            assert_eq!(m.as_str().parse::<TrafficWindowMode>(), Ok(m));
            assert_eq!(TrafficWindowMode::of(m.stored()), m);
        }
        let e = "yes".parse::<TrafficWindowMode>().unwrap_err();
        assert!(e.contains("allowed are on, off"), "{e}");
        assert_eq!(TrafficWindowMode::default().window(), None);
    }
}
