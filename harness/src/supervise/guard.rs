//! [`Guarded`]: a [`VehicleModel`] that tells the [`Beacon`] when the FMU is being called, so
//! that a crash or a hang can be placed ("in doStep at t = 5.01 s"). Two relaxed stores before
//! and two after each `do_step` (which pushes the inputs, calls fmi2DoStep and pulls the
//! outputs); nothing else changes.

use crate::fmu::{FmuError, FmuIdentity, ResolvedMapping, Signal, VehicleModel};

use super::beacon::{Beacon, Phase};

/// `inner`, reporting its FMU calls to `beacon`.
pub struct Guarded<'a> {
    pub inner: &'a mut dyn VehicleModel,
    pub beacon: Option<&'a Beacon>,
    /// End of the last step [s].
    pub last_time_s: f64,
}

impl<'a> Guarded<'a> {
    /// Wraps `inner`; `beacon` `None` = no supervisor (nothing recorded).
    pub fn new(inner: &'a mut dyn VehicleModel, beacon: Option<&'a Beacon>) -> Self {
        Self {
            inner,
            beacon,
            last_time_s: 0.0,
        }
    }
}

impl Guarded<'_> {
    #[inline]
    fn mark(&self, phase: Phase, time_s: f64) {
        if let Some(b) = self.beacon {
            b.set(phase, time_s);
        }
    }
}

impl VehicleModel for Guarded<'_> {
    fn set_input(&mut self, signal: Signal, si_value: f64) -> Result<(), FmuError> {
        self.inner.set_input(signal, si_value)
    }

    fn do_step(&mut self, time_s: f64, step_s: f64) -> Result<(), FmuError> {
        self.mark(Phase::DoStep, time_s);
        let r = self.inner.do_step(time_s, step_s);
        self.last_time_s = time_s + step_s;
        self.mark(Phase::Harness, self.last_time_s);
        r
    }

    fn output(&self, signal: Signal) -> Result<f64, FmuError> {
        self.inner.output(signal)
    }

    fn has(&self, signal: Signal) -> bool {
        self.inner.has(signal)
    }

    fn terminate(&mut self) -> Result<(), FmuError> {
        self.mark(Phase::Terminate, self.last_time_s);
        let r = self.inner.terminate();
        self.mark(Phase::Finish, self.last_time_s);
        r
    }

    fn identity(&self) -> &FmuIdentity {
        self.inner.identity()
    }

    fn mapping(&self) -> &ResolvedMapping {
        self.inner.mapping()
    }
}
