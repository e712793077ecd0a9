//! The engine: full-load and motoring torque curves, the steady-state fuel map, idle and fuel cut-off.

use crate::table::{Curve, Map2};

/// Conversion factor from rpm to rad/s.
pub const RPM_TO_RAD_PER_S: f64 = std::f64::consts::PI / 30.0;

/// A spark-ignition engine described by its tables (all torques are brake torques at the crank).
#[derive(Debug, Clone)]
pub struct Engine {
    /// Full-load (wide-open-throttle) torque [N·m] over engine speed [rpm].
    pub full_load: Curve,
    /// Closed-throttle, fuel-cut (motoring) torque [N·m], negative, over engine speed [rpm].
    pub motoring: Curve,
    /// Fuel rate [g/s] over engine speed [rpm] (rows) × brake torque [N·m] (columns).
    pub fuel_map: Map2,
    /// Idle speed held by the idle-speed governor [rpm].
    pub idle_speed_rpm: f64,
    /// Rev limit [rpm].
    pub max_speed_rpm: f64,
    /// Rotating inertia of engine, flywheel and converter pump [kg·m²].
    pub inertia_kg_m2: f64,
    /// Accessory load [W] (alternator etc.), taken from the crank.
    pub accessory_power_w: f64,
    /// Lower heating value of the fuel [J/g].
    pub fuel_lhv_j_per_g: f64,
    /// Fuel density [kg/L].
    pub fuel_density_kg_per_l: f64,
    /// Vehicle speed below which fuelling resumes after a deceleration fuel cut-off [m/s].
    pub fuel_cut_resume_speed_m_per_s: f64,
    /// Engine speed below which fuelling resumes [rpm].
    pub fuel_cut_min_engine_rpm: f64,
    /// Requested crank torque at or below which fuel is cut (overrun) [N·m].
    pub fuel_cut_enter_torque_n_m: f64,
    /// Requested crank torque above which fuelling resumes [N·m] (≥ the enter threshold).
    pub fuel_cut_exit_torque_n_m: f64,
    /// Time an overrun must last before fuel is cut [s].
    pub fuel_cut_delay_s: f64,
}

impl Engine {
    /// Full-load brake torque [N·m] at `speed_rpm`.
    #[inline]
    pub fn full_load_torque_n_m(&self, speed_rpm: f64) -> f64 {
        if speed_rpm > self.max_speed_rpm {
            // Rev limiter: no positive torque above the limit.
            return 0.0;
        }
        self.full_load.eval(speed_rpm)
    }

    /// Motoring (closed throttle, no fuel) brake torque [N·m] at `speed_rpm`; negative.
    #[inline]
    pub fn motoring_torque_n_m(&self, speed_rpm: f64) -> f64 {
        self.motoring.eval(speed_rpm)
    }

    /// Steady-state fuel rate [g/s] at `speed_rpm` and brake torque `torque_n_m` (fuelled engine;
    /// torques below the map's lowest column are clamped to it: a fuelled engine uses at least its
    /// no-load fuel).
    #[inline]
    pub fn fuel_rate_g_per_s(&self, speed_rpm: f64, torque_n_m: f64) -> f64 {
        self.fuel_map.eval(speed_rpm, torque_n_m).max(0.0)
    }

    /// Accessory torque [N·m] at `speed_rpm` (constant power, bounded at very low speed).
    #[inline]
    pub fn accessory_torque_n_m(&self, speed_rpm: f64) -> f64 {
        let omega =
            (speed_rpm * RPM_TO_RAD_PER_S).max(self.idle_speed_rpm * 0.5 * RPM_TO_RAD_PER_S);
        self.accessory_power_w / omega
    }
}
