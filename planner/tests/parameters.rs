//! One test per exposed MultiCruise parameter, showing how it changes behaviour.

mod common;

use common::*;
use multicruise_planner::observation::LaneObservation;
use multicruise_planner::testing::{car, empty_road, kmh};
use multicruise_planner::{DecisionReason, Planner};

#[test]
fn penalty_scale_s_sets_how_long_a_change_blocks_the_next() {
    for (s, blocked) in [(0.0, false), (1.0, true), (100.0, true)] {
        let mut p = multicruise_with(|p| p.lane_selection.penalty_scale_g_s2_per_m = s);
        let t_done = complete_change_0_to_1(&mut p, 100.0);
        // Half a second after the change: P = s·31 g/0.5 s (62 g at s = 1, more than the
        // ≈35 g gain of leaving this lane; at 1 s it is 31 g, which no longer blocks since
        // the keep-right preference is ≈1.6 g here instead of a fixed 3 g).
        let d = p.plan(&middle_lane_left_free(t_done + 0.5));
        assert_eq!(
            started(&d).is_none(),
            blocked,
            "s = {s}: {}",
            d.explanation.reason_text
        );
    }
    // With a large s, even 30 s later (P = 100·31/30 ≈ 100 g).
    let mut p = multicruise_with(|p| p.lane_selection.penalty_scale_g_s2_per_m = 100.0);
    let t_done = complete_change_0_to_1(&mut p, 100.0);
    let d = p.plan(&middle_lane_left_free(t_done + 30.0));
    assert!(
        matches!(d.explanation.reason, DecisionReason::PenaltyBlocks { .. }),
        "{:?}",
        d.explanation.reason
    );
}

#[test]
fn cost_threshold_c_thr_gates_discretionary_changes() {
    let obs = slow_lead(0, 90.0, 100.0);
    assert!(started(&multicruise().plan(&obs)).is_some());
    let d = multicruise_with(|p| p.lane_selection.cost_threshold_g = 1000.0).plan(&obs);
    assert_eq!(started(&d), None);
    assert!(matches!(
        d.explanation.reason,
        DecisionReason::BelowCostThreshold { .. }
    ));
}

#[test]
fn nav_threshold_d_thr_switches_discretionary_logic_off() {
    let obs = with_navigation(slow_lead(0, 90.0, 100.0), 500.0, 0);
    assert_eq!(
        started(&multicruise().plan(&obs)),
        None,
        "500 m < D_Thr = 800 m"
    );
    let d = multicruise_with(|p| p.lane_selection.nav_threshold_m = 300.0).plan(&obs);
    assert_eq!(started(&d), Some((0, 1, false)), "500 m > D_Thr = 300 m");
}

#[test]
fn keep_right_preference_returns_the_ego_to_the_right() {
    // Free road, ego in the middle lane: it moves right only with a keep-right preference.
    let obs = empty_road(3, 1, kmh(LIMIT_KMH), kmh(LIMIT_KMH));
    let d = multicruise().plan(&obs);
    assert_eq!(
        started(&d),
        Some((1, 0, false)),
        "{}",
        d.explanation.reason_text
    );
    let d = multicruise_with(|p| {
        p.lane_selection.keep_right_g = 0.0;
        p.lane_selection.keep_right_fraction = 0.0;
    })
    .plan(&obs);
    assert_eq!(started(&d), None, "{}", d.explanation.reason_text);
    // And a large preference makes the ego stay right behind a lead it would otherwise pass.
    let obs = slow_lead(0, 90.0, 100.0);
    assert!(started(&multicruise().plan(&obs)).is_some());
    let d = multicruise_with(|p| p.lane_selection.keep_right_g = 100.0).plan(&obs);
    assert_eq!(started(&d), None, "{}", d.explanation.reason_text);
}

#[test]
fn hysteresis_margin_ignores_small_gains() {
    // A lead only slightly slower: a small gain from the left lane (keep-right off to isolate).
    let mut obs = empty_road(3, 0, kmh(LIMIT_KMH), kmh(LIMIT_KMH));
    obs.current_lane.lead = car(70.0, kmh(95.0));
    obs.left_lane = Some(LaneObservation::EMPTY);
    let free = |h: f64| {
        multicruise_with(|p| {
            p.lane_selection.keep_right_g = 0.0;
            p.lane_selection.keep_right_fraction = 0.0;
            p.lane_selection.hysteresis_g = h;
        })
        .plan(&obs)
    };
    let d = free(0.0);
    let DecisionReason::DiscretionaryChange {
        gain_g: Some(gain), ..
    } = d.explanation.reason
    else {
        panic!("{:?}", d.explanation.reason)
    };
    assert!(gain > 0.0);
    let d = free(gain + 0.1);
    assert_eq!(started(&d), None);
    assert!(
        matches!(
            d.explanation.reason,
            DecisionReason::WithinHysteresis { .. }
        ),
        "{:?}",
        d.explanation.reason
    );
}
