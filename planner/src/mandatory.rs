//! Mandatory yield: what Eco-Cruise in the current lane must respect while a mandatory lane
//! change (`D_NAV ≤ D_Thr`, see [`crate::lane_selection::select_mandatory`]) is refused by the
//! space checker. The paper requires that navigation is never overturned, so instead of driving
//! on past the deadline in a lane the route leaves, the ego
//!
//! 1. **stops before the deadline if no gap comes**: a virtual stop point
//!    [`virtual_stop_gap_m`] `= D_NAV − stop_margin · n` in the current lane, `n` the lanes
//!    still to cross ([`lanes_to_cross`]), treated as a red stop line (spacing
//!    `s0 + v²/(2·b_stop)`, see [`crate::feasibility::required_gap_m`]): each lane still to
//!    cross keeps `stop_margin` of its own before the deadline, so that after one change the
//!    next one has room (lanes that all end at the deadline). The stop point also holds while
//!    a change out of the lane is under way or aborting ([`crate::pipeline`]), so that an abort
//!    never carries the ego past it;
//! 2. **drops behind the vehicle that blocks the gap** (the target lane's lead inside the box,
//!    or a rear vehicle alongside that is not slower than the ego): a virtual lead
//!    [`yield_lead`] at exactly the vehicle spacing `s0 + τ·v_ego` ahead that brakes at
//!    `yield_decel` while the ego is faster than the yield speed
//!    [`yield_speed_mps`] `= v_blocker − margin` and then moves at it. It is feasible from the
//!    ego's state (no initial gap deficit, so no hard braking) and makes the ego slow at about
//!    `yield_decel` to `margin` below the blocker, so that the target lane's traffic (and its
//!    gaps) pass the ego at `margin`; once the box behind a blocker is clear the space checker
//!    passes, the change starts and the constraints vanish.
//!
//! Both only exist while the change is blocked; with a free target lane nothing changes.
//! Pure functions of the observation: no state.

use crate::feasibility::{LeadPrediction, LeadSource, min_gap_m};
use crate::observation::{EgoState, LaneObservation, NavigationGoal};
use crate::params::{FollowingParams, MandatoryParams};
use crate::space_checker::SpaceCheckFailure;

/// The constraints of one tick of a blocked mandatory change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MandatoryYield {
    /// The lane the change goes to.
    pub target: usize,
    /// Why the space checker refused it.
    pub failure: SpaceCheckFailure,
    /// The virtual stop point before the deadline, as a stopped lead.
    pub stop: LeadPrediction,
    /// Speed of the target-lane vehicle the ego drops behind [m/s], if one is yielded to.
    pub blocker_v_mps: Option<f64>,
    /// The virtual lead that makes the ego drop behind it.
    pub yield_lead: Option<LeadPrediction>,
}

impl MandatoryYield {
    /// The extra leads of the current lane (stop point, then the yield lead).
    pub fn leads(&self) -> impl Iterator<Item = LeadPrediction> {
        std::iter::once(self.stop).chain(self.yield_lead)
    }
}

/// Lanes [-] between `lane` and the route's lane `navigation.lane` (0: already in it).
pub fn lanes_to_cross(lane: usize, navigation: &NavigationGoal) -> usize {
    lane.abs_diff(navigation.lane)
}

/// Gap [m] from the ego's front bumper to the virtual stop point of an ego with `lanes` lanes
/// still to cross: `max(D_NAV − margin · lanes, 0)`.
pub fn virtual_stop_gap_m(nav_distance_m: f64, stop_margin_m: f64, lanes: usize) -> f64 {
    (nav_distance_m - stop_margin_m * lanes as f64).max(0.0)
}

/// The virtual stop point of an ego in `lane` as a stopped lead (spaced like a red stop line).
pub fn stop_point(
    lane: usize,
    navigation: &NavigationGoal,
    params: &MandatoryParams,
) -> LeadPrediction {
    LeadPrediction::stopped(
        virtual_stop_gap_m(
            navigation.distance_m,
            params.stop_margin_m,
            lanes_to_cross(lane, navigation),
        ),
        LeadSource::StopLine,
    )
}

/// Speed [m/s] of the target-lane vehicle to drop behind: the lead when it is inside the
/// box, a rear vehicle alongside (negative gap) that is at least as fast as the ego when the rear
/// side fails (a slower one falls back by itself). `None`: nothing to yield to (closed lane,
/// a rear vehicle behind the ego, which passes or falls back on its own).
pub fn blocker_speed_mps(
    ego: &EgoState,
    target: &LaneObservation,
    failure: &SpaceCheckFailure,
) -> Option<f64> {
    match failure {
        SpaceCheckFailure::NotEnterable => None,
        SpaceCheckFailure::LeadInBox { .. } => target.lead.map(|l| l.v_mps),
        SpaceCheckFailure::RearInBox { .. } | SpaceCheckFailure::FollowerBraking { .. } => target
            .rear
            .filter(|r| r.gap_m < 0.0 && r.v_mps >= ego.v_mps)
            .map(|r| r.v_mps),
    }
}

/// Speed [m/s] the ego drops back at behind a blocker at `blocker_v_mps`:
/// `max(v_blocker − margin, 0)`, so that the target lane's gaps pass the ego at `margin`.
pub fn yield_speed_mps(blocker_v_mps: f64, margin_mps: f64) -> f64 {
    (blocker_v_mps - margin_mps).max(0.0)
}

/// The virtual lead the ego follows to drop behind a blocker: at the vehicle spacing
/// `s0 + τ·v_ego` ahead; above the yield speed `v_y` it moves at the ego's speed braking at
/// `yield_decel_mps2`, at or below `v_y` it moves at `v_y` (the ego may not speed up past it).
pub fn yield_lead(
    ego_v_mps: f64,
    yield_speed_mps: f64,
    yield_decel_mps2: f64,
    following: &FollowingParams,
) -> LeadPrediction {
    let (v_mps, a_mps2) = if ego_v_mps > yield_speed_mps {
        (ego_v_mps, -yield_decel_mps2)
    } else {
        (yield_speed_mps, 0.0)
    };
    LeadPrediction {
        gap0_m: min_gap_m(ego_v_mps, following),
        v_mps,
        a_mps2,
        source: LeadSource::Vehicle,
    }
}

/// The constraints for a mandatory change to `target` that the space checker refused with
/// `failure`; `None` when the concept is switched off (`params.enabled = false`).
pub fn mandatory_yield(
    ego: &EgoState,
    navigation: &NavigationGoal,
    target: usize,
    target_lane: Option<&LaneObservation>,
    failure: SpaceCheckFailure,
    following: &FollowingParams,
    params: &MandatoryParams,
) -> Option<MandatoryYield> {
    if !params.enabled {
        return None;
    }
    let stop = stop_point(ego.lane, navigation, params);
    let blocker_v_mps = target_lane.and_then(|l| blocker_speed_mps(ego, l, &failure));
    let yield_lead = blocker_v_mps.map(|v_b| {
        let v_y = yield_speed_mps(v_b, params.yield_speed_margin_mps);
        yield_lead(ego.v_mps, v_y, params.yield_decel_mps2, following)
    });
    Some(MandatoryYield {
        target,
        failure,
        stop,
        blocker_v_mps,
        yield_lead,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feasibility::required_gap_m;
    use crate::observation::VehicleObservation;

    fn ego(v: f64) -> EgoState {
        EgoState {
            s_m: 0.0,
            v_mps: v,
            a_mps2: 0.0,
            lane: 1,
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

    #[test]
    fn stop_point_is_the_deadline_minus_the_margin_per_lane_never_behind() {
        assert_eq!(virtual_stop_gap_m(300.0, 10.0, 1), 290.0);
        assert_eq!(virtual_stop_gap_m(300.0, 10.0, 2), 280.0);
        assert_eq!(virtual_stop_gap_m(5.0, 10.0, 1), 0.0);
        let nav = NavigationGoal {
            distance_m: 300.0,
            lane: 0,
        };
        let p = MandatoryParams::default();
        assert_eq!(lanes_to_cross(2, &nav), 2);
        assert_eq!(
            stop_point(2, &nav, &p).gap0_m,
            300.0 - 2.0 * p.stop_margin_m
        );
        assert_eq!(stop_point(1, &nav, &p).gap0_m, 300.0 - p.stop_margin_m);
        assert_eq!(stop_point(2, &nav, &p).source, LeadSource::StopLine);
    }

    #[test]
    fn yield_lead_starts_without_deficit_brakes_to_the_yield_speed_then_holds_it() {
        let f = FollowingParams::default();
        assert_eq!(yield_speed_mps(30.0, 5.0), 25.0);
        assert_eq!(yield_speed_mps(2.0, 5.0), 0.0);
        let l = yield_lead(30.0, 25.0, 1.5, &f);
        assert_eq!(l.gap0_m, required_gap_m(&l, 30.0, &f));
        assert_eq!((l.v_mps, l.a_mps2), (30.0, -1.5));
        let l = yield_lead(20.0, 25.0, 1.5, &f);
        assert_eq!((l.v_mps, l.a_mps2), (25.0, 0.0));
    }

    #[test]
    fn yields_to_the_lead_in_the_box_and_to_a_fast_rear_alongside_only() {
        let lead = LaneObservation {
            lead: veh(-1.0, 28.0),
            ..LaneObservation::EMPTY
        };
        let in_box = SpaceCheckFailure::LeadInBox {
            gap_m: -1.0,
            required_m: 47.0,
        };
        assert_eq!(blocker_speed_mps(&ego(30.0), &lead, &in_box), Some(28.0));
        let rear_fail = SpaceCheckFailure::RearInBox {
            gap_m: -2.0,
            required_m: 47.0,
        };
        let rear = |gap, v| LaneObservation {
            rear: veh(gap, v),
            ..LaneObservation::EMPTY
        };
        assert_eq!(
            blocker_speed_mps(&ego(30.0), &rear(-2.0, 30.0), &rear_fail),
            Some(30.0)
        );
        assert_eq!(
            blocker_speed_mps(&ego(30.0), &rear(-2.0, 25.0), &rear_fail),
            None
        );
        assert_eq!(
            blocker_speed_mps(&ego(30.0), &rear(10.0, 35.0), &rear_fail),
            None
        );
        assert_eq!(
            blocker_speed_mps(&ego(30.0), &lead, &SpaceCheckFailure::NotEnterable),
            None
        );
    }

    #[test]
    fn switched_off_gives_nothing() {
        let nav = NavigationGoal {
            distance_m: 400.0,
            lane: 0,
        };
        let p = MandatoryParams {
            enabled: false,
            ..MandatoryParams::default()
        };
        let f = FollowingParams::default();
        let fail = SpaceCheckFailure::NotEnterable;
        assert!(mandatory_yield(&ego(30.0), &nav, 0, None, fail, &f, &p).is_none());
        let y = mandatory_yield(
            &ego(30.0),
            &nav,
            0,
            None,
            fail,
            &f,
            &MandatoryParams::default(),
        )
        .unwrap();
        assert_eq!(
            y.stop.gap0_m,
            400.0 - MandatoryParams::default().stop_margin_m
        );
        assert_eq!(y.stop.source, LeadSource::StopLine);
        assert!(y.yield_lead.is_none());
        assert_eq!(y.leads().count(), 1);
    }
}
