//! The space checker (Sec. IV-C and Fig. 3 of the paper): before and during the first half of a
//! lane change, the target lane must have room for the ego.
//!
//! 1. **Box**: from the ego's rear minus `s0 + τ·v_rear` to its front plus `s0 + τ·v_ego` the
//!    target lane must be empty, i.e. the new follower's gap `≥ s0 + τ·v_rear` and the new
//!    lead's gap `≥ s0 + τ·v_ego`.
//! 2. **New follower's braking**: the follower, now behind the ego, must not need to brake
//!    harder than `b_safe`. Its reaction is predicted with **IDM** (Treiber & Kesting), the
//!    model the simulated traffic uses, as MOBIL does (Kesting, Treiber & Helbing 2007): the
//!    check is `a_IDM(v_rear, Δv = v_rear − v_ego, gap) ≥ −b_safe`, with the follower's IDM
//!    parameters from [`SpaceCheckerParams`] and its desired speed the speed limit (or its own
//!    speed if higher).

use crate::feasibility::min_gap_m;
use crate::observation::{EgoState, LaneObservation};
use crate::params::{FollowingParams, SpaceCheckerParams};
use serde::{Deserialize, Serialize};

/// Why a target lane has no room.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum SpaceCheckFailure {
    /// The lane may not be entered here.
    NotEnterable,
    /// A vehicle ahead inside the box.
    LeadInBox {
        /// Its gap [m].
        gap_m: f64,
        /// The box's front margin `s0 + τ·v_ego` [m].
        required_m: f64,
    },
    /// A vehicle behind inside the box.
    RearInBox {
        /// Its gap [m].
        gap_m: f64,
        /// The box's rear margin `s0 + τ·v_rear` [m].
        required_m: f64,
    },
    /// The new follower would brake harder than `b_safe`.
    FollowerBraking {
        /// Its predicted IDM acceleration [m/s²].
        accel_mps2: f64,
        /// `−b_safe` [m/s²].
        limit_mps2: f64,
    },
}

/// IDM acceleration [m/s²] of a follower at speed `v` [m/s] behind a leader at `v_lead` [m/s]
/// with bumper gap `gap` [m]: `a·[1 − (v/v0)^δ − (s*/s)²]`, `s* = s0 + v·T + v·Δv/(2√(a·b))`.
pub fn idm_accel_mps2(
    v_mps: f64,
    v_lead_mps: f64,
    gap_m: f64,
    desired_speed_mps: f64,
    following: &FollowingParams,
    p: &SpaceCheckerParams,
) -> f64 {
    let a = p.follower_max_accel_mps2;
    let b = p.follower_comfortable_decel_mps2;
    let s_star = following.standstill_gap_m
        + (v_mps * following.time_headway_s
            + v_mps * (v_mps - v_lead_mps) / (2.0 * (a * b).sqrt()))
        .max(0.0);
    let s = gap_m.max(0.01);
    a * (1.0
        - (v_mps / desired_speed_mps.max(0.1)).powf(p.follower_exponent)
        - (s_star / s).powi(2))
}

/// Runs the space checker on the target lane; `Ok(())` if the ego may move in.
pub fn check_space(
    ego: &EgoState,
    target: &LaneObservation,
    speed_limit_mps: f64,
    following: &FollowingParams,
    params: &SpaceCheckerParams,
) -> Result<(), SpaceCheckFailure> {
    if !target.enterable {
        return Err(SpaceCheckFailure::NotEnterable);
    }
    if let Some(lead) = target.lead {
        let required_m = min_gap_m(ego.v_mps, following);
        if lead.gap_m < required_m {
            return Err(SpaceCheckFailure::LeadInBox {
                gap_m: lead.gap_m,
                required_m,
            });
        }
    }
    if let Some(rear) = target.rear {
        let required_m = min_gap_m(rear.v_mps, following);
        if rear.gap_m < required_m {
            return Err(SpaceCheckFailure::RearInBox {
                gap_m: rear.gap_m,
                required_m,
            });
        }
        // Desired speed at least the follower's own: a follower already above the limit would
        // slow down anyway, which is not the ego's doing.
        let desired = speed_limit_mps.max(rear.v_mps);
        let accel_mps2 = idm_accel_mps2(
            rear.v_mps, ego.v_mps, rear.gap_m, desired, following, params,
        );
        if accel_mps2 < -params.safe_decel_mps2 {
            return Err(SpaceCheckFailure::FollowerBraking {
                accel_mps2,
                limit_mps2: -params.safe_decel_mps2,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observation::VehicleObservation;

    fn ego(v: f64) -> EgoState {
        EgoState {
            s_m: 0.0,
            v_mps: v,
            a_mps2: 0.0,
            lane: 0,
            length_m: 4.9,
        }
    }

    fn veh(gap: f64, v: f64) -> Option<VehicleObservation> {
        Some(VehicleObservation {
            gap_m: gap,
            v_mps: v,
            a_mps2: 0.0,
            length_m: 4.5,
        })
    }

    fn check(lane: LaneObservation, v_ego: f64) -> Result<(), SpaceCheckFailure> {
        check_space(
            &ego(v_ego),
            &lane,
            31.0,
            &FollowingParams::default(),
            &SpaceCheckerParams::default(),
        )
    }

    #[test]
    fn empty_lane_passes_and_closed_lane_fails() {
        assert_eq!(check(LaneObservation::EMPTY, 30.0), Ok(()));
        let closed = LaneObservation {
            enterable: false,
            ..LaneObservation::EMPTY
        };
        assert_eq!(check(closed, 30.0), Err(SpaceCheckFailure::NotEnterable));
    }

    #[test]
    fn box_edges_scale_with_speed() {
        // Front margin at 30 m/s: 2 + 45 = 47 m.
        let lane = |g| LaneObservation {
            lead: veh(g, 30.0),
            ..LaneObservation::EMPTY
        };
        assert!(matches!(
            check(lane(46.0), 30.0),
            Err(SpaceCheckFailure::LeadInBox { .. })
        ));
        assert_eq!(check(lane(48.0), 30.0), Ok(()));
        assert_eq!(check(lane(46.0), 20.0), Ok(()));
        // Rear margin with the rear at 20 m/s: 32 m.
        let lane = |g| LaneObservation {
            rear: veh(g, 20.0),
            ..LaneObservation::EMPTY
        };
        assert!(matches!(
            check(lane(31.0), 30.0),
            Err(SpaceCheckFailure::RearInBox { .. })
        ));
        assert_eq!(check(lane(33.0), 30.0), Ok(()));
    }

    #[test]
    fn fast_follower_outside_the_box_can_still_fail() {
        // Follower at 40 m/s, 70 m back (box needs 62 m), ego at 20 m/s: closing at 20 m/s.
        let lane = LaneObservation {
            rear: veh(70.0, 40.0),
            ..LaneObservation::EMPTY
        };
        assert!(matches!(
            check(lane, 20.0),
            Err(SpaceCheckFailure::FollowerBraking { .. })
        ));
        // Same follower behind a faster ego: fine.
        assert_eq!(check(lane, 38.0), Ok(()));
    }
}
