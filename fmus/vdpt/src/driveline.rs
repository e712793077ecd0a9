//! Driveline: automatic transmission gear set, lock-up clutch, final drive and their losses.

use crate::shift_schedule::ShiftSchedule;

/// The 8-speed automatic and final drive (everything between converter turbine and wheels).
#[derive(Debug, Clone)]
pub struct Driveline {
    /// Gear ratios (input/output), first gear first.
    pub gear_ratios: Vec<f64>,
    /// Mesh efficiencies per gear (0..1].
    pub gear_efficiencies: Vec<f64>,
    /// Final drive efficiency (0..1].
    pub final_drive_efficiency: f64,
    /// Oil pump and clutch drag torque at the transmission input [N·m].
    pub pump_drag_torque_n_m: f64,
    /// Turbine and gearset-input inertia [kg·m²].
    pub input_inertia_kg_m2: f64,
    /// Lowest gear in which the lock-up clutch may close.
    pub lockup_min_gear: u32,
    /// Turbine speed above which the lock-up clutch closes [rpm].
    pub lockup_on_rpm: f64,
    /// Turbine speed below which it opens [rpm].
    pub lockup_off_rpm: f64,
    /// Fraction of the converter drag left at standstill with the brakes applied (clutch-slip
    /// idle control), 0..1.
    pub standstill_drag_fraction: f64,
    /// Minimum time between two shifts [s].
    pub min_shift_interval_s: f64,
    /// Minimum time between two shifts in the same direction [s].
    pub min_shift_interval_same_s: f64,
    /// Time constant of the load signal fed to the shift schedule [s].
    pub shift_load_filter_s: f64,
    pub schedule: ShiftSchedule,
}

impl Driveline {
    pub fn gears(&self) -> u32 {
        self.gear_ratios.len() as u32
    }

    /// Ratio of `gear` (1-based).
    #[inline]
    pub fn ratio(&self, gear: u32) -> f64 {
        self.gear_ratios[gear as usize - 1]
    }

    /// Efficiency from turbine to wheels in `gear`.
    #[inline]
    pub fn efficiency(&self, gear: u32) -> f64 {
        self.gear_efficiencies[gear as usize - 1] * self.final_drive_efficiency
    }

    /// Wheel torque [N·m] from turbine torque [N·m] with total ratio `i` and efficiency `eta`
    /// (losses oppose the power flow in both directions).
    #[inline]
    pub fn wheel_torque(turbine_n_m: f64, i: f64, eta: f64) -> f64 {
        if turbine_n_m >= 0.0 {
            turbine_n_m * i * eta
        } else {
            turbine_n_m * i / eta
        }
    }

    /// Turbine torque [N·m] needed for wheel torque `wheel_n_m` (inverse of [`Self::wheel_torque`]).
    #[inline]
    pub fn turbine_torque(wheel_n_m: f64, i: f64, eta: f64) -> f64 {
        if wheel_n_m >= 0.0 {
            wheel_n_m / (i * eta)
        } else {
            wheel_n_m * eta / i
        }
    }

    /// Whether the lock-up clutch is closed, given its previous state, the gear and turbine speed.
    #[inline]
    pub fn lockup(&self, was_locked: bool, gear: u32, turbine_rpm: f64) -> bool {
        if gear < self.lockup_min_gear {
            return false;
        }
        if was_locked {
            turbine_rpm >= self.lockup_off_rpm
        } else {
            turbine_rpm >= self.lockup_on_rpm
        }
    }
}
