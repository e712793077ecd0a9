//! Quasi-static hydrodynamic torque converter (open): pump torque from the capacity characteristic,
//! turbine torque = torque ratio × pump torque. The lock-up clutch is handled by the driveline.

use crate::table::{CurvePair, TableError};

/// Characteristic over speed ratio ν = n_turbine / n_pump ∈ [0, 1].
#[derive(Debug, Clone)]
pub struct TorqueConverter {
    /// Over ν: the torque ratio (turbine torque / pump torque) and the pump torque coefficient
    /// (pump torque / (n_pump / 1000 rpm)² [N·m], 0 at ν = 1), looked up together.
    characteristic: CurvePair,
}

/// Speed ratio ν = n_turbine / n_pump [1], clamped to [0, 1], for a pump speed `pump_rpm` > 0.
#[inline]
fn speed_ratio(pump_rpm: f64, turbine_rpm: f64) -> f64 {
    (turbine_rpm.max(0.0) / pump_rpm).min(1.0)
}

/// Bisection iterations for the pump-speed solve (resolution (n_max − n_min) / 2^40).
const SOLVE_ITERATIONS: u32 = 40;

impl TorqueConverter {
    /// The converter with torque ratio `torque_ratio` [1] and pump torque coefficient
    /// `pump_coeff_n_m_per_krpm2` [N·m/(1000 rpm)²] at the speed ratios `speed_ratio` [1]
    /// (strictly increasing, all finite).
    pub fn new(
        speed_ratio: Vec<f64>,
        torque_ratio: Vec<f64>,
        pump_coeff_n_m_per_krpm2: Vec<f64>,
    ) -> Result<Self, TableError> {
        Ok(Self {
            characteristic: CurvePair::new(speed_ratio, torque_ratio, pump_coeff_n_m_per_krpm2)?,
        })
    }

    /// Torque ratio (turbine torque / pump torque) [1] at speed ratio `nu` [1].
    #[inline]
    pub fn torque_ratio(&self, nu: f64) -> f64 {
        self.characteristic.eval0(nu)
    }

    /// Pump torque [N·m] absorbed at pump speed `pump_rpm` with the turbine at `turbine_rpm`.
    /// Zero when the turbine overruns the pump (ν ≥ 1): coasting torque through an open converter is
    /// neglected (the lock-up clutch carries closed-throttle decelerations).
    #[inline]
    pub fn pump_torque_n_m(&self, pump_rpm: f64, turbine_rpm: f64) -> f64 {
        if pump_rpm <= 0.0 {
            return 0.0;
        }
        let nu = speed_ratio(pump_rpm, turbine_rpm);
        let k = pump_rpm / 1000.0;
        self.characteristic.eval1(nu) * k * k
    }

    /// Turbine torque [N·m] delivered at pump speed `pump_rpm` and turbine speed `turbine_rpm`.
    #[inline]
    pub fn turbine_torque_n_m(&self, pump_rpm: f64, turbine_rpm: f64) -> f64 {
        if pump_rpm <= 0.0 {
            return 0.0;
        }
        let nu = speed_ratio(pump_rpm, turbine_rpm);
        let (torque_ratio, pump_coeff) = self.characteristic.eval(nu);
        let k = pump_rpm / 1000.0;
        // torque ratio × pump torque, the pump torque as in `pump_torque_n_m`.
        torque_ratio * (pump_coeff * k * k)
    }

    /// The pump speed in [`lo_rpm`, `hi_rpm`] at which `f(pump_rpm)` crosses zero, for `f` increasing in
    /// pump speed; returns the bound when there is no crossing inside.
    pub fn solve_pump_speed(lo_rpm: f64, hi_rpm: f64, f: impl Fn(f64) -> f64) -> f64 {
        if f(lo_rpm) >= 0.0 {
            return lo_rpm;
        }
        if f(hi_rpm) <= 0.0 {
            return hi_rpm;
        }
        let (mut lo, mut hi) = (lo_rpm, hi_rpm);
        for _ in 0..SOLVE_ITERATIONS {
            let mid = 0.5 * (lo + hi);
            if f(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}
