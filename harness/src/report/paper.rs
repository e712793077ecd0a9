//! The paper's figures (data/paper_results.json): Table I per map and the reported savings.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use super::ReportError;

/// The copy of data/paper_results.json built into the binary (used unless `--paper` is given).
pub const BUNDLED_PAPER_RESULTS: &str = include_str!("../../../data/paper_results.json");

/// The paper's simple scenario (Section V-C).
#[derive(Debug, Clone, Deserialize)]
pub struct PaperSimple {
    pub road_length_m: f64,
    pub speed_limit_kmh: f64,
    pub slow_lead_speed_kmh: f64,
    pub multicruise_lane_changes: u32,
    /// MultiCruise's fuel saving against lane following [%], positive = less fuel.
    pub fuel_saving_vs_lane_following_pct: f64,
}

/// One map of the paper's Table I.
#[derive(Debug, Clone, Deserialize)]
pub struct PaperMap {
    pub overall_km: f64,
    pub highway_km: f64,
    pub highway_limit_kmh: f64,
    pub intersections: u32,
}

/// data/paper_results.json.
#[derive(Debug, Clone, Deserialize)]
pub struct PaperResults {
    pub source: String,
    pub simple_scenario: PaperSimple,
    /// Table I by map letter (`A` … `F`).
    pub maps: BTreeMap<String, PaperMap>,
    /// Reported savings [%] (positive = MultiCruise uses less fuel) by `<letter>_<traffic>`.
    pub reported_fuel_savings_pct: BTreeMap<String, f64>,
    #[serde(default)]
    pub reported_qualitative: Vec<String>,
}

impl PaperResults {
    /// The bundled copy.
    pub fn bundled() -> Result<Self, ReportError> {
        serde_json::from_str(BUNDLED_PAPER_RESULTS).map_err(|source| ReportError::Paper {
            file: "bundled data/paper_results.json".into(),
            source,
        })
    }

    /// Reads `path`.
    pub fn load(path: &Path) -> Result<Self, ReportError> {
        let text = std::fs::read_to_string(path).map_err(|source| ReportError::Read {
            file: path.to_owned(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|source| ReportError::Paper {
            file: path.display().to_string(),
            source,
        })
    }

    /// The paper's letter for a harness map name (`map_a` → `A`), if Table I has it.
    pub fn letter(&self, map: &str) -> Option<String> {
        let letter = map.strip_prefix("map_").unwrap_or(map).to_ascii_uppercase();
        self.maps.contains_key(&letter).then_some(letter)
    }

    /// The reported saving [%] (positive = less fuel) for a map letter and traffic level.
    pub fn reported_saving_pct(&self, letter: &str, traffic: &str) -> Option<f64> {
        self.reported_fuel_savings_pct
            .get(&format!("{letter}_{traffic}"))
            .copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_copy_parses_and_names_maps_a_to_f() {
        let p = PaperResults::bundled().unwrap();
        assert_eq!(
            p.maps.keys().cloned().collect::<Vec<_>>(),
            ["A", "B", "C", "D", "E", "F"]
        );
        assert_eq!(p.letter("map_b").as_deref(), Some("B"));
        assert_eq!(p.letter("simple"), None);
        assert!(p.reported_saving_pct("A", "moderate").is_some());
        assert!(p.reported_saving_pct("A", "heavy").is_none());
    }
}
