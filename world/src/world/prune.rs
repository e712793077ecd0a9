//! Upper bounds of MOBIL's incentive: a discretionary lane change whose incentive cannot be
//! positive is rejected before the target lane is searched (bounds that need no neighbour
//! search), or, once the vehicle's own acceleration after the change is known, before any
//! follower's acceleration is computed (the follower's term at its bound).
//!
//! The bounds only use that IDM's interaction term `(s*/s)²` is never negative, so an IDM
//! acceleration is at most its free-road value `a·(1 − (v/v0)^δ)`, and that lane slowdowns only
//! lower `v0`. They skip work and never change a decision: a direction is skipped only when its
//! bound is below zero by [`PRUNE_MARGIN_MPS2`], far more than any rounding in the incentive.

use super::World;
use super::step::Agent;
use crate::traffic::Vehicle;
use crate::traffic::idm;
use crate::traffic::mobil::{self, Direction, LaneChangeAccels};

/// How far below zero \[m/s²\] a bound must be for the direction to be skipped (rounding of
/// the incentive's few operations is below 1e-12 m/s²).
const PRUNE_MARGIN_MPS2: f64 = 1e-6;

impl World {
    /// The largest acceleration \[m/s²\] traffic vehicle `v` (not scripted) with desired speed
    /// `v0` can get behind any leader in any lane (`World::follow_accel` without the leader).
    pub(super) fn free_accel_bound(&self, v: &Vehicle, v0: f64) -> f64 {
        let free = v.idm.max_accel_mps2 * idm::free_road_term(&v.idm, v.v_mps, v0.max(0.1));
        free.max(-self.params.max_decel_mps2)
    }

    /// The largest acceleration \[m/s²\] `follower` can get behind any leader (as
    /// `World::agent_acc_behind`), or `None` when no cheap bound holds (a scripted vehicle).
    /// Always inlined, as [`Self::old_follower_bound`] (fewer instructions, callgrind).
    #[inline(always)]
    pub(super) fn follower_accel_bound(&self, follower: Agent) -> Option<f64> {
        match follower {
            Agent::Traffic(i) => {
                let v = &self.vehicles[i];
                v.scripted
                    .is_none()
                    .then(|| self.free_accel_bound(v, self.v0[i]))
            }
            Agent::Ego => {
                let e = self.ego?;
                let p = &self.params.car_idm;
                let v0 = self.map.segment_at(e.s_m).speed_limit_mps;
                Some(p.max_accel_mps2 * idm::free_road_term(p, e.v_mps, v0.max(0.1)))
            }
        }
    }

    /// The old follower's side of a change to the right, bounded (`old_follower`: the
    /// vehicle's follower in its own lane now). The same for every bound of one decision, so
    /// found once per decision.
    #[inline(always)]
    pub(super) fn old_follower_bound(&self, old_follower: Option<Agent>) -> OldFollowerBound {
        match old_follower {
            None => OldFollowerBound::Absent,
            Some(o) => match self.follower_accel_bound(o) {
                Some(b) => OldFollowerBound::Bounded {
                    now_mps2: self.agent_acc_now(o),
                    after_max_mps2: b,
                },
                None => OldFollowerBound::Unbounded,
            },
        }
    }

    /// Whether a discretionary change of vehicle `i` in `dir` surely has no positive incentive.
    /// `own_bound`: [`Self::free_accel_bound`] of the vehicle; `old`: its old follower's bound
    /// ([`Self::old_follower_bound`]); `bias`: its keep-right bias \[m/s²\].
    /// The step asks it for changes to the left only (`World::lane_change_candidate`): to the
    /// right the keep-right bias lifts the bound above zero (sixth round, `README.md`).
    pub(super) fn surely_no_incentive(
        &self,
        i: usize,
        dir: Direction,
        own_bound: f64,
        old: OldFollowerBound,
        bias: f64,
    ) -> bool {
        let p = &self.params.mobil;
        if p.politeness < 0.0 || !own_bound.is_finite() {
            return false;
        }
        let own = own_bound - self.acc[i];
        // Left: the new follower's term is `min(now, after) − now <= 0`. Right: the old
        // follower's after-change acceleration is at most its bound.
        let (other, bias) = match dir {
            Direction::Left => (0.0, -bias),
            Direction::Right => {
                let other = match old {
                    OldFollowerBound::Absent => 0.0,
                    OldFollowerBound::Bounded {
                        now_mps2,
                        after_max_mps2,
                    } => after_max_mps2 - now_mps2,
                    OldFollowerBound::Unbounded => return false,
                };
                (other, bias)
            }
        };
        let bound = own + p.politeness * other + bias - p.threshold_mps2;
        bound < -PRUNE_MARGIN_MPS2
    }

    /// Whether a discretionary change in `dir` surely has no positive incentive, once the own
    /// accelerations of `acc` are known and before any follower's is: MOBIL's incentive with
    /// the follower term at its upper bound (left: the new follower's `min(now, after) − now`
    /// is at most 0; right: the old follower's after-change acceleration is at most its
    /// [`Self::follower_accel_bound`]). `old`: [`Self::old_follower_bound`]; `bias`: the
    /// vehicle's keep-right bias \[m/s²\].
    pub(super) fn surely_no_incentive_after(
        &self,
        acc: &LaneChangeAccels,
        dir: Direction,
        old: OldFollowerBound,
        bias: f64,
    ) -> bool {
        let p = &self.params.mobil;
        if p.politeness < 0.0 {
            return false;
        }
        let mut bound = LaneChangeAccels {
            own_now: acc.own_now,
            own_after: acc.own_after,
            ..Default::default()
        };
        if dir == Direction::Right {
            match old {
                OldFollowerBound::Absent => {}
                OldFollowerBound::Bounded {
                    now_mps2,
                    after_max_mps2,
                } => {
                    bound.old_follower_now = now_mps2;
                    bound.old_follower_after = after_max_mps2;
                }
                OldFollowerBound::Unbounded => return false,
            }
        }
        mobil::incentive(p, &bound, dir, bias) < -PRUNE_MARGIN_MPS2
    }
}

impl World {
    /// Whether a change in `dir` with the own accelerations of `acc` known (and no follower's)
    /// is surely not taken: unsafe for the vehicle itself (`mobil::is_own_safe` false, also
    /// when `mandatory`; tested as `own_after < −b_safe` so that a NaN rejects nothing here —
    /// the full decision's `mobil::is_safe` rejects it later) or, discretionary,
    /// [`Self::surely_no_incentive_after`].
    ///
    /// Exact also with `acc.own_after` any upper bound `u` of the true own acceleration `a`
    /// after the change, such as the acceleration behind the target lane's leader alone
    /// (`a` = that `min` the lane end and the signal, `World::with_obstacles`): `f64::min` with
    /// a non-NaN first operand never exceeds it, so `a ≤ u`; `u < −b_safe` gives `a < −b_safe`;
    /// and every operation of `mobil::incentive` (subtraction of `own_now`, additions of the
    /// fixed terms) rounds monotonically, so the incentive's bound at `a` is at most the one at
    /// `u`, below −[`PRUNE_MARGIN_MPS2`] when that is. A NaN `u` rejects nothing (both tests
    /// are false; `follow_accel` never returns one anyway, its last operation being a `max`). Tested against the full decision on the states of many runs
    /// (`tests::shortcuts_give_the_full_decision`).
    #[inline(always)]
    pub(super) fn surely_rejected_after(
        &self,
        acc: &LaneChangeAccels,
        dir: Direction,
        old: OldFollowerBound,
        bias: f64,
        mandatory: bool,
    ) -> bool {
        acc.own_after < -self.params.mobil.safe_decel_mps2
            || (!mandatory && self.surely_no_incentive_after(acc, dir, old, bias))
    }
}

/// The old follower's side of a change to the right, for the bounds above.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum OldFollowerBound {
    /// No old follower: its term is 0.
    Absent,
    /// Its acceleration now and the largest it can have after the change \[m/s²\].
    Bounded {
        /// Acceleration now \[m/s²\].
        now_mps2: f64,
        /// Upper bound of the acceleration after the change \[m/s²\].
        after_max_mps2: f64,
    },
    /// No cheap bound (a scripted follower): nothing to the right may be skipped.
    Unbounded,
}
