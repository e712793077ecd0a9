//! The MCAP channels of a run (docs/design.md §7): topics, JSON schemas and message types.
//!
//! Road frame for the 3D scene: x along the route [m] (the route straightened), y to the left
//! from the right edge of lane 0 [m], z up.

use std::collections::BTreeMap;

use nalgebra::UnitQuaternion;
use serde::Serialize;

use super::params::{RecordLevel, RecordRange};
use crate::recorder::{Channel, ChannelOptions, RecordError, Recorder};

pub const TOPIC_EGO_STATE: &str = "/ego/state";
pub const TOPIC_EGO_PLAN: &str = "/ego/plan";
pub const TOPIC_EGO_FMU: &str = "/ego/fmu";
pub const TOPIC_TRAFFIC: &str = "/traffic";
pub const TOPIC_EVENTS: &str = "/events";
pub const TOPIC_SCENE: &str = "/scene";

/// Every topic a run writes.
pub const TOPICS: [&str; 6] = [
    TOPIC_EGO_STATE,
    TOPIC_EGO_PLAN,
    TOPIC_EGO_FMU,
    TOPIC_TRAFFIC,
    TOPIC_EVENTS,
    TOPIC_SCENE,
];

const EGO_STATE_SCHEMA: &str = r#"{"title":"multicruise.EgoState","type":"object","properties":{
"time_s":{"type":"number","description":"simulation time [s]"},
"s_m":{"type":"number","description":"front bumper along the route [m]"},
"v_mps":{"type":"number","description":"speed [m/s]"},
"a_mps2":{"type":"number","description":"acceleration [m/s^2]"},
"accel_cmd_mps2":{"type":"number","description":"planner command held this step [m/s^2]"},
"lane":{"type":"integer","description":"lane (0 = rightmost; during a change the origin)"},
"target_lane":{"type":["integer","null"],"description":"lane being entered, if changing"},
"lateral_m":{"type":"number","description":"centre line from the right edge of lane 0 [m]"},
"yaw_rad":{"type":"number","description":"heading relative to the road [rad]"},
"grade_rad":{"type":"number","description":"road grade at the ego [rad]"},
"speed_limit_mps":{"type":"number","description":"speed limit at the ego [m/s]"}},
"required":["time_s","s_m","v_mps","a_mps2","lane","lateral_m","yaw_rad"]}"#;

const EGO_PLAN_SCHEMA: &str = r#"{"title":"multicruise.Decision","type":"object",
"description":"one planner tick: command, lane-change state and the explanation (per lane gamma, penalty, feasibility, reason)",
"properties":{"time_s":{"type":"number"},"accel_cmd_mps2":{"type":"number"},"fallback":{"type":"boolean"},
"lane_change":{"type":"object"},"events":{"type":"array"},
"explanation":{"type":"object","properties":{"protocol":{"type":"string"},"lanes":{"type":"array","items":{"type":"object",
"properties":{"lane":{"type":"integer"},"role":{"type":"string"},"enterable":{"type":"boolean"},"gamma":{"type":["object","null"]},
"penalty_g":{"type":["number","null"],"description":"lane-change penalty P [g]; null: infinite (JSON has no infinity): no change may start at the end of the last one"},"keep_right_g":{"type":"number"},"cost_g":{"type":["number","null"]},
"candidates":{"type":"integer"},"feasible_candidates":{"type":"integer"}}}},
"chosen_lane":{"type":"integer"},"reason":{"type":"object"},"reason_text":{"type":"string"}}}},
"required":["time_s","accel_cmd_mps2","fallback","lane_change","explanation"]}"#;

const EGO_FMU_SCHEMA: &str = r#"{"title":"multicruise.FmuOutputs","type":"object",
"description":"every mapped FMU signal after the step, in harness SI units (signal name -> value)",
"properties":{"time_s":{"type":"number"},"signals":{"type":"object","additionalProperties":{"type":"number"}}},
"required":["time_s","signals"]}"#;

const TRAFFIC_SCHEMA: &str = r#"{"title":"multicruise.Traffic","type":"object","properties":{
"time_s":{"type":"number"},
"vehicles":{"type":"array","items":{"type":"object","properties":{
"id":{"type":"integer"},"kind":{"type":"string"},"lane":{"type":"integer"},
"s_m":{"type":"number","description":"front bumper [m]"},"lateral_m":{"type":"number"},
"v_mps":{"type":"number"},"a_mps2":{"type":"number"}},"required":["id","lane","s_m","v_mps","a_mps2"]}}},
"required":["time_s","vehicles"]}"#;

const EVENTS_SCHEMA: &str = r#"{"title":"multicruise.Event","type":"object","properties":{
"time_s":{"type":"number"},
"kind":{"type":"string","enum":["start","lane_change_started","lane_change_completed","lane_change_aborted","lane_change_abort_completed","signal","fallback","collision","arrived","error"]},
"text":{"type":"string"},"data":{"type":"object"}},"required":["time_s","kind","text"]}"#;

/// Foxglove's official `foxglove.SceneUpdate` JSON schema, verbatim (npm `@foxglove/schemas`
/// 2.1.0, MIT; source and licence in tests/fixtures/foxglove/README.md), so that the channel's
/// embedded schema is the one Foxglove publishes.
pub const SCENE_SCHEMA: &str = include_str!("foxglove.SceneUpdate.json");

/// The name of the MCAP metadata record that states the recording (`record_level` and the rates).
pub const RECORDING_METADATA: &str = "multicruise.recording";

/// The channels of a run, added to a recorder.
#[derive(Debug, Clone, Copy)]
pub struct RunChannels {
    pub ego_state: Channel,
    pub ego_plan: Channel,
    pub ego_fmu: Channel,
    pub traffic: Channel,
    pub events: Channel,
    pub scene: Channel,
}

impl RunChannels {
    /// Adds every channel of a run to `rec`, decimated as `level` says, and states the level
    /// in the metadata record [`RECORDING_METADATA`].
    pub fn add(rec: &mut Recorder, level: RecordLevel) -> Result<Self, RecordError> {
        let r = level.rates();
        let opts = |period_s| ChannelOptions {
            period_s,
            float_digits: r.float_digits,
        };
        rec.write_metadata(RECORDING_METADATA, recording_metadata(level))?;
        Ok(Self {
            ego_state: rec.add_channel_with(
                TOPIC_EGO_STATE,
                "multicruise.EgoState",
                EGO_STATE_SCHEMA,
                opts(r.ego_state_period_s),
            )?,
            ego_plan: rec.add_channel_with(
                TOPIC_EGO_PLAN,
                "multicruise.Decision",
                EGO_PLAN_SCHEMA,
                opts(r.ego_plan_period_s),
            )?,
            ego_fmu: rec.add_channel_with(
                TOPIC_EGO_FMU,
                "multicruise.FmuOutputs",
                EGO_FMU_SCHEMA,
                opts(r.ego_fmu_period_s),
            )?,
            traffic: rec.add_channel_with(
                TOPIC_TRAFFIC,
                "multicruise.Traffic",
                TRAFFIC_SCHEMA,
                opts(0.0),
            )?,
            events: rec.add_channel(TOPIC_EVENTS, "multicruise.Event", EVENTS_SCHEMA)?,
            scene: rec.add_channel_with(
                TOPIC_SCENE,
                "foxglove.SceneUpdate",
                SCENE_SCHEMA,
                opts(0.0),
            )?,
        })
    }
}

/// The metadata of [`RECORDING_METADATA`]: `record_level` and each channel's period [s]
/// (`-`: not written).
pub fn recording_metadata(level: RecordLevel) -> BTreeMap<String, String> {
    let r = level.rates();
    let period = |p: Option<f64>| p.map_or_else(|| "-".to_owned(), |p| p.to_string());
    let range = |g: RecordRange| match g {
        RecordRange::All => "all".to_owned(),
        RecordRange::Within(m) => format!("within {m} m"),
        RecordRange::Sensor => "sensor window".to_owned(),
    };
    [
        ("record_level", level.as_str().to_owned()),
        ("ego_state_period_s", period(Some(r.ego_state_period_s))),
        ("ego_fmu_period_s", period(Some(r.ego_fmu_period_s))),
        ("ego_plan_period_s", period(Some(r.ego_plan_period_s))),
        ("traffic_period_s", period(r.traffic_period_s)),
        ("traffic_range", range(r.traffic_range)),
        ("scene_period_s", period(r.scene_period_s)),
        ("scene_range", range(r.scene_range)),
        (
            "float_digits",
            r.float_digits
                .map_or_else(|| "exact".to_owned(), |d| d.to_string()),
        ),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_owned(), v))
    .collect()
}

/// `/ego/state`.
#[derive(Debug, Clone, Serialize)]
pub struct EgoStateMsg {
    pub time_s: f64,
    pub s_m: f64,
    pub v_mps: f64,
    pub a_mps2: f64,
    pub accel_cmd_mps2: f64,
    pub lane: u8,
    pub target_lane: Option<u8>,
    pub lateral_m: f64,
    pub yaw_rad: f64,
    pub grade_rad: f64,
    pub speed_limit_mps: f64,
}

/// `/ego/fmu`.
#[derive(Debug, Clone, Serialize)]
pub struct FmuOutputsMsg<'a> {
    pub time_s: f64,
    pub signals: BTreeMap<&'a str, f64>,
}

/// One vehicle of `/traffic`.
#[derive(Debug, Clone, Serialize)]
pub struct TrafficVehicleMsg {
    pub id: u32,
    pub kind: &'static str,
    pub lane: u8,
    pub s_m: f64,
    pub lateral_m: f64,
    pub v_mps: f64,
    pub a_mps2: f64,
}

/// `/traffic`.
#[derive(Debug, Clone, Serialize)]
pub struct TrafficMsg {
    pub time_s: f64,
    pub vehicles: Vec<TrafficVehicleMsg>,
}

/// `/events`.
#[derive(Debug, Clone, Serialize)]
pub struct EventMsg {
    pub time_s: f64,
    pub kind: &'static str,
    pub text: String,
    #[serde(skip_serializing_if = "serde_json::Value::is_null")]
    pub data: serde_json::Value,
}

/// Foxglove time / duration.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct FoxTime {
    pub sec: u64,
    pub nsec: u32,
}

impl FoxTime {
    pub fn from_s(t_s: f64) -> Self {
        let ns = crate::recorder::log_time_ns(t_s);
        Self {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// `x` rounded to centimetres [m]: positions in the 3D scene need no more, and short numbers
/// keep `/scene` small (the scene is a picture; `/traffic` and `/ego/state` keep full precision).
pub fn round_cm(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct Vec3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `foxglove.Quaternion`: a unit quaternion's vector part `x, y, z` and scalar part `w`, in
/// the schema's field order.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quat {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Quat {
    /// Rotation by `yaw_rad` about z (roll and pitch zero: the road frame is flat).
    pub fn yaw(yaw_rad: f64) -> Self {
        UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_rad).into()
    }
}

impl From<UnitQuaternion<f64>> for Quat {
    fn from(q: UnitQuaternion<f64>) -> Self {
        // nalgebra's i, j, k are foxglove's x, y, z.
        Self {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        }
    }
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct Pose {
    pub position: Vec3,
    pub orientation: Quat,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct Color {
    pub r: f64,
    pub g: f64,
    pub b: f64,
    pub a: f64,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct Cube {
    pub pose: Pose,
    pub size: Vec3,
    pub color: Color,
}

#[derive(Debug, Clone, Serialize)]
pub struct SceneEntity {
    pub timestamp: FoxTime,
    pub frame_id: &'static str,
    pub id: String,
    pub lifetime: FoxTime,
    pub frame_locked: bool,
    /// Key/value pairs; the official schema requires the array.
    pub metadata: Vec<KeyValue>,
    pub cubes: Vec<Cube>,
    /// The primitive arrays this harness does not draw, written empty because the official
    /// schema requires every one of them.
    #[serde(flatten)]
    pub unused: UnusedPrimitives,
}

/// `foxglove.KeyValuePair`.
#[derive(Debug, Clone, Serialize)]
pub struct KeyValue {
    pub key: String,
    pub value: String,
}

/// The primitive arrays of a `foxglove.SceneEntity` that stay empty here.
#[derive(Debug, Clone, Default, Serialize)]
pub struct UnusedPrimitives {
    pub arrows: [(); 0],
    pub spheres: [(); 0],
    pub cylinders: [(); 0],
    pub lines: [(); 0],
    pub triangles: [(); 0],
    pub texts: [(); 0],
    pub models: [(); 0],
}

/// `foxglove.SceneUpdate` on `/scene`.
#[derive(Debug, Clone, Serialize)]
pub struct SceneUpdate {
    pub deletions: Vec<serde_json::Value>,
    pub entities: Vec<SceneEntity>,
}

/// A road-aligned box: front bumper at `front_m`, centre line at `lateral_m`.
pub fn vehicle_cube(
    front_m: f64,
    length_m: f64,
    lateral_m: f64,
    width_m: f64,
    yaw_rad: f64,
    color: Color,
) -> Cube {
    Cube {
        pose: Pose {
            position: Vec3 {
                x: round_cm(front_m - 0.5 * length_m),
                y: round_cm(lateral_m),
                z: 0.75,
            },
            orientation: Quat::yaw(yaw_rad),
        },
        size: Vec3 {
            x: length_m,
            y: width_m,
            z: 1.5,
        },
        color,
    }
}

pub const EGO_COLOR: Color = Color {
    r: 0.1,
    g: 0.5,
    b: 1.0,
    a: 1.0,
};
pub const CAR_COLOR: Color = Color {
    r: 0.7,
    g: 0.7,
    b: 0.7,
    a: 1.0,
};
pub const TRUCK_COLOR: Color = Color {
    r: 0.9,
    g: 0.6,
    b: 0.2,
    a: 1.0,
};
pub const SCRIPTED_COLOR: Color = Color {
    r: 0.9,
    g: 0.2,
    b: 0.2,
    a: 1.0,
};
pub const ROAD_COLOR: Color = Color {
    r: 0.25,
    g: 0.25,
    b: 0.25,
    a: 1.0,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_quaternion_is_half_the_angle_about_z_in_foxglove_order() {
        for yaw_rad in [0.0, 0.05, -0.05, 1.0, -3.0] {
            let q = Quat::yaw(yaw_rad);
            // The closed form `(0, 0, sin ψ/2, cos ψ/2)`, exactly.
            assert_eq!(
                q,
                Quat {
                    x: 0.0,
                    y: 0.0,
                    z: (0.5 * yaw_rad).sin(),
                    w: (0.5 * yaw_rad).cos(),
                },
                "{yaw_rad}"
            );
            assert!(
                q.x.is_sign_positive() && q.y.is_sign_positive(),
                "{yaw_rad}"
            );
        }
        let json = serde_json::to_string(&Quat::yaw(0.0)).unwrap();
        assert_eq!(json, r#"{"x":0.0,"y":0.0,"z":0.0,"w":1.0}"#);
    }
}
