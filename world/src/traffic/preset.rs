//! Traffic presets (`maps/traffic.toml`): density per segment kind, truck share, desired-speed
//! spread.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use super::{DriverNoiseParams, RampMergeParams, TruckPowerParams};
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
    /// Driver noise on background vehicles (opt-in; `None` = deterministic IDM).
    pub driver_noise: Option<DriverNoiseParams>,
    /// Power-limited background trucks (opt-in; `None` = trucks limited by the IDM alone).
    pub truck_power: Option<TruckPowerParams>,
    /// Merging from the interchange on-ramps into gaps (opt-in; `None` = hole-filling entries).
    pub ramp_merge: Option<RampMergeParams>,
    /// Cars' IDM parameters instead of [`crate::TrafficParams`]' (opt-in; `None` = those).
    pub car_idm: Option<CarIdmOverride>,
}

/// A preset's replacement of the cars' IDM parameters (each field optional: unset ones keep the
/// [`crate::TrafficParams`] value). The `stop_and_go` preset uses the original IDM parameters
/// of Treiber, Hennecke & Helbing, "Congested traffic states in empirical observations and
/// microscopic simulations", Phys. Rev. E 62, 2000 (a = 0.73 m/s², b = 1.67 m/s², T = 1.6 s),
/// with which dense IDM traffic is string-unstable and forms stop-and-go waves.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarIdmOverride {
    /// Range [m/s²] a car's maximum acceleration a is drawn from.
    pub max_accel_range_mps2: Option<(f64, f64)>,
    /// Range [m/s²] a car's comfortable deceleration b is drawn from.
    pub comfortable_decel_range_mps2: Option<(f64, f64)>,
    /// Desired time headway T \[s\].
    pub time_headway_s: Option<f64>,
}

impl CarIdmOverride {
    /// `params` with these replacements.
    pub fn apply(&self, params: &mut crate::TrafficParams) {
        if let Some(r) = self.max_accel_range_mps2 {
            params.car_max_accel_range_mps2 = r;
            params.car_idm.max_accel_mps2 = r.1;
        }
        if let Some(r) = self.comfortable_decel_range_mps2 {
            params.car_comfortable_decel_range_mps2 = r;
            params.car_idm.comfortable_decel_mps2 = r.1;
        }
        if let Some(t) = self.time_headway_s {
            params.car_idm.time_headway_s = t;
        }
    }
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
            driver_noise: None,
            truck_power: None,
            ramp_merge: None,
            car_idm: None,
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
    driver_noise: Option<DriverNoiseParams>,
    truck_power: Option<TruckPowerParams>,
    ramp_merge: Option<RampMergeParams>,
    car_idm: Option<CarIdmOverride>,
}

/// Largest traffic-presets file accepted \[bytes\] (4 MiB; maps/traffic.toml is under 4 kB).
pub const MAX_PRESETS_FILE_BYTES: u64 = 4 << 20;

/// All presets of one file, by name (ordered).
#[derive(Debug, Clone, PartialEq)]
pub struct TrafficPresets {
    presets: BTreeMap<String, TrafficPreset>,
}

impl TrafficPresets {
    /// Reads and checks a presets file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, MapError> {
        let path = path.as_ref();
        let text =
            crate::map::read_limited(path, MAX_PRESETS_FILE_BYTES, "a traffic-presets file")?;
        Self::from_toml_str(&text, path)
    }

    /// Parses and checks presets text; `file` is used in error messages only.
    pub fn from_toml_str(text: &str, file: impl AsRef<Path>) -> Result<Self, MapError> {
        let file = file.as_ref();
        if text.len() as u64 > MAX_PRESETS_FILE_BYTES {
            return Err(MapError::TooLarge {
                file: file.to_path_buf(),
                bytes: text.len() as u64,
                limit_bytes: MAX_PRESETS_FILE_BYTES,
                what: "a traffic-presets file",
            });
        }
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
            if let Some(n) = &p.driver_noise {
                c.range(
                    &f("driver_noise.accel_sd_mps2"),
                    n.accel_sd_mps2,
                    0.0,
                    2.0,
                    "m/s²",
                )?;
                c.range(
                    &f("driver_noise.correlation_time_s"),
                    n.correlation_time_s,
                    0.1,
                    600.0,
                    "s",
                )?;
            }
            if let Some(t) = &p.truck_power {
                let g = |n: &str| f(&format!("truck_power.{n}"));
                c.range(&g("power_w"), t.power_w, 50_000.0, 1_000_000.0, "W")?;
                c.range(&g("mass_kg"), t.mass_kg, 3_500.0, 60_000.0, "kg")?;
                c.range(
                    &g("drivetrain_efficiency"),
                    t.drivetrain_efficiency,
                    0.5,
                    1.0,
                    "",
                )?;
                c.range(
                    &g("rolling_resistance_coeff"),
                    t.rolling_resistance_coeff,
                    0.0,
                    0.05,
                    "",
                )?;
                c.range(&g("drag_area_m2"), t.drag_area_m2, 1.0, 15.0, "m²")?;
                c.range(
                    &g("air_density_kgpm3"),
                    t.air_density_kgpm3,
                    0.9,
                    1.5,
                    "kg/m³",
                )?;
                c.range(&g("min_speed_mps"), t.min_speed_mps, 0.5, 10.0, "m/s")?;
            }
            if let Some(r) = &p.ramp_merge {
                let g = |n: &str| f(&format!("ramp_merge.{n}"));
                c.range(
                    &g("acceleration_lane_m"),
                    r.acceleration_lane_m,
                    50.0,
                    2000.0,
                    "m",
                )?;
                c.range(&g("approach_m"), r.approach_m, 10.0, 2000.0, "m")?;
                if let Some(h) = r.arrival_headway_s {
                    c.range(&g("arrival_headway_s"), h, 1.0, 3600.0, "s")?;
                }
                c.range(
                    &g("entry_speed_factor"),
                    r.entry_speed_factor,
                    0.1,
                    1.2,
                    "(× limit)",
                )?;
            }
            if let Some(o) = &p.car_idm {
                let g = |n: &str| f(&format!("car_idm.{n}"));
                for (name, r, lo, hi) in [
                    ("max_accel_range_mps2", o.max_accel_range_mps2, 0.2, 4.0),
                    (
                        "comfortable_decel_range_mps2",
                        o.comfortable_decel_range_mps2,
                        0.5,
                        5.0,
                    ),
                ] {
                    if let Some((a, b)) = r {
                        c.range(&g(name), a, lo, hi, "m/s² (low end)")?;
                        c.range(&g(name), b, a, hi, "m/s² (high end, at least the low end)")?;
                    }
                }
                if let Some(t) = o.time_headway_s {
                    c.range(&g("time_headway_s"), t, 0.5, 3.0, "s")?;
                }
            }
            presets.insert(
                name.clone(),
                TrafficPreset {
                    name,
                    spacing_m: Some(sp),
                    truck_share: p.truck_share,
                    desired_speed_factor_mean: p.desired_speed_factor_mean,
                    desired_speed_factor_sd: p.desired_speed_factor_sd,
                    truck_max_speed_mps: crate::units::kmh_to_mps(p.truck_max_speed_kmh),
                    driver_noise: p.driver_noise,
                    truck_power: p.truck_power,
                    ramp_merge: p.ramp_merge,
                    car_idm: p.car_idm,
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
