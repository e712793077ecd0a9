//! Eco-Lane Selection: the decision-making policy of the paper (Algorithm 1, Eq. (1)):
//!
//! ```text
//! if D_NAV > D_Thr:
//!     C_LF = Γ_LF + P + k_r,  C_CF = Γ_CF,  C_RF = Γ_RF + P − k_r
//!     if C_CF > C_Thr:
//!         θ = argmin C            (enterable lanes with a feasible plan)
//!         change to θ if θ ≠ current and C_θ < C_CF − hysteresis
//! else:
//!     mandatory change one lane toward the route's lane (MultiCruise never overturns navigation)
//! ```
//! `k_r` is the keep-right preference (MOBIL's bias, symmetric), not in the paper: without it an
//! ego that overtook would never return right. It is sized against `Γ_free`, the cruise cost of
//! the horizon at the speed limit ([`keep_right_g`]), so that it never outweighs the gain of
//! leaving a clearly slower lane. The discretionary branch runs on highways only unless
//! `discretionary_on_arterials` ([`discretionary_on_road`]); the paper's setting. The space checker then decides whether the
//! change may start (see [`crate::space_checker`]); that step is the caller's, since it needs the
//! observation.

use crate::decision::DecisionReason;
use crate::observation::{LaneRole, NavigationGoal, RoadKind};
use crate::params::LaneSelectionParams;

/// One lane as lane selection sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneOption {
    /// Lane index.
    pub lane: usize,
    /// Where it lies.
    pub role: LaneRole,
    /// May be entered (always true for the current lane).
    pub enterable: bool,
    /// Γ [g] of the lane's best candidate, `None` if nothing is feasible.
    pub gamma_g: Option<f64>,
    /// Penalty `P` [g] (0 for the current lane).
    pub penalty_g: f64,
    /// Keep-right adjustment [g] (−k_r right, +k_r left, 0 current).
    pub keep_right_g: f64,
}

impl LaneOption {
    /// `C = Γ + P + keep-right` [g], `None` if infeasible or not enterable.
    pub fn cost_g(&self) -> Option<f64> {
        self.gamma_g
            .filter(|_| self.enterable)
            .map(|g| g + self.penalty_g + self.keep_right_g)
    }

    /// The cost without the penalty [g].
    fn cost_without_penalty_g(&self) -> Option<f64> {
        self.cost_g()
            .map(|c| c - self.penalty_g)
            .filter(|c| c.is_finite())
    }
}

/// The keep-right preference `k_r = keep_right_g + keep_right_fraction · Γ_free` [g], where
/// `free_cruise_g` is `Γ_free` [g] ([`crate::cost::free_cruise_g`]).
pub fn keep_right_g(params: &LaneSelectionParams, free_cruise_g: f64) -> f64 {
    params.keep_right_g + params.keep_right_fraction * free_cruise_g.max(0.0)
}

/// Keep-right adjustment [g] of a lane role (−k_r right, +k_r left, 0 current), with `Γ_free`
/// = `free_cruise_g` [g].
pub fn keep_right_adjustment_g(
    role: LaneRole,
    params: &LaneSelectionParams,
    free_cruise_g: f64,
) -> f64 {
    let k = keep_right_g(params, free_cruise_g);
    match role {
        LaneRole::Right => -k,
        LaneRole::Current => 0.0,
        LaneRole::Left => k,
    }
}

/// The hysteresis margin [g] a change toward a lane of this role must beat: `hysteresis_g`,
/// toward the right `hysteresis_right_g` (default 0: the keep-right preference alone decides,
/// a tie goes right).
/// Leaving needs `G > k_r + hysteresis + P`, returning `G < k_r − P` (`G` = how much more
/// the right lane costs without the preference): disjoint, so the ego does not weave, and a
/// small `k_r` neither blocks overtakes nor strands the ego in the left lane.
pub fn hysteresis_toward_g(role: LaneRole, params: &LaneSelectionParams) -> f64 {
    match role {
        LaneRole::Right => params.hysteresis_right_g,
        LaneRole::Current | LaneRole::Left => params.hysteresis_g,
    }
}

/// Whether discretionary changes may be considered on a road of this kind: on highways always,
/// elsewhere only with `discretionary_on_arterials`.
pub fn discretionary_on_road(road_kind: RoadKind, params: &LaneSelectionParams) -> bool {
    road_kind == RoadKind::Highway || params.discretionary_on_arterials
}

/// What lane selection wants.
#[derive(Debug, Clone, PartialEq)]
pub enum LaneIntent {
    /// Keep the lane, for this reason.
    Stay(DecisionReason),
    /// Change to `target` (if the space checker agrees).
    Change {
        /// Target lane.
        target: usize,
        /// Navigation-driven.
        mandatory: bool,
        /// The reason to report if it starts.
        reason: DecisionReason,
    },
}

/// Whether the discretionary logic is on: `D_NAV > D_Thr` (or no navigation deadline).
pub fn discretionary_allowed(
    navigation: Option<&NavigationGoal>,
    params: &LaneSelectionParams,
) -> bool {
    navigation.is_none_or(|n| n.distance_m > params.nav_threshold_m)
}

/// Algorithm 1's discretionary branch over `current` and its adjacent `options`.
pub fn select_discretionary(
    current: &LaneOption,
    options: &[LaneOption],
    params: &LaneSelectionParams,
) -> LaneIntent {
    let c_cf = current.gamma_g.unwrap_or(f64::INFINITY);
    if c_cf <= params.cost_threshold_g {
        return LaneIntent::Stay(DecisionReason::BelowCostThreshold {
            current_cost_g: c_cf,
            threshold_g: params.cost_threshold_g,
        });
    }
    // argmin over the adjacent lanes; ties go to the right (keep right), deterministic.
    let order = |o: &LaneOption| match o.role {
        LaneRole::Right => 0,
        LaneRole::Current => 1,
        LaneRole::Left => 2,
    };
    let best = options
        .iter()
        .filter(|o| o.role != LaneRole::Current)
        .filter_map(|o| o.cost_g().map(|c| (c, o)))
        .min_by(|a, b| a.0.total_cmp(&b.0).then(order(a.1).cmp(&order(b.1))));
    let Some((c_theta, theta)) = best.filter(|(c, _)| *c < c_cf) else {
        // θ = current. Would a lane win without the penalty?
        let unpenalised = options
            .iter()
            .filter(|o| o.role != LaneRole::Current && o.penalty_g > 0.0)
            .filter_map(|o| o.cost_without_penalty_g().map(|c| (c, o)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((_, o)) =
            unpenalised.filter(|(c, o)| *c < c_cf - hysteresis_toward_g(o.role, params))
        {
            return LaneIntent::Stay(DecisionReason::PenaltyBlocks {
                target: o.lane,
                penalty_g: o.penalty_g,
            });
        }
        return LaneIntent::Stay(if current.gamma_g.is_some() {
            DecisionReason::CurrentLaneCheapest
        } else {
            DecisionReason::NoFeasibleLane
        });
    };
    let margin_g = hysteresis_toward_g(theta.role, params);
    if c_cf.is_finite() && c_theta >= c_cf - margin_g {
        // Penalty or hysteresis: report the penalty when it is what makes the difference.
        if theta.penalty_g > 0.0 && c_theta - theta.penalty_g < c_cf - margin_g {
            return LaneIntent::Stay(DecisionReason::PenaltyBlocks {
                target: theta.lane,
                penalty_g: theta.penalty_g,
            });
        }
        return LaneIntent::Stay(DecisionReason::WithinHysteresis {
            target: theta.lane,
            gain_g: c_cf - c_theta,
            margin_g,
        });
    }
    LaneIntent::Change {
        target: theta.lane,
        mandatory: false,
        reason: DecisionReason::DiscretionaryChange {
            target: theta.lane,
            gain_g: c_cf.is_finite().then_some(c_cf - c_theta),
        },
    }
}

/// The mandatory branch (`D_NAV ≤ D_Thr`): one lane toward the route's lane, or hold.
pub fn select_mandatory(current_lane: usize, navigation: &NavigationGoal) -> LaneIntent {
    use std::cmp::Ordering::*;
    let target = match navigation.lane.cmp(&current_lane) {
        Equal => {
            return LaneIntent::Stay(DecisionReason::NavigationHold {
                distance_m: navigation.distance_m,
            });
        }
        Greater => current_lane + 1,
        Less => current_lane - 1,
    };
    LaneIntent::Change {
        target,
        mandatory: true,
        reason: DecisionReason::MandatoryChange {
            target,
            distance_m: navigation.distance_m,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opt(lane: usize, role: LaneRole, gamma: Option<f64>, penalty: f64) -> LaneOption {
        // A fixed 3 g keep-right preference.
        let p = LaneSelectionParams {
            keep_right_g: 3.0,
            keep_right_fraction: 0.0,
            ..LaneSelectionParams::default()
        };
        LaneOption {
            lane,
            role,
            enterable: true,
            gamma_g: gamma,
            penalty_g: penalty,
            keep_right_g: keep_right_adjustment_g(role, &p, 10.0),
        }
    }

    #[test]
    fn picks_the_cheaper_lane_beyond_hysteresis() {
        let p = LaneSelectionParams::default();
        let cur = opt(0, LaneRole::Current, Some(20.0), 0.0);
        let left = opt(1, LaneRole::Left, Some(14.0), 0.0);
        assert!(matches!(
            select_discretionary(&cur, &[cur, left], &p),
            LaneIntent::Change { target: 1, .. }
        ));
        // 14 + 3 (keep right) = 17 vs 17.4: within the 0.5 g hysteresis.
        let cur = opt(0, LaneRole::Current, Some(17.4), 0.0);
        assert!(matches!(
            select_discretionary(&cur, &[cur, left], &p),
            LaneIntent::Stay(DecisionReason::WithinHysteresis { .. })
        ));
    }

    #[test]
    fn penalty_is_reported_when_it_blocks() {
        let p = LaneSelectionParams::default();
        let cur = opt(0, LaneRole::Current, Some(20.0), 0.0);
        let left = opt(1, LaneRole::Left, Some(14.0), 30.0);
        assert!(matches!(
            select_discretionary(&cur, &[cur, left], &p),
            LaneIntent::Stay(DecisionReason::PenaltyBlocks { target: 1, .. })
        ));
    }

    #[test]
    fn infeasible_current_lane_leaves_for_any_feasible_one() {
        let p = LaneSelectionParams::default();
        let cur = opt(1, LaneRole::Current, None, 0.0);
        let right = opt(0, LaneRole::Right, Some(50.0), 0.0);
        let left = LaneOption {
            enterable: false,
            ..opt(2, LaneRole::Left, Some(1.0), 0.0)
        };
        assert!(matches!(
            select_discretionary(&cur, &[right, cur, left], &p),
            LaneIntent::Change {
                target: 0,
                reason: DecisionReason::DiscretionaryChange { gain_g: None, .. },
                ..
            }
        ));
    }

    #[test]
    fn mandatory_moves_one_lane_toward_the_route() {
        let nav = NavigationGoal {
            distance_m: 500.0,
            lane: 0,
        };
        assert!(matches!(
            select_mandatory(2, &nav),
            LaneIntent::Change {
                target: 1,
                mandatory: true,
                ..
            }
        ));
        assert!(matches!(
            select_mandatory(0, &nav),
            LaneIntent::Stay(DecisionReason::NavigationHold { .. })
        ));
        let p = LaneSelectionParams::default();
        assert!(!discretionary_allowed(Some(&nav), &p));
        assert!(discretionary_allowed(None, &p));
    }

    #[test]
    fn keep_right_scales_with_the_free_cruise_cost() {
        let p = LaneSelectionParams::default();
        let f = p.keep_right_fraction;
        assert!(f > 0.0);
        assert_eq!(keep_right_g(&p, 10.0), f * 10.0);
        assert!((keep_right_g(&p, 5.0) - 0.5 * keep_right_g(&p, 10.0)).abs() < 1e-12);
        let fixed = LaneSelectionParams {
            keep_right_g: 3.0,
            keep_right_fraction: 0.0,
            ..p.clone()
        };
        assert_eq!(keep_right_g(&fixed, 10.0), 3.0);
        assert_eq!(
            keep_right_adjustment_g(LaneRole::Right, &p, 10.0),
            -f * 10.0
        );
        assert_eq!(keep_right_adjustment_g(LaneRole::Left, &p, 10.0), f * 10.0);
        assert_eq!(keep_right_adjustment_g(LaneRole::Current, &p, 10.0), 0.0);
    }

    #[test]
    fn discretionary_changes_only_on_highways_by_default() {
        let mut p = LaneSelectionParams::default();
        assert!(discretionary_on_road(RoadKind::Highway, &p));
        assert!(!discretionary_on_road(RoadKind::Arterial, &p));
        assert!(!discretionary_on_road(RoadKind::Ramp, &p));
        p.discretionary_on_arterials = true;
        assert!(discretionary_on_road(RoadKind::Arterial, &p));
        assert!(discretionary_on_road(RoadKind::Ramp, &p));
    }
}
