//! MOBIL lane-change model ("Minimizing Overall Braking Induced by Lane changes"; Kesting,
//! Treiber & Helbing, Transp. Res. Rec. 1999, 2007), with a keep-right bias. Each criterion is one
//! function; accelerations come from the car-following model (IDM here).
//!
//! ```text
//! safety:        ã_n ≥ −b_safe                          (new follower after the change)
//! to the left:   ã_c − a_c + p·(ã_n − a_n) − a_bias > a_thr
//! to the right:  ã_c − a_c + p·(ã_o − a_o) + a_bias > a_thr
//! ```
//! `c` the changing vehicle, `n` the new follower, `o` the old follower; `~` after the change.
//! This is the asymmetric ("European", keep-right) variant of the paper (its eq. 6): a change to
//! the left weighs only the follower it slows down in the faster lane, a change to the right only
//! the follower it frees in the slower lane, so that a slow car does not pull out to the left to
//! make room, and the bias draws vehicles back to the right. The bias must exceed the threshold
//! for a car on a free road to return right (with a_bias ≤ a_thr it never would); the defaults
//! are a_thr = 0.2 m/s² and a_bias = 0.3 m/s².

/// MOBIL parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MobilParams {
    /// Politeness factor p [-]. Default 0.2.
    pub politeness: f64,
    /// Changing threshold a_thr [m/s²]. Default 0.2.
    pub threshold_mps2: f64,
    /// Maximum safe deceleration b_safe imposed on the new follower (and self) [m/s²], positive.
    /// Default 4.
    pub safe_decel_mps2: f64,
    /// Keep-right bias a_bias [m/s²]. Default 0.3 (must exceed the threshold, see above).
    pub keep_right_bias_mps2: f64,
}

impl Default for MobilParams {
    fn default() -> Self {
        Self {
            politeness: 0.2,
            threshold_mps2: 0.2,
            safe_decel_mps2: 4.0,
            keep_right_bias_mps2: 0.3,
        }
    }
}

/// Direction of a lane change (lane 0 is rightmost).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// To the next lower lane index.
    Right,
    /// To the next higher lane index.
    Left,
}

/// The accelerations MOBIL weighs, each [m/s²]. Absent followers contribute 0 to both terms.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LaneChangeAccels {
    /// Own acceleration now (a_c).
    pub own_now: f64,
    /// Own acceleration after the change (ã_c).
    pub own_after: f64,
    /// New follower's acceleration now, behind its current leader (a_n).
    pub new_follower_now: f64,
    /// New follower's acceleration after the change, behind us (ã_n).
    pub new_follower_after: f64,
    /// Old follower's acceleration now, behind us (a_o).
    pub old_follower_now: f64,
    /// Old follower's acceleration after the change, behind our old leader (ã_o).
    pub old_follower_after: f64,
}

/// Safety criterion: neither the new follower nor the changing vehicle itself has to brake harder
/// than `b_safe` after the change.
pub fn is_safe(p: &MobilParams, acc: &LaneChangeAccels) -> bool {
    acc.new_follower_after >= -p.safe_decel_mps2 && acc.own_after >= -p.safe_decel_mps2
}

/// The changing vehicle's half of [`is_safe`]: it does not have to brake harder than `b_safe`
/// after the change (`is_safe` is false whenever this is).
pub fn is_own_safe(p: &MobilParams, acc: &LaneChangeAccels) -> bool {
    acc.own_after >= -p.safe_decel_mps2
}

/// Incentive [m/s²]: own advantage plus the politeness-weighted advantage of the follower that
/// the direction concerns, with the keep-right bias for `dir`, minus the threshold. Positive
/// means the change is worthwhile.
pub fn incentive(p: &MobilParams, acc: &LaneChangeAccels, dir: Direction, bias_mps2: f64) -> f64 {
    let own = acc.own_after - acc.own_now;
    let (other, bias) = match dir {
        Direction::Left => (acc.new_follower_after - acc.new_follower_now, -bias_mps2),
        Direction::Right => (acc.old_follower_after - acc.old_follower_now, bias_mps2),
    };
    own + p.politeness * other + bias - p.threshold_mps2
}

/// Full discretionary decision: safe and worthwhile (with the bias `bias_mps2`, normally
/// [`MobilParams::keep_right_bias_mps2`]).
pub fn wants_change(
    p: &MobilParams,
    acc: &LaneChangeAccels,
    dir: Direction,
    bias_mps2: f64,
) -> bool {
    is_safe(p, acc) && incentive(p, acc, dir, bias_mps2) > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unsafe_change_is_blocked_even_with_large_incentive() {
        let p = MobilParams::default();
        let acc = LaneChangeAccels {
            own_now: -2.0,
            own_after: 1.0,
            new_follower_after: -5.0,
            ..Default::default()
        };
        assert!(incentive(&p, &acc, Direction::Left, p.keep_right_bias_mps2) > 0.0);
        assert!(!is_safe(&p, &acc));
        assert!(!wants_change(
            &p,
            &acc,
            Direction::Left,
            p.keep_right_bias_mps2
        ));
    }

    #[test]
    fn beneficial_safe_change_is_taken_and_marginal_one_is_not() {
        let p = MobilParams::default();
        let good = LaneChangeAccels {
            own_now: -1.0,
            own_after: 0.5,
            ..Default::default()
        };
        assert!(wants_change(
            &p,
            &good,
            Direction::Left,
            p.keep_right_bias_mps2
        ));
        let marginal = LaneChangeAccels {
            own_now: 0.0,
            own_after: 0.3,
            ..Default::default()
        };
        assert!(!wants_change(
            &p,
            &marginal,
            Direction::Left,
            p.keep_right_bias_mps2
        ));
        // the same gain to the right passes thanks to the keep-right bias
        assert!(wants_change(
            &p,
            &marginal,
            Direction::Right,
            p.keep_right_bias_mps2
        ));
    }

    #[test]
    fn politeness_weighs_the_followers() {
        let p = MobilParams::default();
        let acc = LaneChangeAccels {
            own_now: 0.0,
            own_after: 0.5,
            new_follower_now: 0.0,
            new_follower_after: -2.0,
            ..Default::default()
        };
        // 0.5 + 0.2·(−2) − 0.3 − 0.2 < 0
        assert!(!wants_change(
            &p,
            &acc,
            Direction::Left,
            p.keep_right_bias_mps2
        ));
        let selfish = MobilParams {
            politeness: 0.0,
            ..p
        };
        assert!(wants_change(&selfish, &acc, Direction::Left, 0.0));
    }

    #[test]
    fn a_slow_car_does_not_pull_left_to_free_its_follower() {
        let p = MobilParams::default();
        // the old follower would gain 3 m/s², we gain nothing
        let acc = LaneChangeAccels {
            old_follower_now: -2.0,
            old_follower_after: 1.0,
            ..Default::default()
        };
        assert!(!wants_change(
            &p,
            &acc,
            Direction::Left,
            p.keep_right_bias_mps2
        ));
        // moving right to free a follower is what keep-right asks for
        assert!(wants_change(
            &p,
            &acc,
            Direction::Right,
            p.keep_right_bias_mps2
        ));
    }

    #[test]
    fn keep_right_bias_returns_a_free_car_right() {
        let p = MobilParams::default();
        let free = LaneChangeAccels::default();
        assert!(wants_change(
            &p,
            &free,
            Direction::Right,
            p.keep_right_bias_mps2
        ));
        assert!(!wants_change(
            &p,
            &free,
            Direction::Left,
            p.keep_right_bias_mps2
        ));
    }
}
