//! Loading a vehicle folder (`vehicle.toml` + CSV tables) into the model's components.

use crate::csv_table::CsvTable;
use crate::driveline::Driveline;
use crate::engine::Engine;
use crate::error::VehicleDataError;
use crate::shift_schedule::ShiftSchedule;
use crate::spec::VehicleSpec;
use crate::table::{Curve, Map2};
use crate::torque_converter::TorqueConverter;
use std::path::{Path, PathBuf};

/// Name of the scalar description file in a vehicle folder.
pub const VEHICLE_FILE: &str = "vehicle.toml";

/// Everything the model needs to know about one vehicle.
#[derive(Debug, Clone)]
pub struct VehicleData {
    /// The folder it was read from.
    pub folder: PathBuf,
    pub spec: VehicleSpec,
    pub engine: Engine,
    pub torque_converter: TorqueConverter,
    pub driveline: Driveline,
}

fn positive(place: &str, v: f64) -> Result<(), VehicleDataError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(VehicleDataError::invalid(
            place,
            format!("{v}"),
            "finite and > 0",
        ))
    }
}

fn fraction(place: &str, v: f64) -> Result<(), VehicleDataError> {
    if v.is_finite() && v > 0.0 && v <= 1.0 {
        Ok(())
    } else {
        Err(VehicleDataError::invalid(
            place,
            format!("{v}"),
            "in (0, 1]",
        ))
    }
}

fn non_negative(place: &str, v: f64) -> Result<(), VehicleDataError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(VehicleDataError::invalid(
            place,
            format!("{v}"),
            "finite and >= 0",
        ))
    }
}

fn curve(path: &Path, x: &[f64], y: &[f64]) -> Result<Curve, VehicleDataError> {
    Curve::new(x.to_vec(), y.to_vec()).map_err(|e| VehicleDataError::Csv {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

impl VehicleData {
    /// Reads and checks the vehicle folder `folder`.
    pub fn load(folder: &Path) -> Result<Self, VehicleDataError> {
        Self::from_spec(folder, read_spec(folder)?)
    }

    /// Builds the components from an already parsed spec, reading the tables it names.
    pub fn from_spec(folder: &Path, spec: VehicleSpec) -> Result<Self, VehicleDataError> {
        check_spec(&spec)?;
        let engine = load_engine(folder, &spec)?;
        let torque_converter = load_torque_converter(&folder.join(&spec.tables.torque_converter))?;
        let schedule = load_shift_schedule(
            &folder.join(&spec.tables.shift_schedule),
            spec.driveline.gear_ratios.len(),
        )?;
        let d = &spec.driveline;
        let driveline = Driveline {
            gear_ratios: d.gear_ratios.clone(),
            gear_efficiencies: d.gear_efficiencies.clone(),
            final_drive_efficiency: d.final_drive_efficiency,
            pump_drag_torque_n_m: d.pump_drag_torque_n_m,
            input_inertia_kg_m2: d.transmission_input_inertia_kg_m2,
            lockup_min_gear: d.lockup_min_gear,
            lockup_on_rpm: d.lockup_on_rpm,
            lockup_off_rpm: d.lockup_off_rpm,
            standstill_drag_fraction: d.standstill_drag_fraction,
            min_shift_interval_s: d.min_shift_interval_s,
            min_shift_interval_same_s: d.min_shift_interval_same_s,
            shift_load_filter_s: d.shift_load_filter_s,
            schedule,
        };
        Ok(Self {
            folder: folder.to_path_buf(),
            spec,
            engine,
            torque_converter,
            driveline,
        })
    }
}

/// Reads and parses `vehicle.toml` of `folder` (no checks, no tables).
pub fn read_spec(folder: &Path) -> Result<VehicleSpec, VehicleDataError> {
    let spec_path = folder.join(VEHICLE_FILE);
    let text = std::fs::read_to_string(&spec_path).map_err(|source| VehicleDataError::Io {
        path: spec_path.clone(),
        source,
    })?;
    toml::from_str(&text).map_err(|e| VehicleDataError::Toml {
        path: spec_path,
        message: e.to_string(),
    })
}

/// A C identifier (`[A-Za-z_][A-Za-z0-9_]*`), as FMI requires of a `modelIdentifier`.
fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn check_spec(spec: &VehicleSpec) -> Result<(), VehicleDataError> {
    let p = |k: &str| format!("{VEHICLE_FILE} {k}");
    if !is_c_identifier(spec.model_identifier()) {
        return Err(VehicleDataError::invalid(
            p("model_identifier"),
            format!("{:?}", spec.model_identifier()),
            "a C identifier: a letter or '_', then letters, digits or '_'",
        ));
    }
    let b = &spec.body;
    positive(&p("body.mass_kg"), b.mass_kg)?;
    non_negative(&p("body.roadload_a_n"), b.roadload_a_n)?;
    non_negative(&p("body.roadload_b_n_s_per_m"), b.roadload_b_n_s_per_m)?;
    non_negative(&p("body.roadload_c_n_s2_per_m2"), b.roadload_c_n_s2_per_m2)?;
    positive(&p("body.wheel_radius_m"), b.wheel_radius_m)?;
    non_negative(&p("body.wheel_inertia_kg_m2"), b.wheel_inertia_kg_m2)?;
    positive(&p("body.gravity_m_per_s2"), b.gravity_m_per_s2)?;
    let d = &spec.driveline;
    positive(&p("driveline.final_drive"), d.final_drive)?;
    fraction(
        &p("driveline.final_drive_efficiency"),
        d.final_drive_efficiency,
    )?;
    if d.gear_ratios.len() < 2 || d.gear_ratios.len() != d.gear_efficiencies.len() {
        return Err(VehicleDataError::invalid(
            p("driveline.gear_ratios"),
            format!(
                "{} ratios, {} efficiencies",
                d.gear_ratios.len(),
                d.gear_efficiencies.len()
            ),
            "at least 2 gears, one efficiency per gear",
        ));
    }
    for (k, (&r, &e)) in d.gear_ratios.iter().zip(&d.gear_efficiencies).enumerate() {
        positive(&p(&format!("driveline.gear_ratios[{k}]")), r)?;
        fraction(&p(&format!("driveline.gear_efficiencies[{k}]")), e)?;
        if k > 0 && r >= d.gear_ratios[k - 1] {
            return Err(VehicleDataError::invalid(
                p(&format!("driveline.gear_ratios[{k}]")),
                format!("{r} after {}", d.gear_ratios[k - 1]),
                "strictly decreasing ratios",
            ));
        }
    }
    non_negative(&p("driveline.pump_drag_torque_n_m"), d.pump_drag_torque_n_m)?;
    non_negative(
        &p("driveline.transmission_input_inertia_kg_m2"),
        d.transmission_input_inertia_kg_m2,
    )?;
    if d.lockup_min_gear < 1 || d.lockup_min_gear as usize > d.gear_ratios.len() {
        return Err(VehicleDataError::invalid(
            p("driveline.lockup_min_gear"),
            d.lockup_min_gear.to_string(),
            "1..=number of gears",
        ));
    }
    positive(&p("driveline.lockup_off_rpm"), d.lockup_off_rpm)?;
    if d.lockup_on_rpm < d.lockup_off_rpm {
        return Err(VehicleDataError::invalid(
            p("driveline.lockup_on_rpm"),
            format!("{} < lockup_off_rpm {}", d.lockup_on_rpm, d.lockup_off_rpm),
            ">= lockup_off_rpm",
        ));
    }
    fraction(
        &p("driveline.standstill_drag_fraction"),
        d.standstill_drag_fraction,
    )?;
    non_negative(&p("driveline.min_shift_interval_s"), d.min_shift_interval_s)?;
    non_negative(
        &p("driveline.min_shift_interval_same_s"),
        d.min_shift_interval_same_s,
    )?;
    non_negative(&p("driveline.shift_load_filter_s"), d.shift_load_filter_s)?;
    let e = &spec.engine;
    positive(&p("engine.displacement_l"), e.displacement_l)?;
    non_negative(&p("engine.inertia_kg_m2"), e.inertia_kg_m2)?;
    positive(&p("engine.idle_speed_rpm"), e.idle_speed_rpm)?;
    if e.max_speed_rpm <= e.idle_speed_rpm {
        return Err(VehicleDataError::invalid(
            p("engine.max_speed_rpm"),
            e.max_speed_rpm.to_string(),
            "> idle_speed_rpm",
        ));
    }
    non_negative(&p("engine.accessory_power_w"), e.accessory_power_w)?;
    positive(&p("engine.fuel_lhv_j_per_g"), e.fuel_lhv_j_per_g)?;
    positive(&p("engine.fuel_density_kg_per_l"), e.fuel_density_kg_per_l)?;
    non_negative(
        &p("engine.fuel_cut_resume_speed_m_per_s"),
        e.fuel_cut_resume_speed_m_per_s,
    )?;
    non_negative(
        &p("engine.fuel_cut_min_engine_rpm"),
        e.fuel_cut_min_engine_rpm,
    )?;
    if !(e.fuel_cut_enter_torque_n_m.is_finite()
        && e.fuel_cut_exit_torque_n_m.is_finite()
        && e.fuel_cut_exit_torque_n_m >= e.fuel_cut_enter_torque_n_m)
    {
        return Err(VehicleDataError::invalid(
            p("engine.fuel_cut_exit_torque_n_m"),
            format!(
                "exit {} N.m, enter {} N.m",
                e.fuel_cut_exit_torque_n_m, e.fuel_cut_enter_torque_n_m
            ),
            "finite, exit >= enter",
        ));
    }
    non_negative(&p("engine.fuel_cut_delay_s"), e.fuel_cut_delay_s)?;
    positive(
        &p("brakes.max_brake_force_n"),
        spec.brakes.max_brake_force_n,
    )?;
    Ok(())
}

fn load_engine(folder: &Path, spec: &VehicleSpec) -> Result<Engine, VehicleDataError> {
    let fl_path = folder.join(&spec.tables.full_load);
    let fl = CsvTable::read(&fl_path)?;
    let full_load = curve(
        &fl_path,
        fl.column("speed_rpm", &fl_path)?,
        fl.column("full_load_torque_n_m", &fl_path)?,
    )?;
    let mo_path = folder.join(&spec.tables.motoring);
    let mo = CsvTable::read(&mo_path)?;
    let motoring_y = mo.column("motoring_torque_n_m", &mo_path)?;
    if let Some(k) = motoring_y.iter().position(|&t| t > 0.0) {
        return Err(VehicleDataError::invalid(
            format!("{} data row {}", mo_path.display(), k + 1),
            format!("motoring torque {} N.m", motoring_y[k]),
            "<= 0 (the engine absorbs torque when motored)",
        ));
    }
    let motoring = curve(&mo_path, mo.column("speed_rpm", &mo_path)?, motoring_y)?;
    let fuel_map = load_fuel_map(&folder.join(&spec.tables.fuel_map))?;
    let e = &spec.engine;
    Ok(Engine {
        full_load,
        motoring,
        fuel_map,
        idle_speed_rpm: e.idle_speed_rpm,
        max_speed_rpm: e.max_speed_rpm,
        inertia_kg_m2: e.inertia_kg_m2,
        accessory_power_w: e.accessory_power_w,
        fuel_lhv_j_per_g: e.fuel_lhv_j_per_g,
        fuel_density_kg_per_l: e.fuel_density_kg_per_l,
        fuel_cut_resume_speed_m_per_s: e.fuel_cut_resume_speed_m_per_s,
        fuel_cut_min_engine_rpm: e.fuel_cut_min_engine_rpm,
        fuel_cut_enter_torque_n_m: e.fuel_cut_enter_torque_n_m,
        fuel_cut_exit_torque_n_m: e.fuel_cut_exit_torque_n_m,
        fuel_cut_delay_s: e.fuel_cut_delay_s,
    })
}

/// Reads a fuel map in long form (`speed_rpm,torque_n_m,fuel_g_per_s`), one row per grid node,
/// sorted by speed then torque, on a complete rectangular grid.
pub fn load_fuel_map(path: &Path) -> Result<Map2, VehicleDataError> {
    let t = CsvTable::read(path)?;
    let n = t.column("speed_rpm", path)?;
    let tq = t.column("torque_n_m", path)?;
    let f = t.column("fuel_g_per_s", path)?;
    let mut speeds: Vec<f64> = Vec::new();
    for &s in n {
        if speeds.last() != Some(&s) {
            speeds.push(s);
        }
    }
    let nt = if speeds.is_empty() {
        0
    } else {
        n.len() / speeds.len()
    };
    let torques: Vec<f64> = tq.iter().take(nt).copied().collect();
    let bad_grid = |message: String| VehicleDataError::Csv {
        path: path.to_path_buf(),
        message,
    };
    if speeds.len() * nt != n.len() {
        return Err(bad_grid(format!(
            "{} rows do not form a full grid of {} speeds",
            n.len(),
            speeds.len()
        )));
    }
    for (row, (&s, &q)) in n.iter().zip(tq).enumerate() {
        if s != speeds[row / nt] || q != torques[row % nt] {
            return Err(bad_grid(format!(
                "data row {}: ({s} rpm, {q} N.m) breaks the grid order (sorted by speed, then torque, same torques for every speed)",
                row + 1
            )));
        }
    }
    if let Some(k) = f.iter().position(|&v| v < 0.0) {
        return Err(VehicleDataError::invalid(
            format!("{} data row {}", path.display(), k + 1),
            format!("fuel rate {} g/s", f[k]),
            ">= 0",
        ));
    }
    Map2::new(speeds, torques, f.to_vec()).map_err(|e| bad_grid(e.to_string()))
}

fn load_torque_converter(path: &Path) -> Result<TorqueConverter, VehicleDataError> {
    let t = CsvTable::read(path)?;
    let nu = t.column("speed_ratio", path)?;
    if nu.first() != Some(&0.0) || nu.last() != Some(&1.0) {
        return Err(VehicleDataError::invalid(
            path.display().to_string(),
            "speed_ratio range".to_string(),
            "from 0 to 1",
        ));
    }
    let tr = t.column("torque_ratio", path)?;
    let c = t.column("pump_torque_coeff_n_m_per_krpm2", path)?;
    if let Some(k) = tr.iter().position(|&v| v < 1.0 - 1e-12) {
        return Err(VehicleDataError::invalid(
            format!("{} data row {}", path.display(), k + 1),
            format!("torque ratio {}", tr[k]),
            ">= 1",
        ));
    }
    if let Some(k) = c.iter().position(|&v| v < 0.0) {
        return Err(VehicleDataError::invalid(
            format!("{} data row {}", path.display(), k + 1),
            format!("pump torque coefficient {}", c[k]),
            ">= 0",
        ));
    }
    TorqueConverter::new(nu.to_vec(), tr.to_vec(), c.to_vec()).map_err(|e| VehicleDataError::Csv {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

fn load_shift_schedule(path: &Path, gears: usize) -> Result<ShiftSchedule, VehicleDataError> {
    let t = CsvTable::read(path)?;
    let load = t.column("load", path)?;
    let kmh = 1.0 / 3.6;
    let mut up = Vec::new();
    let mut down = Vec::new();
    for g in 1..gears {
        let u: Vec<f64> = t
            .column(&format!("up_{}_{}_kmh", g, g + 1), path)?
            .iter()
            .map(|v| v * kmh)
            .collect();
        up.push(curve(path, load, &u)?);
    }
    for g in 2..=gears {
        let d: Vec<f64> = t
            .column(&format!("down_{}_{}_kmh", g, g - 1), path)?
            .iter()
            .map(|v| v * kmh)
            .collect();
        down.push(curve(path, load, &d)?);
    }
    let schedule = ShiftSchedule { up, down };
    // Hysteresis: at every load, the downshift from g+1 must lie below the upshift from g.
    for g in 1..gears as u32 {
        for &l in load {
            let u = schedule.upshift_speed_m_per_s(g, l);
            let d = schedule.downshift_speed_m_per_s(g + 1, l);
            if d >= u {
                return Err(VehicleDataError::invalid(
                    path.display().to_string(),
                    format!(
                        "at load {l}: down_{}_{} = {:.1} km/h >= up_{}_{} = {:.1} km/h",
                        g + 1,
                        g,
                        d * 3.6,
                        g,
                        g + 1,
                        u * 3.6
                    ),
                    "downshift speed below the upshift speed of the next lower gear",
                ));
            }
        }
    }
    Ok(schedule)
}
