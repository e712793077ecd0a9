//! The lane-change manoeuvre as a state machine, shared with the harness:
//!
//! ```text
//!        start                  progress = 1
//! Idle ────────► Changing ─────────────────────► Idle   (Completed: ego.lane := target)
//!                   │ space check fails while progress < abort window (first half)
//!                   ▼
//!                Aborting ──── return done ────► Idle   (AbortCompleted: ego stays in origin)
//! ```
//!
//! `Changing.progress` runs linearly from 0 to 1 over `T_lc`; the lateral position is the
//! quintic smoothstep of it ([`LaneChangeMachine::lateral`]), so that lateral speed and
//! acceleration are zero at both ends. An abort returns along a quintic from the lateral state
//! at the abort instant to the origin lane's centre. The end of a completed change *and* of an
//! aborted one both reset `t_Δ` of the penalty: both are lateral manoeuvres after which an
//! immediate new one is what the penalty is there to discourage.

use crate::params::LaneChangeParams;
use crate::space_checker::SpaceCheckFailure;
use crate::trajectory::Polynomial5;
use serde::{Deserialize, Serialize};

/// Lane-change state after a tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "state")]
pub enum LaneChangeState {
    /// Keeping the lane.
    Idle,
    /// Moving from `origin` to `target`.
    Changing {
        /// Origin lane index.
        origin: usize,
        /// Target lane index.
        target: usize,
        /// Start time [s].
        started_at_s: f64,
        /// Progress 0..1 over `T_lc` [-].
        progress: f64,
        /// For navigation (true) or discretionary (false).
        mandatory: bool,
    },
    /// Returning to `origin` after an abort.
    Aborting {
        /// Origin lane index (the lane returned to).
        origin: usize,
        /// The abandoned target lane.
        target: usize,
        /// Time the abort began [s].
        started_at_s: f64,
        /// Duration of the return [s].
        duration_s: f64,
        /// Lateral fraction toward the target when the abort began [-].
        from_fraction: f64,
        /// Lateral rate then [1/s].
        from_rate_per_s: f64,
        /// Lateral acceleration then [1/s²].
        from_accel_per_s2: f64,
        /// Progress 0..1 of the return [-].
        progress: f64,
    },
}

/// Something that happened to the lane change this tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "event")]
pub enum LaneChangeEvent {
    /// A change began.
    Started {
        /// Origin lane.
        origin: usize,
        /// Target lane.
        target: usize,
        /// Navigation-driven.
        mandatory: bool,
    },
    /// A change finished: the ego is now in `target`.
    Completed {
        /// Origin lane.
        origin: usize,
        /// Target lane.
        target: usize,
        /// Navigation-driven.
        mandatory: bool,
    },
    /// The space check failed during the first half: returning to `origin`.
    Aborted {
        /// Origin lane.
        origin: usize,
        /// Abandoned target lane.
        target: usize,
        /// Progress when aborted [-].
        progress: f64,
        /// What the space checker found.
        failure: SpaceCheckFailure,
    },
    /// The return after an abort finished: the ego is back in `origin`.
    AbortCompleted {
        /// Origin lane.
        origin: usize,
        /// Abandoned target lane.
        target: usize,
    },
}

/// Lateral position during a manoeuvre, as a fraction of the way from the origin lane's centre
/// (0) to the target lane's (1). The harness scales it by the lane width.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LateralPosition {
    /// Fraction toward the target [-].
    pub fraction: f64,
    /// Its rate [1/s].
    pub rate_per_s: f64,
    /// Origin lane, `None` when idle.
    pub origin: Option<usize>,
    /// Target lane, `None` when idle.
    pub target: Option<usize>,
}

/// Quintic smoothstep `10p³ − 15p⁴ + 6p⁵` and its first two derivatives in `p`.
fn smoothstep5(p: f64) -> [f64; 3] {
    let p = p.clamp(0.0, 1.0);
    let (p2, p3) = (p * p, p * p * p);
    [
        p3 * (10.0 - 15.0 * p + 6.0 * p2),
        30.0 * p2 * (1.0 - p) * (1.0 - p),
        60.0 * p * (1.0 - p) * (1.0 - 2.0 * p),
    ]
}

/// The manoeuvre state and the time the last one finished.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaneChangeMachine {
    params: LaneChangeParams,
    state: LaneChangeState,
    last_finished_at_s: Option<f64>,
}

impl LaneChangeMachine {
    /// Idle, no change yet.
    pub fn new(params: LaneChangeParams) -> Self {
        Self {
            params,
            state: LaneChangeState::Idle,
            last_finished_at_s: None,
        }
    }

    /// Current state.
    pub fn state(&self) -> LaneChangeState {
        self.state
    }

    /// Time the last manoeuvre finished [s], `None` before the first.
    pub fn last_finished_at_s(&self) -> Option<f64> {
        self.last_finished_at_s
    }

    /// `t_Δ` [s] at `now_s`: time since the last manoeuvre finished.
    pub fn since_last_change_s(&self, now_s: f64) -> Option<f64> {
        self.last_finished_at_s.map(|t| now_s - t)
    }

    /// Whether idle.
    pub fn is_idle(&self) -> bool {
        matches!(self.state, LaneChangeState::Idle)
    }

    /// Whether a change is in progress and still within the abort window.
    pub fn in_abort_window(&self) -> bool {
        matches!(self.state, LaneChangeState::Changing { progress, .. } if progress < self.params.abort_window_progress)
    }

    /// Whether the ego has left the origin lane at `t_s` [s] (its lateral fraction is beyond
    /// [`LaneChangeParams::origin_clear_fraction`]): during a change once it passes that
    /// fraction, on the tick a change completes (`just_completed`) unless the fraction is 1,
    /// never while aborting or idle.
    pub fn origin_cleared(&self, t_s: f64, just_completed: bool) -> bool {
        let f = self.params.origin_clear_fraction;
        match self.state {
            LaneChangeState::Changing { .. } => self.lateral(t_s).fraction > f,
            LaneChangeState::Idle => just_completed && f < 1.0,
            LaneChangeState::Aborting { .. } => false,
        }
    }

    /// Advances progress to `now_s`; reports completion.
    pub fn advance(&mut self, now_s: f64) -> Option<LaneChangeEvent> {
        match &mut self.state {
            LaneChangeState::Idle => None,
            LaneChangeState::Changing {
                origin,
                target,
                started_at_s,
                progress,
                mandatory,
            } => {
                *progress = ((now_s - *started_at_s) / self.params.duration_s).clamp(0.0, 1.0);
                if *progress >= 1.0 - 1e-9 {
                    let ev = LaneChangeEvent::Completed {
                        origin: *origin,
                        target: *target,
                        mandatory: *mandatory,
                    };
                    self.state = LaneChangeState::Idle;
                    self.last_finished_at_s = Some(now_s);
                    Some(ev)
                } else {
                    None
                }
            }
            LaneChangeState::Aborting {
                origin,
                target,
                started_at_s,
                duration_s,
                progress,
                ..
            } => {
                *progress = ((now_s - *started_at_s) / *duration_s).clamp(0.0, 1.0);
                if *progress >= 1.0 - 1e-9 {
                    let ev = LaneChangeEvent::AbortCompleted {
                        origin: *origin,
                        target: *target,
                    };
                    self.state = LaneChangeState::Idle;
                    self.last_finished_at_s = Some(now_s);
                    Some(ev)
                } else {
                    None
                }
            }
        }
    }

    /// Starts a change at `now_s` (only when idle; otherwise `None`).
    pub fn start(
        &mut self,
        now_s: f64,
        origin: usize,
        target: usize,
        mandatory: bool,
    ) -> Option<LaneChangeEvent> {
        if !self.is_idle() {
            return None;
        }
        self.state = LaneChangeState::Changing {
            origin,
            target,
            started_at_s: now_s,
            progress: 0.0,
            mandatory,
        };
        Some(LaneChangeEvent::Started {
            origin,
            target,
            mandatory,
        })
    }

    /// Aborts the change in progress at `now_s` (only while changing).
    pub fn abort(&mut self, now_s: f64, failure: SpaceCheckFailure) -> Option<LaneChangeEvent> {
        let LaneChangeState::Changing {
            origin,
            target,
            progress,
            ..
        } = self.state
        else {
            return None;
        };
        let lat = self.lateral(now_s);
        let t_lc = self.params.duration_s;
        let [_, _, d2] = smoothstep5(progress);
        self.state = LaneChangeState::Aborting {
            origin,
            target,
            started_at_s: now_s,
            duration_s: (lat.fraction * t_lc).max(self.params.min_abort_duration_s),
            from_fraction: lat.fraction,
            from_rate_per_s: lat.rate_per_s,
            from_accel_per_s2: d2 / (t_lc * t_lc),
            progress: 0.0,
        };
        Some(LaneChangeEvent::Aborted {
            origin,
            target,
            progress,
            failure,
        })
    }

    /// Lateral position at time `t_s` (for the harness, at any step between ticks).
    pub fn lateral(&self, t_s: f64) -> LateralPosition {
        match self.state {
            LaneChangeState::Idle => LateralPosition {
                fraction: 0.0,
                rate_per_s: 0.0,
                origin: None,
                target: None,
            },
            LaneChangeState::Changing {
                origin,
                target,
                started_at_s,
                ..
            } => {
                let t_lc = self.params.duration_s;
                let [y, dy, _] = smoothstep5((t_s - started_at_s) / t_lc);
                let inside = (0.0..t_lc).contains(&(t_s - started_at_s));
                LateralPosition {
                    fraction: y,
                    rate_per_s: if inside { dy / t_lc } else { 0.0 },
                    origin: Some(origin),
                    target: Some(target),
                }
            }
            LaneChangeState::Aborting {
                origin,
                target,
                started_at_s,
                duration_s,
                from_fraction,
                from_rate_per_s,
                from_accel_per_s2,
                ..
            } => {
                let poly = Polynomial5::quintic(
                    [from_fraction, from_rate_per_s, from_accel_per_s2],
                    [0.0, 0.0, 0.0],
                    duration_s,
                );
                let t = (t_s - started_at_s).clamp(0.0, duration_s);
                let [y, dy, _, _] = poly.eval(t);
                LateralPosition {
                    fraction: y,
                    rate_per_s: dy,
                    origin: Some(origin),
                    target: Some(target),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FAIL: SpaceCheckFailure = SpaceCheckFailure::NotEnterable;

    #[test]
    fn change_completes_after_t_lc() {
        let mut m = LaneChangeMachine::new(LaneChangeParams::default());
        assert!(m.start(10.0, 0, 1, false).is_some());
        assert!(m.start(10.0, 0, 1, false).is_none());
        assert_eq!(m.advance(12.0), None);
        assert!(
            matches!(m.state(), LaneChangeState::Changing { progress, .. } if (progress - 0.5).abs() < 1e-12)
        );
        assert!((m.lateral(12.0).fraction - 0.5).abs() < 1e-12);
        assert!(matches!(
            m.advance(14.0),
            Some(LaneChangeEvent::Completed {
                origin: 0,
                target: 1,
                ..
            })
        ));
        assert!(m.is_idle());
        assert_eq!(m.since_last_change_s(20.0), Some(6.0));
    }

    #[test]
    fn abort_only_in_window_and_returns_smoothly() {
        let mut m = LaneChangeMachine::new(LaneChangeParams::default());
        m.start(0.0, 1, 2, false);
        m.advance(1.0);
        assert!(m.in_abort_window());
        let before = m.lateral(1.0);
        assert!(matches!(
            m.abort(1.0, FAIL),
            Some(LaneChangeEvent::Aborted {
                origin: 1,
                target: 2,
                ..
            })
        ));
        let after = m.lateral(1.0);
        assert!((before.fraction - after.fraction).abs() < 1e-12);
        assert!((before.rate_per_s - after.rate_per_s).abs() < 1e-12);
        let LaneChangeState::Aborting { duration_s, .. } = m.state() else {
            panic!()
        };
        assert!(matches!(
            m.advance(1.0 + duration_s),
            Some(LaneChangeEvent::AbortCompleted { .. })
        ));
        assert_eq!(m.lateral(5.0).fraction, 0.0);
        assert_eq!(m.last_finished_at_s(), Some(1.0 + duration_s));
        // Past the window: no abort.
        m.start(10.0, 1, 2, false);
        m.advance(12.5);
        assert!(!m.in_abort_window());
    }
}
