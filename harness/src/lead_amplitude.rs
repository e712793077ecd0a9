//! The unsteady lead's speed amplitude [m/s] of a sweep: `run --lead-amplitude-mps A` and
//! `suite --lead-amplitudes-mps A,…` set the `oscillation` amplitude of every scripted vehicle
//! of a map that has one (e.g. `maps/disturbed/simple_unsteady.toml`) through
//! [`multicruise_world::Map::with_lead_amplitude`]; 0 = a steady lead.
//!
//! A swept run carries its amplitude in its key (run id `…_a<A>mps_s<seed>`), its inputs
//! (fingerprint), its summary.json (`lead_amplitude_mps`) and its aggregate; a run without the
//! option carries none of these, so its files are those of a version without sweeps.

use serde::{Deserialize, Serialize};

pub use multicruise_world::map::MAX_AMPLITUDE_MPS;

/// A validated amplitude [m/s]: finite, in 0–[`MAX_AMPLITUDE_MPS`]. Totally ordered (no NaN).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct LeadAmplitude(f64);

impl Eq for LeadAmplitude {}

impl PartialOrd for LeadAmplitude {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for LeadAmplitude {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

impl std::hash::Hash for LeadAmplitude {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.0.to_bits().hash(state);
    }
}

/// What an amplitude must be, for error messages.
pub const ALLOWED: &str = "a speed in m/s from 0 (steady) to 10 (MAX_AMPLITUDE_MPS)";

impl LeadAmplitude {
    /// `amplitude_mps` if finite and in 0–[`MAX_AMPLITUDE_MPS`] (−0 becomes 0).
    pub fn new(amplitude_mps: f64) -> Option<Self> {
        (amplitude_mps.is_finite() && (0.0..=MAX_AMPLITUDE_MPS).contains(&amplitude_mps))
            .then_some(Self(amplitude_mps + 0.0))
    }

    /// The amplitude [m/s].
    pub fn mps(self) -> f64 {
        self.0
    }

    /// The run-id part: `a2mps`, `a0mps`, `a2.5mps`.
    pub fn id_part(self) -> String {
        format!("a{}mps", self.0)
    }
}

impl std::fmt::Display for LeadAmplitude {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// Parses one amplitude of the command line (clap's value parser; clap names the option).
pub fn parse(text: &str) -> Result<LeadAmplitude, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a number; allowed: {ALLOWED}"))?;
    LeadAmplitude::new(v).ok_or_else(|| format!("{text} m/s is out of range; allowed: {ALLOWED}"))
}

/// The amplitudes sorted, each once.
pub fn sorted_unique(amplitudes: &[LeadAmplitude]) -> Vec<LeadAmplitude> {
    let mut a = amplitudes.to_vec();
    a.sort();
    a.dedup();
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses_with_the_allowed_range() {
        assert_eq!(parse("2").unwrap().mps(), 2.0);
        assert_eq!(parse(" 0 ").unwrap().id_part(), "a0mps");
        assert_eq!(parse("-0").unwrap().id_part(), "a0mps");
        assert_eq!(parse("2.5").unwrap().id_part(), "a2.5mps");
        for bad in ["-1", "NaN", "inf", "10.5", "two", ""] {
            let e = parse(bad).unwrap_err();
            assert!(e.contains("allowed: a speed in m/s from 0"), "{bad}: {e}");
        }
        let a = |x| LeadAmplitude::new(x).unwrap();
        assert_eq!(
            sorted_unique(&[a(4.0), a(0.0), a(2.0), a(4.0)]),
            vec![a(0.0), a(2.0), a(4.0)]
        );
    }
}
