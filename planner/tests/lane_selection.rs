//! MultiCruise's lane decisions on scripted observations (no simulator).

mod common;

use common::*;
use multicruise_planner::observation::LaneObservation;
use multicruise_planner::space_checker::SpaceCheckFailure;
use multicruise_planner::testing::{car, kmh};
use multicruise_planner::{DecisionReason, Planner};

#[test]
fn slower_lead_and_free_left_lane_multicruise_changes_baseline_stays() {
    let obs = slow_lead(0, 90.0, 100.0);
    let d = multicruise().plan(&obs);
    assert_eq!(
        started(&d),
        Some((0, 1, false)),
        "{}",
        d.explanation.reason_text
    );
    assert!(matches!(
        d.explanation.reason,
        DecisionReason::DiscretionaryChange { target: 1, .. }
    ));
    let d = baseline().plan(&obs);
    assert_eq!(started(&d), None);
    assert_eq!(d.explanation.reason, DecisionReason::LaneFollowing);
    assert_eq!(
        d.explanation.lanes.len(),
        1,
        "the baseline evaluates its own lane only"
    );
}

#[test]
fn penalty_blocks_a_change_right_after_one_but_not_a_while_later() {
    let mut p = multicruise();
    let t_done = complete_change_0_to_1(&mut p, 100.0);
    // Half a second later (P ≈ 62 g), the same kind of situation again, now in lane 1.
    let d = p.plan(&middle_lane_left_free(t_done + 0.5));
    assert_eq!(started(&d), None, "{}", d.explanation.reason_text);
    assert!(
        matches!(
            d.explanation.reason,
            DecisionReason::PenaltyBlocks { target: 2, .. }
        ),
        "{:?}",
        d.explanation.reason
    );
    let left = d.explanation.lanes.iter().find(|l| l.lane == 2).unwrap();
    assert!(left.penalty_g > 0.0);
    // Thirty seconds later the same situation leads to the change.
    let d = p.plan(&middle_lane_left_free(t_done + 30.0));
    assert_eq!(
        started(&d),
        Some((1, 2, false)),
        "{}",
        d.explanation.reason_text
    );
}

#[test]
fn occupied_box_blocks_the_change_whatever_the_costs() {
    let rear_in_box = LaneObservation {
        rear: car(10.0, kmh(112.0)),
        ..LaneObservation::EMPTY
    };
    let lead_in_box = LaneObservation {
        lead: car(20.0, kmh(112.0)),
        ..LaneObservation::EMPTY
    };
    let alongside = LaneObservation {
        lead: car(-2.0, kmh(112.0)),
        ..LaneObservation::EMPTY
    };
    for (left, want) in [
        (rear_in_box, "rear"),
        (lead_in_box, "lead"),
        (alongside, "lead"),
    ] {
        let mut obs = slow_lead(0, 60.0, 100.0);
        obs.left_lane = Some(left);
        let d = multicruise().plan(&obs);
        assert_eq!(started(&d), None, "{want}: {}", d.explanation.reason_text);
        let ok = match (&d.explanation.reason, want) {
            (
                DecisionReason::SpaceCheckFailed {
                    failure: SpaceCheckFailure::RearInBox { .. },
                    ..
                },
                "rear",
            ) => true,
            (
                DecisionReason::SpaceCheckFailed {
                    failure: SpaceCheckFailure::LeadInBox { .. },
                    ..
                },
                "lead",
            ) => true,
            // A lead in the box also makes the lane's own plan infeasible or costly.
            (DecisionReason::CurrentLaneCheapest | DecisionReason::NoFeasibleLane, "lead") => true,
            _ => false,
        };
        assert!(ok, "{want}: {:?}", d.explanation.reason);
    }
}

#[test]
fn follower_that_would_brake_harder_than_b_safe_blocks_the_change() {
    // A car closing at 45 m/s, 80 m behind: outside the box (s0 + τ·v = 69.5 m) but it would
    // have to brake at more than 4 m/s².
    let mut obs = slow_lead(0, 60.0, 100.0);
    obs.left_lane = Some(LaneObservation {
        rear: car(80.0, 45.0),
        ..LaneObservation::EMPTY
    });
    let d = multicruise().plan(&obs);
    assert_eq!(started(&d), None);
    assert!(
        matches!(
            d.explanation.reason,
            DecisionReason::SpaceCheckFailed {
                target: 1,
                failure: SpaceCheckFailure::FollowerBraking { .. }
            }
        ),
        "{:?}",
        d.explanation.reason
    );
    // The same car at the ego's speed: fine.
    obs.left_lane = Some(LaneObservation {
        rear: car(80.0, kmh(112.0)),
        ..LaneObservation::EMPTY
    });
    assert!(started(&multicruise().plan(&obs)).is_some());
}

#[test]
fn below_d_thr_no_discretionary_change_but_the_mandatory_one() {
    // Behind a slow lead, route needs lane 0 within 500 m: stay.
    let d = multicruise().plan(&with_navigation(slow_lead(0, 90.0, 100.0), 500.0, 0));
    assert_eq!(started(&d), None);
    assert!(matches!(
        d.explanation.reason,
        DecisionReason::NavigationHold { .. }
    ));
    // Same, 900 m from the deadline: the discretionary change happens.
    let d = multicruise().plan(&with_navigation(slow_lead(0, 90.0, 100.0), 900.0, 0));
    assert_eq!(started(&d), Some((0, 1, false)));
    // In lane 2 with the exit in lane 0 at 600 m: mandatory change to lane 1, even though
    // lane 2 is free and cheapest — for both protocols.
    let mut obs = multicruise_planner::testing::empty_road(3, 2, kmh(LIMIT_KMH), kmh(LIMIT_KMH));
    obs = with_navigation(obs, 600.0, 0);
    let d = multicruise().plan(&obs);
    assert_eq!(
        started(&d),
        Some((2, 1, true)),
        "{}",
        d.explanation.reason_text
    );
    assert!(matches!(
        d.explanation.reason,
        DecisionReason::MandatoryChange { target: 1, .. }
    ));
    assert_eq!(started(&baseline().plan(&obs)), Some((2, 1, true)));
    // The mandatory change keeps the safety rules.
    obs.right_lane = Some(LaneObservation {
        rear: car(5.0, kmh(112.0)),
        ..LaneObservation::EMPTY
    });
    let d = multicruise().plan(&obs);
    assert_eq!(started(&d), None);
    // Blocked: the current lane gets a stop point before the deadline; the rear car behind the
    // ego (not alongside) passes or falls back by itself, so nothing is yielded to.
    assert!(
        matches!(
            d.explanation.reason,
            DecisionReason::MandatoryYield {
                target: 1,
                yield_to_mps: None,
                ..
            }
        ),
        "{:?}",
        d.explanation.reason
    );
    let d = multicruise_with(|p| p.mandatory.enabled = false).plan(&obs);
    assert!(matches!(
        d.explanation.reason,
        DecisionReason::MandatoryBlocked { target: 1, .. }
    ));
}

#[test]
fn abort_when_the_target_fills_during_the_first_half() {
    let mut p = multicruise();
    let d = p.plan(&slow_lead(0, 90.0, 100.0));
    assert!(started(&d).is_some());
    // 1 s in, a car cuts into the box in the target lane.
    let mut obs = slow_lead(0, 80.0, 101.0);
    obs.left_lane = Some(LaneObservation {
        lead: car(5.0, kmh(100.0)),
        ..LaneObservation::EMPTY
    });
    let d = p.plan(&obs);
    assert!(
        d.events
            .iter()
            .any(|e| matches!(e, multicruise_planner::LaneChangeEvent::Aborted { .. })),
        "{:?}",
        d.explanation.reason
    );
    assert!(matches!(
        d.lane_change,
        multicruise_planner::LaneChangeState::Aborting { origin: 0, .. }
    ));
}

/// Map A's highway (105 km/h): the ego follows a lead 3 m/s below the limit at its time gap,
/// the left lane is free.
fn following_a_lead_3_mps_below_the_limit() -> multicruise_planner::Observation {
    let limit = kmh(105.0);
    let v = limit - 3.0;
    let mut o = multicruise_planner::testing::empty_road(3, 0, v, limit);
    o.time_s = 100.0;
    o.current_lane.lead = car(2.0 + 1.5 * v, v);
    o
}

/// Issue 9 (b): the keep-right preference, sized by the free-lane cruise cost, does not block
/// passing a lane running 3 m/s (≈10 %) below the limit; the earlier fixed 3 g did.
#[test]
fn keep_right_does_not_block_passing_a_clearly_slower_lane() {
    let obs = following_a_lead_3_mps_below_the_limit();
    let d = multicruise().plan(&obs);
    let left = d.explanation.lanes.iter().find(|l| l.lane == 1).unwrap();
    for l in &d.explanation.lanes {
        eprintln!(
            "lane {} Γ {:?} C {:?}",
            l.lane,
            l.gamma.map(|g| g.total_g),
            l.cost_g
        );
    }
    eprintln!(
        "{} (k_r = {:.2} g)",
        d.explanation.reason_text, left.keep_right_g
    );
    assert_eq!(
        started(&d),
        Some((0, 1, false)),
        "{}",
        d.explanation.reason_text
    );
    assert!(left.keep_right_g > 0.5, "{}", left.keep_right_g);
    let fixed = multicruise_with(|p| {
        p.lane_selection.keep_right_g = 3.0;
        p.lane_selection.keep_right_fraction = 0.0;
    })
    .plan(&obs);
    eprintln!("fixed 3 g: {}", fixed.explanation.reason_text);
    assert_eq!(started(&fixed), None, "{}", fixed.explanation.reason_text);
}

/// Issue 9 (d): on an arterial the same situation is no reason to change lanes, unless
/// `discretionary_on_arterials`; mandatory changes still happen there.
#[test]
fn discretionary_changes_on_highways_only_unless_allowed() {
    use multicruise_planner::observation::RoadKind;
    for kind in [RoadKind::Arterial, RoadKind::Ramp] {
        let mut obs = slow_lead(0, 90.0, 100.0);
        obs.road_kind = kind;
        let d = multicruise().plan(&obs);
        assert_eq!(started(&d), None, "{}", d.explanation.reason_text);
        assert_eq!(
            d.explanation.reason,
            DecisionReason::NotOnHighway { road_kind: kind }
        );
        let d = multicruise_with(|p| p.lane_selection.discretionary_on_arterials = true).plan(&obs);
        assert_eq!(
            started(&d),
            Some((0, 1, false)),
            "{}",
            d.explanation.reason_text
        );
        // A mandatory change toward the route's lane is not affected.
        let mut nav = with_navigation(slow_lead(1, 90.0, 100.0), 500.0, 0);
        nav.road_kind = kind;
        let d = multicruise().plan(&nav);
        assert_eq!(
            started(&d),
            Some((1, 0, true)),
            "{}",
            d.explanation.reason_text
        );
    }
}
