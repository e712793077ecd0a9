//! The runtime's fixed-step integrator for Model Exchange FMUs (FMI 2.0 and 3.0), which turns a
//! [`MeInstance`] into an [`FmuSlave`]: both backends only supply states, derivatives and event
//! indicators, and the integration itself is this Rust code, so native ≡ fmpy bit for bit.
//!
//! **Method.** Classical explicit Runge–Kutta of order 4 (RK4) on the continuous states x
//! (`nalgebra::DVector<f64>`), with inputs held constant over a communication step:
//!
//! k1 = f(t, x), k2 = f(t + h/2, x + h/2·k1), k3 = f(t + h/2, x + h/2·k2), k4 = f(t + h, x + h·k3),
//! x(t + h) = x + h/6·(k1 + 2·k2 + 2·k3 + k4).
//!
//! **Internal step.** A communication step H is cut into n = ⌈H / `max_step_s`⌉ equal steps
//! h = H / n (default `max_step_s` = 1 ms, so h = 1 ms at the harness's 10 ms step). The local
//! error is O(h⁵) and the global error O(h⁴); for x' = −k·x it is
//! |x_n − x0·e^(−k·t)| ≈ x0·e^(−k·t)·t·k⁵·h⁴/120.
//!
//! **Events**, as FMI 2.0 §3.1 / FMI 3.0 §3.1 require:
//! - *time events*: a step never passes `nextEventTime` returned by the last event update; it
//!   ends on it exactly and Event Mode is entered;
//! - *state events*: indicator j crosses when (z_j(t) > 0) ≠ (z_j(t + h) > 0); the crossing is
//!   located by bisection on the step length (each trial point one RK4 step from the step's
//!   start) until the bracket is no wider than `event_tolerance_s` (default 1e-10 s), and the
//!   step ends at the bracket's right end, where the sign has changed;
//! - *step events*: after every accepted step `CompletedIntegratorStep` is called (unless the FMU
//!   declares it not needed) and Event Mode is entered when it asks;
//! - in Event Mode, `NewDiscreteStates` / `UpdateDiscreteStates` is repeated until the FMU needs
//!   no new discrete states (at most `max_event_iterations` times), then Continuous-Time Mode is
//!   re-entered and the states are read back if the FMU changed them. The same iteration runs
//!   after `ExitInitializationMode`. A `terminateSimulation` request ends the run with an error.

use nalgebra::DVector;

use super::error::{FmuError, RuntimeError};
use super::slave::{Common, FmuSlave, MeInstance, SlaveError, SlaveResult};

/// Integrator settings (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorParams {
    /// Largest internal step, s. Default 1e-3.
    pub max_step_s: f64,
    /// Width of the bisection bracket at which a state event is located, s. Default 1e-10.
    pub event_tolerance_s: f64,
    /// Event-update calls allowed per event instant. Default 100.
    pub max_event_iterations: usize,
}

impl Default for IntegratorParams {
    fn default() -> Self {
        Self {
            max_step_s: 1e-3,
            event_tolerance_s: 1e-10,
            max_event_iterations: 100,
        }
    }
}

/// The number of equal internal steps of at most `max_step_s` in a step of `step_s`.
pub fn internal_steps(step_s: f64, max_step_s: f64) -> u64 {
    // The small slack keeps H = n·max_step_s (up to rounding) at n steps, not n + 1.
    ((step_s / max_step_s) * (1.0 - 1e-12)).ceil().max(1.0) as u64
}

/// Whether any event indicator changed its domain: (z_old > 0) ≠ (z_new > 0).
pub fn indicators_crossed(z_old: &[f64], z_new: &[f64]) -> bool {
    z_old
        .iter()
        .zip(z_new)
        .any(|(&a, &b)| (a > 0.0) != (b > 0.0))
}

/// One classical RK4 step of length `h_s` from (t, x) for x' = f(t, x).
pub fn rk4_step<E>(
    t_s: f64,
    x: &DVector<f64>,
    h_s: f64,
    mut f: impl FnMut(f64, &DVector<f64>) -> Result<DVector<f64>, E>,
) -> Result<DVector<f64>, E> {
    let half = 0.5 * h_s;
    let k1 = f(t_s, x)?;
    let k2 = f(t_s + half, &(x + &k1 * half))?;
    let k3 = f(t_s + half, &(x + &k2 * half))?;
    let k4 = f(t_s + h_s, &(x + &k3 * h_s))?;
    Ok(x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h_s / 6.0))
}

/// A Model Exchange FMU stepped by the runtime's integrator.
pub struct MeSlave {
    inner: Box<dyn MeInstance>,
    params: IntegratorParams,
    path: std::path::PathBuf,
    needs_completed_integrator_step: bool,
    time_s: f64,
    x: DVector<f64>,
    z: Vec<f64>,
    z_trial: Vec<f64>,
    next_event_time_s: Option<f64>,
}

impl std::fmt::Debug for MeSlave {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MeSlave")
            .field("time_s", &self.time_s)
            .field("states", &self.x.len())
            .field("event_indicators", &self.z.len())
            .finish_non_exhaustive()
    }
}

impl MeSlave {
    /// Wraps `inner` (instantiated, not yet initialised) with `n_states` continuous states and
    /// `n_indicators` event indicators, as its model description declares.
    pub fn new(
        inner: Box<dyn MeInstance>,
        path: &std::path::Path,
        n_states: usize,
        n_indicators: usize,
        needs_completed_integrator_step: bool,
        params: IntegratorParams,
    ) -> Self {
        Self {
            inner,
            params,
            path: path.to_owned(),
            needs_completed_integrator_step,
            time_s: 0.0,
            x: DVector::zeros(n_states),
            z: vec![0.0; n_indicators],
            z_trial: vec![0.0; n_indicators],
            next_event_time_s: None,
        }
    }

    fn me_error(&self, message: String) -> SlaveError {
        SlaveError::Other(FmuError::Runtime(RuntimeError::ModelExchange {
            path: self.path.clone(),
            message,
        }))
    }

    /// x' at (t, x).
    fn derivatives(&mut self, t_s: f64, x: &DVector<f64>) -> SlaveResult<DVector<f64>> {
        self.inner.set_time(t_s)?;
        self.inner.set_continuous_states(x.as_slice())?;
        let mut dx = DVector::zeros(x.len());
        self.inner.get_derivatives(dx.as_mut_slice())?;
        if let Some(i) = dx.iter().position(|d| !d.is_finite()) {
            return Err(self.me_error(format!(
                "derivative {i} of the continuous states is {} at t = {t_s} s",
                dx[i]
            )));
        }
        Ok(dx)
    }

    fn rk4(&mut self, t_s: f64, x: &DVector<f64>, h_s: f64) -> SlaveResult<DVector<f64>> {
        rk4_step(t_s, x, h_s, |t, x| self.derivatives(t, x))
    }

    /// Sets (t, x) and reads the event indicators into `z_trial`.
    fn indicators_at(&mut self, t_s: f64, x: &DVector<f64>) -> SlaveResult {
        self.inner.set_time(t_s)?;
        self.inner.set_continuous_states(x.as_slice())?;
        if !self.z_trial.is_empty() {
            self.inner.get_event_indicators(&mut self.z_trial)?;
        }
        Ok(())
    }

    /// Event iteration at the current time; `in_event_mode` after initialisation.
    fn handle_event(&mut self, in_event_mode: bool) -> SlaveResult {
        if !in_event_mode {
            self.inner.enter_event_mode()?;
        }
        let mut states_changed = false;
        let mut iterations = 0;
        let update = loop {
            let u = self.inner.update_discrete_states()?;
            iterations += 1;
            states_changed |= u.values_of_continuous_states_changed;
            if u.terminate_simulation {
                return Err(SlaveError::Other(FmuError::Runtime(
                    RuntimeError::TerminateRequested {
                        path: self.path.clone(),
                        call: "NewDiscreteStates/UpdateDiscreteStates",
                        time_s: self.time_s,
                    },
                )));
            }
            if !u.new_discrete_states_needed {
                break u;
            }
            if iterations >= self.params.max_event_iterations {
                return Err(SlaveError::Other(FmuError::Runtime(
                    RuntimeError::EventIterationLimit {
                        path: self.path.clone(),
                        call: "NewDiscreteStates/UpdateDiscreteStates",
                        time_s: self.time_s,
                        limit: self.params.max_event_iterations,
                    },
                )));
            }
        };
        self.inner.enter_continuous_time_mode()?;
        if states_changed || in_event_mode {
            self.inner.get_continuous_states(self.x.as_mut_slice())?;
        }
        self.next_event_time_s = update.next_event_time_s;
        self.refresh_indicators()
    }

    fn refresh_indicators(&mut self) -> SlaveResult {
        let x = self.x.clone();
        self.indicators_at(self.time_s, &x)?;
        std::mem::swap(&mut self.z, &mut self.z_trial);
        Ok(())
    }

    /// Locates a crossing inside (t, t + h]: the smallest bracket end found by bisection.
    fn locate_crossing(
        &mut self,
        t_s: f64,
        x: &DVector<f64>,
        h_s: f64,
        mut x_hi: DVector<f64>,
    ) -> SlaveResult<(f64, DVector<f64>)> {
        let (mut lo, mut hi) = (0.0_f64, h_s);
        while hi - lo > self.params.event_tolerance_s {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            let xm = self.rk4(t_s, x, mid)?;
            self.indicators_at(t_s + mid, &xm)?;
            if indicators_crossed(&self.z, &self.z_trial) {
                hi = mid;
                x_hi = xm;
            } else {
                lo = mid;
            }
        }
        Ok((hi, x_hi))
    }
}

impl Common for MeSlave {
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult {
        self.inner.set_real(vrs, values)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> SlaveResult {
        self.inner.set_integer(vrs, values)
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult {
        self.inner.set_boolean(vrs, values)
    }
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> SlaveResult {
        self.inner.get_real(vrs, out)
    }
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> SlaveResult {
        self.inner.get_integer(vrs, out)
    }
    fn enter_initialization(&mut self, start_time_s: f64) -> SlaveResult {
        self.time_s = start_time_s;
        self.inner.enter_initialization(start_time_s)
    }
    fn exit_initialization(&mut self) -> SlaveResult {
        self.inner.exit_initialization()?;
        self.handle_event(true)
    }
    fn terminate(&mut self) -> SlaveResult {
        self.inner.terminate()
    }
    fn log_lines(&self) -> Vec<String> {
        self.inner.log_lines()
    }
}

impl FmuSlave for MeSlave {
    fn do_step(&mut self, time_s: f64, step_s: f64) -> SlaveResult {
        let p = self.params;
        if !(p.max_step_s > 0.0 && p.max_step_s.is_finite() && p.event_tolerance_s > 0.0) {
            return Err(self.me_error(format!(
                "integrator settings max_step_s = {} s, event_tolerance_s = {} s; both must be \
                 positive (and finite)",
                p.max_step_s, p.event_tolerance_s
            )));
        }
        if !(step_s > 0.0 && step_s.is_finite()) {
            return Err(self.me_error(format!(
                "communication step {step_s} s at t = {time_s} s; it must be positive and finite"
            )));
        }
        // A master computing t = k·H differs from the integrator's t + H by rounding only.
        if (time_s - self.time_s).abs() > 1e-9 * step_s {
            return Err(self.me_error(format!(
                "communication point t = {time_s} s, but the integrator is at t = {} s",
                self.time_s
            )));
        }
        self.time_s = time_s;
        // Inputs were set at this communication point: indicators may have moved with them.
        self.refresh_indicators()?;
        let target = time_s + step_s;
        let h_nom = step_s / internal_steps(step_s, self.params.max_step_s) as f64;
        while self.time_s < target {
            let t = self.time_s;
            let mut last = t + h_nom >= target - 1e-9 * h_nom;
            let mut t_end = if last { target } else { t + h_nom };
            let mut time_event = false;
            if let Some(te) = self.next_event_time_s
                && te <= t
            {
                return Err(self.me_error(format!(
                    "the FMU's nextEventTime {te} s is not after the current time {t} s"
                )));
            }
            if let Some(te) = self.next_event_time_s
                && te <= t_end
            {
                time_event = true;
                if te < t_end {
                    t_end = te;
                    last = false;
                }
            }
            let h = t_end - t;
            let x0 = self.x.clone();
            let mut x_new = self.rk4(t, &x0, h)?;
            self.indicators_at(t_end, &x_new)?;
            let mut state_event = false;
            if indicators_crossed(&self.z, &self.z_trial) {
                state_event = true;
                let (h_event, x_event) = self.locate_crossing(t, &x0, h, x_new)?;
                if h_event < h {
                    t_end = t + h_event;
                    last = false;
                    time_event = false;
                }
                x_new = x_event;
                self.indicators_at(t_end, &x_new)?;
            }
            self.time_s = if last { target } else { t_end };
            self.x = x_new;
            std::mem::swap(&mut self.z, &mut self.z_trial);
            let mut step_event = false;
            if self.needs_completed_integrator_step {
                let end = self.inner.completed_integrator_step()?;
                if end.terminate_simulation {
                    return Err(SlaveError::Other(FmuError::Runtime(
                        RuntimeError::TerminateRequested {
                            path: self.path.clone(),
                            call: "CompletedIntegratorStep",
                            time_s: self.time_s,
                        },
                    )));
                }
                step_event = end.enter_event_mode;
            }
            if time_event || state_event || step_event {
                self.handle_event(false)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn internal_steps_divide_the_communication_step() {
        assert_eq!(internal_steps(0.01, 1e-3), 10);
        assert_eq!(internal_steps(0.0105, 1e-3), 11);
        assert_eq!(internal_steps(1e-4, 1e-3), 1);
    }

    #[test]
    fn crossing_follows_the_standard_domain_rule() {
        assert!(indicators_crossed(&[1.0], &[0.0]));
        assert!(indicators_crossed(&[-1.0], &[0.5]));
        assert!(!indicators_crossed(&[0.0], &[-1.0]));
        assert!(!indicators_crossed(&[2.0, -1.0], &[1.0, -3.0]));
    }

    #[test]
    fn rk4_is_exact_for_a_cubic_and_fourth_order_for_exp() {
        // x' = 3t² → x = t³ (RK4 integrates polynomials up to degree 4 exactly).
        let x = rk4_step(1.0, &DVector::from_element(1, 1.0), 0.5, |t, _| {
            Ok::<_, ()>(DVector::from_element(1, 3.0 * t * t))
        })
        .unwrap();
        assert!((x[0] - 1.5f64.powi(3)).abs() < 1e-14);
        // One step of x' = −x: the RK4 amplification 1 − h + h²/2 − h³/6 + h⁴/24.
        let h = 0.1;
        let x = rk4_step(0.0, &DVector::from_element(1, 1.0), h, |_, x| {
            Ok::<_, ()>(-x.clone())
        })
        .unwrap();
        let r = 1.0 - h + h * h / 2.0 - h.powi(3) / 6.0 + h.powi(4) / 24.0;
        assert!((x[0] - r).abs() < 1e-15);
    }
}
