//! Shift schedule: up- and downshift vehicle speeds per gear over the driver's load demand.

use crate::table::Curve;

/// Up/down shift lines. `up[g-1]` is gear g → g+1, `down[g-2]` is gear g → g−1 (speeds in m/s).
#[derive(Debug, Clone)]
pub struct ShiftSchedule {
    pub up: Vec<Curve>,
    pub down: Vec<Curve>,
}

impl ShiftSchedule {
    /// Number of forward gears.
    pub fn gears(&self) -> u32 {
        self.up.len() as u32 + 1
    }

    /// Vehicle speed [m/s] above which `gear` shifts up at `load` (∞ in top gear).
    #[inline]
    pub fn upshift_speed_m_per_s(&self, gear: u32, load: f64) -> f64 {
        match self.up.get(gear as usize - 1) {
            Some(c) => c.eval(load),
            None => f64::INFINITY,
        }
    }

    /// Vehicle speed [m/s] below which `gear` shifts down at `load` (−∞ in first gear).
    #[inline]
    pub fn downshift_speed_m_per_s(&self, gear: u32, load: f64) -> f64 {
        if gear < 2 {
            return f64::NEG_INFINITY;
        }
        match self.down.get(gear as usize - 2) {
            Some(c) => c.eval(load),
            None => f64::NEG_INFINITY,
        }
    }

    /// The gear to select from `gear` at speed `v` [m/s] and `load` (0..1): one upshift at a time,
    /// downshifts may skip gears (kick-down).
    #[inline]
    pub fn select(&self, gear: u32, v_m_per_s: f64, load: f64) -> u32 {
        if v_m_per_s > self.upshift_speed_m_per_s(gear, load) {
            return gear + 1;
        }
        let mut g = gear;
        while g > 1 && v_m_per_s < self.downshift_speed_m_per_s(g, load) {
            g -= 1;
        }
        g
    }

    /// The gear for a vehicle starting at `v` [m/s] with light load.
    pub fn initial_gear(&self, v_m_per_s: f64, load: f64) -> u32 {
        let mut g = 1;
        while g < self.gears() && v_m_per_s > self.upshift_speed_m_per_s(g, load) {
            g += 1;
        }
        g
    }
}
