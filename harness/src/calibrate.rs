//! `multicruise calibrate`: measures the planner's fuel table F(v, a) on any mapped FMU.
//!
//! The planner treats grade as equivalent acceleration, a_eq = a + g·sin θ, so F(v, a_eq) is
//! measured in steady state: the vehicle is held at speed v (a speed-hold law on the
//! acceleration demand) on a road of grade θ = asin(a_eq / g), and the fuel burnt over a
//! measurement window after a settling time gives the rate. This avoids the transients (shifts,
//! torque-converter slip, fuel cut-off entry) that a brief acceleration burst would average in.
//! At standstill a positive a_eq cannot be held, so the v = 0 row is measured as a launch from
//! rest at a_eq on a level road, averaged over the first `launch_window_s`; for a_eq ≤ 0 it is
//! the fuel of a vehicle held at rest (idle).
//!
//! Points the powertrain cannot hold (the speed sags by more than `saturation_tolerance_mps`)
//! are kept as measured and counted in the file's header: the planner's feasibility limits keep
//! it away from them.

use multicruise_planner::FuelTable;

use crate::fmu::Backend;
use crate::fmu::{
    FmuArchive, FmuError, FmuModel, ModelStart, ResolvedMapping, Signal, VehicleModel,
};
use crate::sim::actuator::Actuator;

/// Why a calibration failed.
#[derive(Debug, thiserror::Error)]
pub enum CalibrateError {
    #[error(transparent)]
    Fmu(#[from] FmuError),
    #[error(
        "{path}: the mapping binds no road_grade input; calibration holds speed on a grade equal to the acceleration, so it needs one"
    )]
    NoGradeInput { path: std::path::PathBuf },
    #[error("{path}: measured fuel table rejected: {source}")]
    Table {
        path: std::path::PathBuf,
        source: multicruise_planner::FuelTableError,
    },
}

/// Standard gravity [m/s²].
const G_MPS2: f64 = 9.806_65;

/// Grid and procedure of a calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationParams {
    /// Speed grid: 0 to `speed_max_mps` in `speed_step_mps` [m/s]. Default 0–45 m/s by 1 m/s.
    pub speed_max_mps: f64,
    pub speed_step_mps: f64,
    /// Equivalent-acceleration grid [m/s²]. Default −4 to +3 m/s² by 0.25 m/s².
    pub accel_min_mps2: f64,
    pub accel_max_mps2: f64,
    pub accel_step_mps2: f64,
    /// Time to settle at each grid point before measuring [s]. Default 4 s.
    pub settle_s: f64,
    /// Measurement window [s]. Default 2 s.
    pub measure_s: f64,
    /// Launch window for the v = 0 row [s]. Default 0.5 s.
    pub launch_window_s: f64,
    /// Gain of the speed hold [1/s]. Default 1 /s.
    pub speed_hold_gain_per_s: f64,
    /// Communication step [s]. Default 0.01 s.
    pub step_s: f64,
    /// A point whose mean speed is off by more than this is counted as saturated [m/s].
    pub saturation_tolerance_mps: f64,
}

impl Default for CalibrationParams {
    fn default() -> Self {
        Self {
            speed_max_mps: 45.0,
            speed_step_mps: 1.0,
            accel_min_mps2: -4.0,
            accel_max_mps2: 3.0,
            accel_step_mps2: 0.25,
            settle_s: 4.0,
            measure_s: 2.0,
            launch_window_s: 0.5,
            speed_hold_gain_per_s: 1.0,
            step_s: 0.01,
            saturation_tolerance_mps: 0.5,
        }
    }
}

/// A measured table and how it was obtained.
#[derive(Debug, Clone)]
pub struct Calibration {
    pub table: FuelTable,
    /// Grid points the powertrain could not hold.
    pub saturated_points: usize,
    pub fmu_guid: String,
    pub fmu_model_name: String,
}

fn grid(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step + 1e-9).floor() as usize;
    // Rounded to 1e-9 so that the CSV holds clean numbers (0.25, not 0.25000000000000006).
    (0..=n)
        .map(|i| ((lo + i as f64 * step) * 1e9).round() / 1e9)
        .collect()
}

/// Fuel burnt [g] over `duration_s`, by the FMU's `fuel_mass` when mapped, else by integrating
/// `fuel_rate`. `drive` gives the acceleration demand for the current speed.
fn burn(
    model: &mut FmuModel,
    actuator: &mut Actuator,
    t: &mut f64,
    duration_s: f64,
    p: &CalibrationParams,
    grade_rad: f64,
    drive: &dyn Fn(f64) -> f64,
) -> Result<(f64, f64), FmuError> {
    let steps = (duration_s / p.step_s).round() as u64;
    let has_mass = model.has(Signal::FuelMass);
    let m0 = if has_mass {
        model.output(Signal::FuelMass)?
    } else {
        0.0
    };
    let (mut integral, mut v_sum) = (0.0, 0.0);
    for _ in 0..steps {
        let v = model.output(Signal::VehicleSpeed)?;
        let r0 = model.output(Signal::FuelRate)?;
        actuator.apply(model, drive(v), grade_rad, p.step_s)?;
        model.do_step(*t, p.step_s)?;
        *t += p.step_s;
        integral += 0.5 * (r0 + model.output(Signal::FuelRate)?) * p.step_s;
        v_sum += model.output(Signal::VehicleSpeed)?;
    }
    let fuel = if has_mass {
        model.output(Signal::FuelMass)? - m0
    } else {
        integral
    };
    Ok((fuel, v_sum / steps.max(1) as f64))
}

/// Measures F(v, a) on the FMU in `archive` with `mapping` (which must bind road_grade,
/// vehicle_speed, fuel_rate and an acceleration or pedal input). `progress(done, total)`.
pub fn calibrate(
    archive: &FmuArchive,
    mapping: &ResolvedMapping,
    backend: Backend,
    p: &CalibrationParams,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Calibration, CalibrateError> {
    if mapping.get(Signal::RoadGrade).is_none() {
        return Err(CalibrateError::NoGradeInput {
            path: archive.path.clone(),
        });
    }
    let speeds = grid(0.0, p.speed_max_mps, p.speed_step_mps);
    let accels = grid(p.accel_min_mps2, p.accel_max_mps2, p.accel_step_mps2);
    let mut rates = Vec::with_capacity(speeds.len() * accels.len());
    let mut saturated = 0;
    let total = speeds.len();
    for (i, &v_target) in speeds.iter().enumerate() {
        let start = ModelStart {
            start_time_s: 0.0,
            parameter_signals: vec![(Signal::InitialSpeed, v_target)],
        };
        let mut model = FmuModel::instantiate(archive, mapping.clone(), backend, &start)?;
        let mut actuator = Actuator::new(&model, Default::default());
        let mut t = 0.0;
        if v_target == 0.0 {
            for &a in &accels {
                let rate = if a <= 0.0 {
                    // Held at rest: the demand asks to stay put; the level road needs no brake.
                    burn(
                        &mut model,
                        &mut actuator,
                        &mut t,
                        p.settle_s,
                        p,
                        0.0,
                        &|_| -1.0,
                    )?;
                    let (f, _) = burn(
                        &mut model,
                        &mut actuator,
                        &mut t,
                        p.measure_s,
                        p,
                        0.0,
                        &|_| -1.0,
                    )?;
                    f / p.measure_s
                } else {
                    // A fresh launch from rest for each positive acceleration.
                    let mut launch =
                        FmuModel::instantiate(archive, mapping.clone(), backend, &start)?;
                    let mut act = Actuator::new(&launch, Default::default());
                    let mut tl = 0.0;
                    burn(&mut launch, &mut act, &mut tl, 1.0, p, 0.0, &|_| -1.0)?;
                    let (f, _) = burn(
                        &mut launch,
                        &mut act,
                        &mut tl,
                        p.launch_window_s,
                        p,
                        0.0,
                        &|_| a,
                    )?;
                    launch.terminate()?;
                    f / p.launch_window_s
                };
                rates.push(rate.max(0.0));
            }
        } else {
            let k = p.speed_hold_gain_per_s;
            for &a in &accels {
                let grade = (a / G_MPS2).clamp(-1.0, 1.0).asin();
                let hold = move |v: f64| k * (v_target - v);
                // Re-centre on the target speed after the previous point (it may have sagged).
                burn(
                    &mut model,
                    &mut actuator,
                    &mut t,
                    p.settle_s,
                    p,
                    grade,
                    &hold,
                )?;
                let (f, v_mean) = burn(
                    &mut model,
                    &mut actuator,
                    &mut t,
                    p.measure_s,
                    p,
                    grade,
                    &hold,
                )?;
                if (v_mean - v_target).abs() > p.saturation_tolerance_mps {
                    saturated += 1;
                }
                rates.push((f / p.measure_s).max(0.0));
            }
        }
        model.terminate()?;
        progress(i + 1, total);
    }
    let table = FuelTable::new(speeds, accels, rates).map_err(|source| CalibrateError::Table {
        path: archive.path.clone(),
        source,
    })?;
    Ok(Calibration {
        table,
        saturated_points: saturated,
        fmu_guid: archive.description.guid.clone(),
        fmu_model_name: archive.description.model_name.clone(),
    })
}

impl Calibration {
    /// The CSV file: a header naming the FMU and the method, then the table.
    pub fn to_csv(&self, p: &CalibrationParams) -> String {
        let mut out = String::new();
        out.push_str(&format!(
            "# measured by `multicruise calibrate` on FMU {} (guid {})\n",
            self.fmu_model_name, self.fmu_guid
        ));
        out.push_str(&format!(
            "# steady state on grade asin(a/g) at held speed; settle {} s, measure {} s; v = 0 row: launch over {} s\n",
            p.settle_s, p.measure_s, p.launch_window_s
        ));
        out.push_str(&format!(
            "# saturated points (speed not held within {} m/s): {}\n",
            p.saturation_tolerance_mps, self.saturated_points
        ));
        out.push_str(&self.table.to_csv());
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_are_clean_and_inclusive() {
        assert_eq!(grid(0.0, 2.0, 1.0), vec![0.0, 1.0, 2.0]);
        let a = grid(-4.0, 3.0, 0.25);
        assert_eq!(a.len(), 29);
        assert_eq!(a[1], -3.75);
        assert_eq!(*a.last().unwrap(), 3.0);
    }
}
