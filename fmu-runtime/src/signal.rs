//! Harness signals: the quantities the harness exchanges with a vehicle model, each in one SI
//! unit (rpm for engine speed, as is conventional), independent of how a given FMU names or
//! scales them.

use std::fmt;

/// Whether the harness writes, reads or initialises a signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Set before every `doStep`.
    Input,
    /// Read after every `doStep`.
    Output,
    /// Set once, before initialisation.
    Parameter,
}

/// A harness signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Signal {
    /// Demanded longitudinal acceleration, m/s².
    AccelDemand,
    /// Road grade angle, rad (positive uphill).
    RoadGrade,
    /// Accelerator pedal position, 0..1.
    AcceleratorPedal,
    /// Brake pedal position, 0..1.
    BrakePedal,
    /// Vehicle speed, m/s.
    VehicleSpeed,
    /// Achieved longitudinal acceleration, m/s².
    VehicleAccel,
    /// Distance travelled, m.
    Distance,
    /// Fuel mass flow, g/s.
    FuelRate,
    /// Cumulative fuel mass, g.
    FuelMass,
    /// Engine speed, rpm.
    EngineSpeed,
    /// Engine torque, N·m.
    EngineTorque,
    /// Engaged gear (integer).
    Gear,
    /// Friction brake force at the wheels, N.
    BrakeForce,
    /// Initial vehicle speed parameter, m/s.
    InitialSpeed,
}

impl Signal {
    /// Every signal, in the order used for trace columns.
    pub const ALL: [Signal; 14] = [
        Signal::AccelDemand,
        Signal::RoadGrade,
        Signal::AcceleratorPedal,
        Signal::BrakePedal,
        Signal::VehicleSpeed,
        Signal::VehicleAccel,
        Signal::Distance,
        Signal::FuelRate,
        Signal::FuelMass,
        Signal::EngineSpeed,
        Signal::EngineTorque,
        Signal::Gear,
        Signal::BrakeForce,
        Signal::InitialSpeed,
    ];

    /// The name used in mapping files.
    pub fn name(self) -> &'static str {
        match self {
            Signal::AccelDemand => "accel_demand",
            Signal::RoadGrade => "road_grade",
            Signal::AcceleratorPedal => "accelerator_pedal",
            Signal::BrakePedal => "brake_pedal",
            Signal::VehicleSpeed => "vehicle_speed",
            Signal::VehicleAccel => "vehicle_accel",
            Signal::Distance => "distance",
            Signal::FuelRate => "fuel_rate",
            Signal::FuelMass => "fuel_mass",
            Signal::EngineSpeed => "engine_speed",
            Signal::EngineTorque => "engine_torque",
            Signal::Gear => "gear",
            Signal::BrakeForce => "brake_force",
            Signal::InitialSpeed => "initial_speed",
        }
    }

    /// The harness unit, as written in mapping files and model descriptions.
    pub fn si_unit(self) -> &'static str {
        match self {
            Signal::AccelDemand | Signal::VehicleAccel => "m/s2",
            Signal::RoadGrade => "rad",
            Signal::AcceleratorPedal | Signal::BrakePedal | Signal::Gear => "1",
            Signal::VehicleSpeed | Signal::InitialSpeed => "m/s",
            Signal::Distance => "m",
            Signal::FuelRate => "g/s",
            Signal::FuelMass => "g",
            Signal::EngineSpeed => "rpm",
            Signal::EngineTorque => "N.m",
            Signal::BrakeForce => "N",
        }
    }

    /// The trace-CSV column name: signal name with its unit as suffix.
    pub fn column(self) -> &'static str {
        match self {
            Signal::AccelDemand => "accel_demand_mps2",
            Signal::RoadGrade => "road_grade_rad",
            Signal::AcceleratorPedal => "accelerator_pedal_1",
            Signal::BrakePedal => "brake_pedal_1",
            Signal::VehicleSpeed => "vehicle_speed_mps",
            Signal::VehicleAccel => "vehicle_accel_mps2",
            Signal::Distance => "distance_m",
            Signal::FuelRate => "fuel_rate_gps",
            Signal::FuelMass => "fuel_mass_g",
            Signal::EngineSpeed => "engine_speed_rpm",
            Signal::EngineTorque => "engine_torque_nm",
            Signal::Gear => "gear",
            Signal::BrakeForce => "brake_force_n",
            Signal::InitialSpeed => "initial_speed_mps",
        }
    }

    pub fn direction(self) -> Direction {
        match self {
            Signal::AccelDemand
            | Signal::RoadGrade
            | Signal::AcceleratorPedal
            | Signal::BrakePedal => Direction::Input,
            Signal::InitialSpeed => Direction::Parameter,
            _ => Direction::Output,
        }
    }

    /// The signal called `name` in a mapping file.
    pub fn from_name(name: &str) -> Option<Signal> {
        Signal::ALL.into_iter().find(|s| s.name() == name)
    }
}

impl fmt::Display for Signal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
