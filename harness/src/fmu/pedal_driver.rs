//! Pedal driver: closes the loop from a demanded acceleration to accelerator and brake pedals
//! for FMUs with pedal inputs instead of an acceleration demand.
//!
//! One signed pedal command u ∈ [−1, 1] (u > 0 accelerator, u < 0 brake):
//!
//! u = u_ff(a_dem) + k_p·e + k_i·∫e dt,  e = a_dem − a_meas
//!
//! with a static feed-forward u_ff = a_dem / a_acc_full (a_dem ≥ 0) or a_dem / a_brk_full
//! (a_dem < 0), i.e. the pedal position that would give the demand at full-pedal
//! acceleration/deceleration (what a calibrated pedal map gives to first order), and a PI on the
//! acceleration error for road load, grade and the non-linear pedal response. Anti-windup by
//! conditional integration: the integrator holds while the command is saturated and the error
//! would push it further out, and it is clamped to ±`integrator_limit`.

/// Pedal driver gains and limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PedalDriverParams {
    /// Acceleration at full accelerator pedal used by the feed-forward, m/s². Default 3.0
    /// (midsize sedan, low gear).
    pub full_accel_mps2: f64,
    /// Deceleration at full brake pedal used by the feed-forward, m/s² (positive). Default 8.0.
    pub full_brake_mps2: f64,
    /// Proportional gain, pedal per m/s². Default 0.02: the measured acceleration answers the
    /// pedals within one step (an algebraic loop closed over a one-step delay), so the loop gain
    /// G·kp must stay well below 1 (G up to ~10 m/s² per unit brake pedal).
    pub kp_per_mps2: f64,
    /// Integral gain, pedal per (m/s²·s). Default 2.0: with a pedal gain G ≈ 2–10 m/s² per
    /// unit pedal, the error decays with τ ≈ 1/(G·ki) ≈ 0.05–0.25 s, and ki·G·h stays well
    /// below 1 at h = 10 ms.
    pub ki_per_mps2s: f64,
    /// Bound of the integral term, pedal. Default 0.5.
    pub integrator_limit: f64,
}

impl Default for PedalDriverParams {
    fn default() -> Self {
        Self {
            full_accel_mps2: 3.0,
            full_brake_mps2: 8.0,
            kp_per_mps2: 0.02,
            ki_per_mps2s: 2.0,
            integrator_limit: 0.5,
        }
    }
}

/// Accelerator and brake pedal positions, each 0..1 (never both non-zero).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pedals {
    pub accelerator: f64,
    pub brake: f64,
}

/// The pedal driver's state.
#[derive(Debug, Clone, Default)]
pub struct PedalDriver {
    pub params: PedalDriverParams,
    integral: f64,
}

impl PedalDriver {
    pub fn new(params: PedalDriverParams) -> Self {
        Self {
            params,
            integral: 0.0,
        }
    }

    /// The pedals for the next step of `step_s` seconds, given the demanded and the measured
    /// acceleration (m/s²).
    pub fn update(&mut self, demand_mps2: f64, measured_mps2: f64, step_s: f64) -> Pedals {
        let p = &self.params;
        let ff = if demand_mps2 >= 0.0 {
            demand_mps2 / p.full_accel_mps2
        } else {
            demand_mps2 / p.full_brake_mps2
        };
        let error = demand_mps2 - measured_mps2;
        let unsat = ff + p.kp_per_mps2 * error + self.integral;
        let saturated_high = unsat >= 1.0 && error > 0.0;
        let saturated_low = unsat <= -1.0 && error < 0.0;
        if !(saturated_high || saturated_low) {
            self.integral = (self.integral + p.ki_per_mps2s * error * step_s)
                .clamp(-p.integrator_limit, p.integrator_limit);
        }
        let u = (ff + p.kp_per_mps2 * error + self.integral).clamp(-1.0, 1.0);
        Pedals {
            accelerator: u.max(0.0),
            brake: (-u).max(0.0),
        }
    }

    /// The integral term, pedal (for inspection and tests).
    pub fn integral(&self) -> f64 {
        self.integral
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn feed_forward_alone_on_a_matching_plant() {
        let mut d = PedalDriver::default();
        let p = d.update(1.5, 1.5, 0.01);
        assert!((p.accelerator - 0.5).abs() < 1e-12 && p.brake == 0.0);
        let p = d.update(-4.0, -4.0, 0.01);
        assert!((p.brake - 0.5).abs() < 1e-12 && p.accelerator == 0.0);
    }

    #[test]
    fn integrator_does_not_wind_up_in_saturation() {
        let mut d = PedalDriver::default();
        for _ in 0..10_000 {
            let p = d.update(5.0, 0.0, 0.01); // demand beyond the plant: saturated
            assert_eq!(p.accelerator, 1.0);
        }
        // Held, not wound to its limit by 100 s of saturated error.
        assert!(d.integral() < 0.05, "{}", d.integral());
    }
}
