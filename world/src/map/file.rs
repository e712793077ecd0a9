//! The map file as written (TOML, units in the field names). Converted to [`super::Map`]
//! (SI units, checked) by the loader. Every table rejects unknown fields.

use serde::Deserialize;

/// Kind of a route segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentKind {
    /// Urban or suburban road with signalised intersections.
    Arterial,
    /// Ramp onto a highway.
    OnRamp,
    /// Controlled-access highway: no intersections; may have exits.
    Highway,
    /// Ramp off a highway.
    OffRamp,
}

impl SegmentKind {
    /// The name used in files.
    pub fn as_str(self) -> &'static str {
        match self {
            SegmentKind::Arterial => "arterial",
            SegmentKind::OnRamp => "on_ramp",
            SegmentKind::Highway => "highway",
            SegmentKind::OffRamp => "off_ramp",
        }
    }
}

/// Kind of a vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum VehicleKind {
    /// Passenger car.
    #[default]
    Car,
    /// Heavy goods vehicle: slower, longer, keeps right.
    Truck,
    /// The ego vehicle (only in queries, never in files).
    Ego,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct MapFile {
    pub name: String,
    #[serde(default)]
    pub description: String,
    #[serde(default)]
    pub synthetic: bool,
    pub lane_width_m: Option<f64>,
    #[serde(default = "yes")]
    pub background_traffic: bool,
    pub ego: EgoFile,
    #[serde(default)]
    pub segment: Vec<SegmentFile>,
    #[serde(default)]
    pub scripted: Vec<ScriptedFile>,
    #[serde(default)]
    pub lane_slowdown: Vec<SlowdownFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SlowdownFile {
    pub name: Option<String>,
    pub lane: i64,
    pub from_s_m: f64,
    pub to_s_m: f64,
    pub speed_limit_kmh: f64,
    #[serde(default)]
    pub start_t_s: f64,
    pub end_t_s: Option<f64>,
}

fn yes() -> bool {
    true
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct EgoFile {
    #[serde(default)]
    pub start_s_m: f64,
    #[serde(default)]
    pub start_lane: i64,
    #[serde(default)]
    pub start_speed_kmh: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SegmentFile {
    pub kind: SegmentKind,
    pub name: Option<String>,
    pub length_m: f64,
    pub lanes: i64,
    pub speed_limit_kmh: f64,
    #[serde(default)]
    pub grade: Vec<GradePointFile>,
    #[serde(default)]
    pub curvature: Vec<CurvaturePointFile>,
    #[serde(default)]
    pub signal: Vec<SignalFile>,
    #[serde(default)]
    pub exit: Vec<ExitFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct GradePointFile {
    pub s_m: f64,
    pub grade_pct: Option<f64>,
    pub grade_rad: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct CurvaturePointFile {
    pub s_m: f64,
    pub curvature_1pm: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SignalFile {
    pub name: Option<String>,
    pub stop_line_m: f64,
    pub cycle_s: f64,
    pub green_s: f64,
    pub yellow_s: f64,
    #[serde(default)]
    pub offset_s: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ExitFile {
    pub name: Option<String>,
    pub at_m: f64,
    #[serde(default = "default_exit_share")]
    pub exit_share: f64,
}

fn default_exit_share() -> f64 {
    0.1
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ScriptedFile {
    pub name: Option<String>,
    #[serde(default)]
    pub kind: VehicleKind,
    pub lane: i64,
    pub start_s_m: f64,
    pub speed_kmh: Option<f64>,
    #[serde(default)]
    pub schedule: Vec<SchedulePointFile>,
    pub length_m: Option<f64>,
    pub width_m: Option<f64>,
    pub oscillation: Option<OscillationFile>,
    #[serde(default)]
    pub braking: Vec<BrakingFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct OscillationFile {
    #[serde(default = "default_shape")]
    pub shape: super::script::OscillationShape,
    pub amplitude_mps: f64,
    pub period_s: f64,
    #[serde(default)]
    pub phase_deg: f64,
    #[serde(default)]
    pub seed: u64,
}

fn default_shape() -> super::script::OscillationShape {
    super::script::OscillationShape::Sine
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct BrakingFile {
    pub at_t_s: Option<f64>,
    pub at_s_m: Option<f64>,
    pub decel_mps2: f64,
    pub to_speed_kmh: f64,
    #[serde(default)]
    pub hold_s: f64,
    pub recover_accel_mps2: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SchedulePointFile {
    pub t_s: f64,
    pub speed_kmh: f64,
}
