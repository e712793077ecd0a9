//! Traffic presets (`maps/traffic.toml`): density per segment kind, truck share, desired-speed
//! spread.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::map::{MapError, SegmentKind};

/// Background traffic of one preset, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct TrafficPreset {
    /// Preset name (`moderate`, `heavy`, or `none`).
    pub name: String,
    /// Lane length per vehicle \[m\] on highway, on_ramp, off_ramp and arterial segments;
    /// `None` = no background traffic.
    pub spacing_m: Option<Spacing>,
    /// Share of trucks among generated vehicles (0–1).
    pub truck_share: f64,
    /// Mean of the desired-speed factor (desired speed = factor × speed limit).
    pub desired_speed_factor_mean: f64,
    /// Standard deviation of the desired-speed factor (normal, truncated at ±2 sd).
    pub desired_speed_factor_sd: f64,
    /// Trucks' top desired speed [m/s].
    pub truck_max_speed_mps: f64,
}

/// Lane length per vehicle \[m\] for each segment kind.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spacing {
    /// Highway [m per vehicle per lane].
    pub highway: f64,
    /// On-ramp.
    pub on_ramp: f64,
    /// Off-ramp.
    pub off_ramp: f64,
    /// Arterial.
    pub arterial: f64,
}

impl Spacing {
    /// Spacing \[m\] for a segment kind.
    pub fn for_kind(&self, kind: SegmentKind) -> f64 {
        match kind {
            SegmentKind::Highway => self.highway,
            SegmentKind::OnRamp => self.on_ramp,
            SegmentKind::OffRamp => self.off_ramp,
            SegmentKind::Arterial => self.arterial,
        }
    }
}

impl TrafficPreset {
    /// No background traffic (scripted vehicles only).
    pub fn none() -> Self {
        Self {
            name: "none".into(),
            spacing_m: None,
            truck_share: 0.0,
            desired_speed_factor_mean: 1.0,
            desired_speed_factor_sd: 0.0,
            truck_max_speed_mps: 25.0,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PresetsFile {
    preset: BTreeMap<String, PresetFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PresetFile {
    #[serde(default)]
    #[allow(dead_code)]
    description: String,
    spacing_m_per_vehicle_per_lane: Spacing,
    truck_share: f64,
    desired_speed_factor_mean: f64,
    desired_speed_factor_sd: f64,
    truck_max_speed_kmh: f64,
}

/// All presets of one file, by name (ordered).
#[derive(Debug, Clone, PartialEq)]
pub struct TrafficPresets {
    presets: BTreeMap<String, TrafficPreset>,
}

impl TrafficPresets {
    /// Reads and checks a presets file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, MapError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| MapError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Parses and checks presets text; `file` is used in error messages only.
    pub fn from_toml_str(text: &str, file: impl AsRef<Path>) -> Result<Self, MapError> {
        let file = file.as_ref();
        let raw: PresetsFile =
            toml::from_str(text).map_err(|e| MapError::from_toml(file.to_path_buf(), text, &e))?;
        let c = crate::map::error_checker(file);
        let mut presets = BTreeMap::new();
        for (name, p) in raw.preset {
            let f = |n: &str| format!("preset.{name}.{n}");
            let sp = p.spacing_m_per_vehicle_per_lane;
            for (k, v) in [
                ("highway", sp.highway),
                ("on_ramp", sp.on_ramp),
                ("off_ramp", sp.off_ramp),
                ("arterial", sp.arterial),
            ] {
                c.range(
                    &f(&format!("spacing_m_per_vehicle_per_lane.{k}")),
                    v,
                    10.0,
                    100_000.0,
                    "m per vehicle per lane",
                )?;
            }
            c.range(&f("truck_share"), p.truck_share, 0.0, 1.0, "(a share)")?;
            c.range(
                &f("desired_speed_factor_mean"),
                p.desired_speed_factor_mean,
                0.5,
                1.5,
                "(× speed limit)",
            )?;
            c.range(
                &f("desired_speed_factor_sd"),
                p.desired_speed_factor_sd,
                0.0,
                0.3,
                "(× speed limit)",
            )?;
            c.range(
                &f("truck_max_speed_kmh"),
                p.truck_max_speed_kmh,
                30.0,
                130.0,
                "km/h",
            )?;
            presets.insert(
                name.clone(),
                TrafficPreset {
                    name,
                    spacing_m: Some(sp),
                    truck_share: p.truck_share,
                    desired_speed_factor_mean: p.desired_speed_factor_mean,
                    desired_speed_factor_sd: p.desired_speed_factor_sd,
                    truck_max_speed_mps: crate::units::kmh_to_mps(p.truck_max_speed_kmh),
                },
            );
        }
        Ok(Self { presets })
    }

    /// The preset `name`; `none` always exists (no background traffic).
    pub fn get(&self, name: &str) -> Result<TrafficPreset, UnknownPreset> {
        if name == "none" {
            return Ok(TrafficPreset::none());
        }
        self.presets
            .get(name)
            .cloned()
            .ok_or_else(|| UnknownPreset {
                name: name.to_string(),
                allowed: self
                    .names()
                    .chain(std::iter::once("none"))
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// Preset names in order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.presets.keys().map(String::as_str)
    }
}

/// A preset name not in the file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown traffic preset `{name}`; allowed: {allowed}")]
pub struct UnknownPreset {
    /// The name asked for.
    pub name: String,
    /// The names available.
    pub allowed: String,
}
