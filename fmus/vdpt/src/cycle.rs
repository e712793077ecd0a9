//! Drive-cycle driving of the pure model: a speed trace, the speed-following driver the harness's
//! `multicruise cycle` uses too, and the fuel-economy and trace-following figures.
//!
//! Driver law (command step `h`, default 10 ms), evaluated at the start of each step at time t:
//!   a_cmd(t) = (v_ref(t + h) − v_ref(t − h)) / (2 h) + k_v · (v_ref(t) − v(t)),  k_v = 1.0 s⁻¹,
//! with v_ref the linearly interpolated trace (held at its end values outside it).

use crate::csv_table::CsvTable;
use crate::error::VehicleDataError;
use crate::model::{Inputs, VehicleModel};
use std::path::Path;

/// One US liquid gallon [L].
pub const US_GALLON_L: f64 = 3.785_411_784;
/// One statute mile [m].
pub const MILE_M: f64 = 1609.344;
/// One mile per hour [m/s].
pub const MPH_M_PER_S: f64 = 0.447_04;
/// EPA speed tolerance [m/s] (±2 mph) …
pub const EPA_SPEED_TOLERANCE_M_PER_S: f64 = 2.0 * MPH_M_PER_S;
/// … around the trace within ±1 s [s].
pub const EPA_TIME_TOLERANCE_S: f64 = 1.0;

/// A speed trace v_ref(t), linearly interpolated between its samples.
#[derive(Debug, Clone)]
pub struct SpeedTrace {
    pub time_s: Vec<f64>,
    pub speed_m_per_s: Vec<f64>,
}

impl SpeedTrace {
    /// Reads a `time_s,speed_mps` CSV (as in data/cycles/).
    pub fn read_csv(path: &Path) -> Result<Self, VehicleDataError> {
        let t = CsvTable::read(path)?;
        Self::new(
            t.column("time_s", path)?.to_vec(),
            t.column("speed_mps", path)?.to_vec(),
        )
        .map_err(|message| VehicleDataError::Csv {
            path: path.to_path_buf(),
            message,
        })
    }

    /// A trace from samples; times strictly increasing, speeds finite and ≥ 0.
    pub fn new(time_s: Vec<f64>, speed_m_per_s: Vec<f64>) -> Result<Self, String> {
        if time_s.len() < 2 || time_s.len() != speed_m_per_s.len() {
            return Err("a trace needs at least 2 samples of time and speed".into());
        }
        if let Some(k) = (1..time_s.len()).find(|&k| time_s[k] <= time_s[k - 1]) {
            return Err(format!("time must increase strictly (sample {})", k + 1));
        }
        if let Some(k) = speed_m_per_s
            .iter()
            .position(|v| !(v.is_finite() && *v >= 0.0))
        {
            return Err(format!("speed at sample {} must be finite and >= 0", k + 1));
        }
        Ok(Self {
            time_s,
            speed_m_per_s,
        })
    }

    pub fn start_s(&self) -> f64 {
        self.time_s[0]
    }

    pub fn end_s(&self) -> f64 {
        *self.time_s.last().unwrap_or(&0.0)
    }

    /// v_ref(t) [m/s], held at the end values outside the trace.
    pub fn speed(&self, t: f64) -> f64 {
        let (ts, vs) = (&self.time_s, &self.speed_m_per_s);
        if t <= ts[0] {
            return vs[0];
        }
        let n = ts.len();
        if t >= ts[n - 1] {
            return vs[n - 1];
        }
        let k = ts.partition_point(|&x| x <= t);
        let w = (t - ts[k - 1]) / (ts[k] - ts[k - 1]);
        vs[k - 1] + w * (vs[k] - vs[k - 1])
    }

    /// Central difference of v_ref over ±h [m/s²].
    pub fn accel(&self, t: f64, h: f64) -> f64 {
        (self.speed(t + h) - self.speed(t - h)) / (2.0 * h)
    }

    /// The EPA tolerance band at t: [min v_ref over t±1 s − 2 mph, max v_ref over t±1 s + 2 mph].
    pub fn tolerance_band(&self, t: f64) -> (f64, f64) {
        let (a, b) = (t - EPA_TIME_TOLERANCE_S, t + EPA_TIME_TOLERANCE_S);
        let mut lo = self.speed(a).min(self.speed(b));
        let mut hi = self.speed(a).max(self.speed(b));
        let k0 = self.time_s.partition_point(|&x| x < a);
        for k in k0..self.time_s.len() {
            if self.time_s[k] > b {
                break;
            }
            lo = lo.min(self.speed_m_per_s[k]);
            hi = hi.max(self.speed_m_per_s[k]);
        }
        (
            lo - EPA_SPEED_TOLERANCE_M_PER_S,
            hi + EPA_SPEED_TOLERANCE_M_PER_S,
        )
    }

    /// Distance of the trace [m] (trapezoidal).
    pub fn distance_m(&self) -> f64 {
        (1..self.time_s.len())
            .map(|k| {
                0.5 * (self.speed_m_per_s[k] + self.speed_m_per_s[k - 1])
                    * (self.time_s[k] - self.time_s[k - 1])
            })
            .sum()
    }
}

/// Settings of the speed-following driver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverParams {
    /// Command step [s] (the harness's FMU communication step).
    pub command_step_s: f64,
    /// Speed-error gain k_v [1/s].
    pub speed_gain_per_s: f64,
}

impl Default for DriverParams {
    fn default() -> Self {
        Self {
            command_step_s: 0.01,
            speed_gain_per_s: 1.0,
        }
    }
}

/// One-second sample of a cycle run (for comparison with 1 Hz dyno data).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleSample {
    pub time_s: f64,
    pub speed_m_per_s: f64,
    /// Mean fuel rate over the preceding second [g/s].
    pub fuel_rate_g_per_s: f64,
    pub fuel_mass_g: f64,
    pub gear: u32,
    pub engine_speed_rpm: f64,
    pub engine_torque_n_m: f64,
}

/// Results of driving a trace.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleResult {
    pub duration_s: f64,
    pub distance_m: f64,
    pub fuel_g: f64,
    pub fuel_l: f64,
    pub l_per_100km: f64,
    pub mpg: f64,
    pub max_speed_error_m_per_s: f64,
    pub rms_speed_error_m_per_s: f64,
    /// Time spent outside the EPA tolerance band [s].
    pub time_outside_tolerance_s: f64,
    pub shifts: u32,
    pub samples: Vec<CycleSample>,
}

/// Drives `model` (already at the trace's initial speed) along `trace` with the driver law.
pub fn drive(model: &mut VehicleModel, trace: &SpeedTrace, driver: &DriverParams) -> CycleResult {
    let h = driver.command_step_s;
    let t0 = trace.start_s();
    let steps = ((trace.end_s() - t0) / h).round() as u64;
    let density = model.data().engine.fuel_density_kg_per_l;
    let (fuel0, dist0) = (model.outputs().fuel_mass_g, model.outputs().distance_m);
    let mut max_err: f64 = 0.0;
    let mut sq_err = 0.0;
    let mut outside = 0.0;
    let mut shifts = 0;
    let mut samples = Vec::new();
    let mut last_gear = model.outputs().gear;
    let per_second = (1.0 / h).round().max(1.0) as u64;
    let mut fuel_at_last_sample = fuel0;
    for k in 0..steps {
        let t = t0 + k as f64 * h;
        let v = model.outputs().vehicle_speed_m_per_s;
        let v_ref = trace.speed(t);
        let err = v_ref - v;
        max_err = max_err.max(err.abs());
        sq_err += err * err;
        let (lo, hi) = trace.tolerance_band(t);
        if v < lo || v > hi {
            outside += h;
        }
        let a_cmd = trace.accel(t, h) + driver.speed_gain_per_s * err;
        let inputs = Inputs {
            accel_demand_m_per_s2: a_cmd,
            ..*model.inputs()
        };
        model.set_inputs(inputs);
        // h is positive and finite by construction of DriverParams users; a failure would be a bug.
        if model.step(h).is_err() {
            break;
        }
        let o = *model.outputs();
        if o.gear != last_gear {
            shifts += 1;
            last_gear = o.gear;
        }
        if (k + 1) % per_second == 0 {
            samples.push(CycleSample {
                time_s: t + h,
                speed_m_per_s: o.vehicle_speed_m_per_s,
                fuel_rate_g_per_s: o.fuel_mass_g - fuel_at_last_sample,
                fuel_mass_g: o.fuel_mass_g - fuel0,
                gear: o.gear,
                engine_speed_rpm: o.engine_speed_rpm,
                engine_torque_n_m: o.engine_torque_n_m,
            });
            fuel_at_last_sample = o.fuel_mass_g;
        }
    }
    let o = model.outputs();
    let fuel_g = o.fuel_mass_g - fuel0;
    let distance_m = o.distance_m - dist0;
    let fuel_l = fuel_g / 1000.0 / density;
    CycleResult {
        duration_s: steps as f64 * h,
        distance_m,
        fuel_g,
        fuel_l,
        l_per_100km: fuel_l / (distance_m / 100_000.0),
        mpg: (distance_m / MILE_M) / (fuel_l / US_GALLON_L),
        max_speed_error_m_per_s: max_err,
        rms_speed_error_m_per_s: (sq_err / steps.max(1) as f64).sqrt(),
        time_outside_tolerance_s: outside,
        shifts,
        samples,
    }
}
