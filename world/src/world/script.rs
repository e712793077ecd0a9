//! Scripted vehicles at run time: their target speed (schedule plus the optional oscillation) and
//! the state machine of their braking events (`crate::map::BrakingEvent`).
//!
//! ```text
//! idle ──trigger──▶ braking ──v ≤ v_b──▶ holding ──t_hold over──▶ recovering ──v ≥ v_target──▶ idle (next event)
//! braking:    a = max(−d, (v_b − v)/dt)
//! holding:    a = clamp((v_b − v)/dt, −d, a_r)
//! recovering: a = min(a_r, (v_target − v)/dt)
//! idle:       a = clamp((v_target − v)/τ, −b, a_max)      (the tracking of scripted vehicles)
//! ```
//! In every phase the vehicle still keeps its distance from a leader (the IDM interaction term)
//! and stops at red signals.

use super::World;
use crate::map::{BrakingEvent, BrakingTrigger};

/// Speed tolerance of the phase changes [m/s].
const PHASE_TOLERANCE_MPS: f64 = 1e-6;

/// Phase of a scripted vehicle's current braking event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Phase {
    /// Following the target speed; waiting for the next event's trigger.
    Idle,
    /// Decelerating to the event's speed.
    Braking,
    /// Holding the event's speed until `until_s` \[s\].
    Holding { until_s: f64 },
    /// Accelerating back to the target speed.
    Recovering,
}

/// Run-time state of one scripted vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ScriptRun {
    /// Index of the next (or current) braking event.
    pub next_event: usize,
    /// Its phase.
    pub phase: Phase,
    /// The scripted (free-road) acceleration of this step during an event [m/s²]; `None` when
    /// idle (the ordinary tracking applies).
    pub cmd_mps2: Option<f64>,
    /// Stream of its random oscillation (from the run's seed, its index and the file's seed).
    pub oscillation_seed: u64,
}

/// Whether `ev` has been triggered at time `t_s` with the front at `s_m`.
pub(crate) fn is_triggered(ev: &BrakingEvent, t_s: f64, s_m: f64) -> bool {
    match ev.trigger {
        BrakingTrigger::AtTime(t) => t_s >= t,
        BrakingTrigger::AtPosition(s) => s_m >= s,
    }
}

/// The event acceleration [m/s²] in `phase` at speed `v_mps`, target `target_mps`, step `dt_s`.
pub(crate) fn event_accel(
    ev: &BrakingEvent,
    phase: Phase,
    v_mps: f64,
    target_mps: f64,
    dt_s: f64,
) -> Option<f64> {
    match phase {
        Phase::Idle => None,
        Phase::Braking => Some((-ev.decel_mps2).max((ev.to_speed_mps - v_mps) / dt_s)),
        Phase::Holding { .. } => {
            Some(((ev.to_speed_mps - v_mps) / dt_s).clamp(-ev.decel_mps2, ev.recover_accel_mps2))
        }
        Phase::Recovering => Some(ev.recover_accel_mps2.min((target_mps - v_mps) / dt_s)),
    }
}

impl World {
    /// One run-time state per scripted vehicle of the map.
    pub(super) fn init_scripts(&mut self) {
        let seed = self.seed;
        self.scripts = self
            .map
            .scripted
            .iter()
            .enumerate()
            .map(|(i, sv)| {
                let mut r = crate::Rng::seed_from_u64(
                    seed ^ (i as u64 + 1).wrapping_mul(0xD1B5_4A32_D192_ED03),
                );
                ScriptRun {
                    next_event: 0,
                    phase: Phase::Idle,
                    cmd_mps2: None,
                    oscillation_seed: r.next_u64() ^ sv.oscillation.map_or(0, |o| o.seed),
                }
            })
            .collect();
    }

    /// Target speed [m/s] of scripted vehicle `i` at time `t_s`: its schedule, plus its
    /// oscillation if it has one (clamped at 0).
    pub(crate) fn scripted_target_mps(&self, i: usize, t_s: f64) -> f64 {
        let sv = &self.map.scripted[i];
        match sv.oscillation {
            None => sv.schedule.at(t_s),
            Some(o) => {
                let offset = o.offset_mps(t_s, self.scripts[i].oscillation_seed);
                (sv.schedule.at(t_s) + offset).max(0.0)
            }
        }
    }

    /// Advances every scripted vehicle's braking events to this step and sets its event
    /// acceleration (a no-op for maps without braking events).
    pub(super) fn update_scripts(&mut self, dt_s: f64) {
        if self.map.scripted.iter().all(|sv| sv.braking.is_empty()) {
            return;
        }
        for k in 0..self.vehicles.len() {
            let v = &self.vehicles[k];
            let Some(i) = v.scripted else { continue };
            let events = &self.map.scripted[i].braking;
            let target = self.scripted_target_mps(i, self.t_s);
            let mut run = self.scripts[i];
            while let Some(ev) = events.get(run.next_event) {
                let next = match run.phase {
                    Phase::Idle if is_triggered(ev, self.t_s, v.s_m) => Phase::Braking,
                    Phase::Braking if v.v_mps <= ev.to_speed_mps + PHASE_TOLERANCE_MPS => {
                        Phase::Holding {
                            until_s: self.t_s + ev.hold_s,
                        }
                    }
                    Phase::Holding { until_s } if self.t_s >= until_s => Phase::Recovering,
                    Phase::Recovering if v.v_mps >= target - PHASE_TOLERANCE_MPS => {
                        run.next_event += 1;
                        Phase::Idle
                    }
                    _ => break,
                };
                run.phase = next;
            }
            run.cmd_mps2 = events
                .get(run.next_event)
                .and_then(|ev| event_accel(ev, run.phase, v.v_mps, target, dt_s));
            self.scripts[i] = run;
        }
    }
}
