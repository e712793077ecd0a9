//! The speed-following driver of `multicruise cycle`:
//! a_cmd(t) = dv_ref/dt + k·(v_ref(t) − v(t)), with dv_ref/dt the central difference of the
//! linearly interpolated trace.

use super::trace::SpeedTrace;

/// Speed-follower parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedFollowerParams {
    /// Speed-error gain k, 1/s. Default 1.0.
    pub gain_per_s: f64,
    /// Half-width of the central difference of the trace, s. Default 0.01 (one communication
    /// step): the feed-forward is the trace's own slope, averaged over ±10 ms at the knots.
    pub slope_half_width_s: f64,
}

impl Default for SpeedFollowerParams {
    fn default() -> Self {
        Self {
            gain_per_s: 1.0,
            slope_half_width_s: 0.01,
        }
    }
}

/// The acceleration command at time `t` (s) for measured speed `v` (m/s), m/s².
pub fn accel_command(trace: &SpeedTrace, p: &SpeedFollowerParams, t: f64, v: f64) -> f64 {
    trace.slope(t, p.slope_half_width_s) + p.gain_per_s * (trace.speed(t) - v)
}
