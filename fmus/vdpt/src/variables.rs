//! THE variable table of the FMU: the single source for `modelDescription.xml` and for the
//! value-reference dispatch of the `fmi2` layer, so that the two cannot drift apart.

use crate::parameters::Parameters;

/// FMI base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
}

/// FMI causality of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// `input`, variability `continuous` (Real).
    Input,
    /// `output` (`continuous` for Real, `discrete` otherwise), initial `calculated`.
    Output,
    /// `parameter`, variability `fixed`, initial `exact`.
    Parameter,
}

/// Identity of a variable inside the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarId {
    AccelDemand,
    RoadGrade,
    AcceleratorPedal,
    BrakePedal,
    VehicleSpeed,
    VehicleAccel,
    Distance,
    FuelRate,
    FuelMass,
    EngineSpeed,
    EngineTorque,
    Gear,
    BrakeForce,
    Mass,
    RoadloadA,
    RoadloadB,
    RoadloadC,
    WheelRadius,
    FinalDrive,
    InitialSpeed,
    PedalMode,
}

/// One scalar variable of the FMU.
#[derive(Debug, Clone, Copy)]
pub struct Variable {
    pub id: VarId,
    pub name: &'static str,
    pub value_reference: u32,
    pub ty: VarType,
    pub causality: Causality,
    /// Unit name (declared in [`UNITS`]); `None` for Integer/Boolean.
    pub unit: Option<&'static str>,
    /// Allowed range, written as `min`/`max` attributes (Real only).
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub description: &'static str,
}

const fn var(
    id: VarId,
    name: &'static str,
    value_reference: u32,
    ty: VarType,
    causality: Causality,
    unit: Option<&'static str>,
    description: &'static str,
) -> Variable {
    Variable {
        id,
        name,
        value_reference,
        ty,
        causality,
        unit,
        min: None,
        max: None,
        description,
    }
}

const fn ranged(mut v: Variable, min: f64, max: f64) -> Variable {
    v.min = Some(min);
    v.max = Some(max);
    v
}

use Causality::{Input, Output, Parameter};
use VarType::{Boolean, Integer, Real};

/// Every variable, in `modelDescription.xml` order (index = position + 1).
/// Value references are unique across all types.
#[rustfmt::skip]
pub const VARIABLES: &[Variable] = &[
    var(VarId::AccelDemand, "accel_demand", 1, Real, Input, Some("m/s2"),
        "Demanded longitudinal acceleration (used when pedal_mode = false)"),
    var(VarId::RoadGrade, "road_grade", 2, Real, Input, Some("rad"),
        "Road grade angle, positive uphill"),
    ranged(var(VarId::AcceleratorPedal, "accelerator_pedal", 3, Real, Input, Some("1"),
        "Accelerator pedal position 0..1 (used when pedal_mode = true)"), 0.0, 1.0),
    ranged(var(VarId::BrakePedal, "brake_pedal", 4, Real, Input, Some("1"),
        "Brake pedal position 0..1 (used when pedal_mode = true)"), 0.0, 1.0),
    var(VarId::VehicleSpeed, "vehicle_speed", 10, Real, Output, Some("m/s"), "Vehicle speed"),
    var(VarId::VehicleAccel, "vehicle_accel", 11, Real, Output, Some("m/s2"),
        "Achieved longitudinal acceleration"),
    var(VarId::Distance, "distance", 12, Real, Output, Some("m"), "Distance travelled"),
    var(VarId::FuelRate, "fuel_rate", 13, Real, Output, Some("g/s"), "Fuel mass flow rate"),
    var(VarId::FuelMass, "fuel_mass", 14, Real, Output, Some("g"), "Fuel used since the start"),
    var(VarId::EngineSpeed, "engine_speed", 15, Real, Output, Some("rpm"), "Engine speed"),
    var(VarId::EngineTorque, "engine_torque", 16, Real, Output, Some("N.m"),
        "Engine brake torque at the crank"),
    var(VarId::Gear, "gear", 17, Integer, Output, None, "Selected gear (1..8)"),
    var(VarId::BrakeForce, "brake_force", 18, Real, Output, Some("N"),
        "Friction brake force at the wheels"),
    var(VarId::Mass, "mass", 20, Real, Parameter, Some("kg"), "Vehicle test mass"),
    var(VarId::RoadloadA, "roadload_A", 21, Real, Parameter, Some("N"),
        "Coast-down road load A (F = A + B v + C v^2)"),
    var(VarId::RoadloadB, "roadload_B", 22, Real, Parameter, Some("N.s/m"), "Coast-down road load B"),
    var(VarId::RoadloadC, "roadload_C", 23, Real, Parameter, Some("N.s2/m2"), "Coast-down road load C"),
    var(VarId::WheelRadius, "wheel_radius", 24, Real, Parameter, Some("m"), "Wheel rolling radius"),
    var(VarId::FinalDrive, "final_drive", 25, Real, Parameter, Some("1"), "Final drive ratio"),
    var(VarId::InitialSpeed, "initial_speed", 26, Real, Parameter, Some("m/s"),
        "Vehicle speed at the start time"),
    var(VarId::PedalMode, "pedal_mode", 27, Boolean, Parameter, None,
        "Inputs are accelerator/brake pedals instead of accel_demand"),
];

/// A unit definition: name, SI base-unit exponents (kg, m, s, rad) and factor to SI.
#[derive(Debug, Clone, Copy)]
pub struct UnitDef {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub rad: i32,
    pub factor: f64,
}

const fn unit(name: &'static str, kg: i32, m: i32, s: i32, rad: i32, factor: f64) -> UnitDef {
    UnitDef {
        name,
        kg,
        m,
        s,
        rad,
        factor,
    }
}

/// Every unit used by [`VARIABLES`].
pub const UNITS: &[UnitDef] = &[
    unit("1", 0, 0, 0, 0, 1.0),
    unit("N", 1, 1, -2, 0, 1.0),
    unit("N.m", 1, 2, -2, 0, 1.0),
    unit("N.s/m", 1, 0, -1, 0, 1.0),
    unit("N.s2/m2", 1, -1, 0, 0, 1.0),
    unit("g", 1, 0, 0, 0, 1e-3),
    unit("g/s", 1, 0, -1, 0, 1e-3),
    unit("kg", 1, 0, 0, 0, 1.0),
    unit("m", 0, 1, 0, 0, 1.0),
    unit("m/s", 0, 1, -1, 0, 1.0),
    unit("m/s2", 0, 1, -2, 0, 1.0),
    unit("rad", 0, 0, 0, 1, 1.0),
    unit("rpm", 0, 0, -1, 1, std::f64::consts::PI / 30.0),
];

/// The variable with value reference `vr` and type `ty`.
pub fn by_reference(vr: u32, ty: VarType) -> Option<&'static Variable> {
    VARIABLES
        .iter()
        .find(|v| v.value_reference == vr && v.ty == ty)
}

/// The variable called `name`.
pub fn by_name(name: &str) -> Option<&'static Variable> {
    VARIABLES.iter().find(|v| v.name == name)
}

/// A variable's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// Start value of a parameter or input (outputs have none).
pub fn start_value(id: VarId, p: &Parameters) -> Option<Value> {
    use VarId::*;
    Some(match id {
        AccelDemand | RoadGrade | AcceleratorPedal | BrakePedal => Value::Real(0.0),
        Mass => Value::Real(p.mass_kg),
        RoadloadA => Value::Real(p.roadload_a_n),
        RoadloadB => Value::Real(p.roadload_b_n_s_per_m),
        RoadloadC => Value::Real(p.roadload_c_n_s2_per_m2),
        WheelRadius => Value::Real(p.wheel_radius_m),
        FinalDrive => Value::Real(p.final_drive),
        InitialSpeed => Value::Real(p.initial_speed_m_per_s),
        PedalMode => Value::Boolean(p.pedal_mode),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn references_and_names_are_unique_and_units_declared() {
        for (k, a) in VARIABLES.iter().enumerate() {
            for b in &VARIABLES[k + 1..] {
                assert_ne!(
                    a.value_reference, b.value_reference,
                    "{} / {}",
                    a.name, b.name
                );
                assert_ne!(a.name, b.name);
            }
            if let Some(u) = a.unit {
                assert!(
                    UNITS.iter().any(|d| d.name == u),
                    "unit {u} of {} undeclared",
                    a.name
                );
            }
            assert_eq!(a.unit.is_some(), a.ty == VarType::Real, "{}", a.name);
        }
    }
}
