//! `vehicle.toml`: the scalar description of a vehicle (units in every key's name).

use serde::Deserialize;

/// The whole `vehicle.toml`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    pub name: String,
    pub description: String,
    /// FMI `modelIdentifier` and `modelName` of the FMU packaged from this folder (a C
    /// identifier; also the name of the shared library in `binaries/`). Optional: defaults to
    /// [`crate::MODEL_IDENTIFIER`] (`vdpt`, the bundled sedan), so that a second vehicle packaged
    /// from the same binary can be told apart by tools that key on it.
    #[serde(default)]
    pub model_identifier: Option<String>,
    pub interface: InterfaceSpec,
    pub body: BodySpec,
    pub driveline: DrivelineSpec,
    pub engine: EngineSpec,
    pub brakes: BrakeSpec,
    pub tables: TableFiles,
    /// Used only by the `build_engine_map` example, which writes the fuel and motoring tables.
    pub engine_map_construction: Option<EngineMapConstruction>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterfaceSpec {
    /// Default of the `pedal_mode` parameter.
    pub pedal_mode: bool,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    pub mass_kg: f64,
    pub roadload_a_n: f64,
    pub roadload_b_n_s_per_m: f64,
    pub roadload_c_n_s2_per_m2: f64,
    pub wheel_radius_m: f64,
    pub wheel_inertia_kg_m2: f64,
    pub gravity_m_per_s2: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DrivelineSpec {
    pub final_drive: f64,
    pub final_drive_efficiency: f64,
    pub gear_ratios: Vec<f64>,
    pub gear_efficiencies: Vec<f64>,
    pub pump_drag_torque_n_m: f64,
    pub transmission_input_inertia_kg_m2: f64,
    pub lockup_min_gear: u32,
    pub lockup_on_rpm: f64,
    pub lockup_off_rpm: f64,
    pub standstill_drag_fraction: f64,
    pub min_shift_interval_s: f64,
    pub min_shift_interval_same_s: f64,
    pub shift_load_filter_s: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineSpec {
    pub displacement_l: f64,
    pub inertia_kg_m2: f64,
    pub idle_speed_rpm: f64,
    pub max_speed_rpm: f64,
    pub accessory_power_w: f64,
    pub fuel_lhv_j_per_g: f64,
    pub fuel_density_kg_per_l: f64,
    pub fuel_cut_resume_speed_m_per_s: f64,
    pub fuel_cut_min_engine_rpm: f64,
    pub fuel_cut_enter_torque_n_m: f64,
    pub fuel_cut_exit_torque_n_m: f64,
    pub fuel_cut_delay_s: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BrakeSpec {
    pub max_brake_force_n: f64,
}

impl VehicleSpec {
    /// The FMU's model identifier: `model_identifier` or [`crate::MODEL_IDENTIFIER`].
    pub fn model_identifier(&self) -> &str {
        self.model_identifier
            .as_deref()
            .unwrap_or(crate::MODEL_IDENTIFIER)
    }
}

/// Names of the table files, relative to the vehicle folder.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableFiles {
    pub full_load: String,
    pub fuel_map: String,
    pub motoring: String,
    pub shift_schedule: String,
    pub torque_converter: String,
}

/// Engine label of the generated table headers when `engine_label` is not given.
pub const DEFAULT_ENGINE_LABEL: &str = "2.5 L A25A-FKS-class engine";

/// Parameters of the Willans-line construction of the fuel map (see `engine_map_construction`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineMapConstruction {
    /// Engine named in the generated tables' headers, e.g. "3.5 L 2GR-FKS-class engine".
    /// Optional: defaults to [`DEFAULT_ENGINE_LABEL`], the bundled sedan's engine, whose committed
    /// tables were generated before this key existed (so they regenerate byte-identically).
    #[serde(default)]
    pub engine_label: Option<String>,
    pub eta_indicated: f64,
    pub fmep_scale: f64,
    pub fmep_c0_kpa: f64,
    pub fmep_c1_kpa_per_krpm: f64,
    pub fmep_c2_kpa_per_krpm2: f64,
    pub pmep_closed_kpa: f64,
    pub enrichment_start_rpm: f64,
    pub enrichment_max: f64,
    pub enrichment_load_fraction: f64,
    pub knock_penalty_max: f64,
    pub knock_load_start: f64,
    pub knock_end_rpm: f64,
    pub knock_full_rpm: f64,
    pub speed_grid_rpm: Vec<f64>,
    pub torque_grid_n_m: Vec<f64>,
}
