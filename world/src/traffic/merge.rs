//! Merging from on-ramps (opt-in, per preset): at every interchange on-ramp the route passes (the
//! entry 100 m after each highway exit, see `world/boundary.rs`), vehicles no longer appear in
//! holes of lane 0; they arrive on the ramp, drive an acceleration lane of their own alongside
//! lane 0 and move into lane 0 only when the gap is acceptable:
//!
//! ```text
//! gap ahead > 0, gap behind > 0                                 (no overlap)
//! ã_self     ≥ −b_safe    IDM behind the new leader              (MOBIL's safety criterion,
//! ã_follower ≥ −b_safe    IDM of the new follower behind it       b_safe of TrafficParams.mobil)
//! ```
//! At the end of the acceleration lane (a stopped obstacle for them) they wait for a gap. Ramp
//! vehicles are not on a route lane until they merge: they do not appear in the world's
//! vehicle queries (`World::ramp_vehicle_count` counts them).

/// Ramp-merging parameters. `Default` gives the values of the disturbed presets.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RampMergeParams {
    /// Length of the acceleration lane alongside lane 0 \[m\], from the entry point. Default 250
    /// (synthetic; parallel acceleration lanes are typically 200–300 m long).
    pub acceleration_lane_m: f64,
    /// Length of ramp before the acceleration lane on which arrivals appear \[m\]. Default 150.
    pub approach_m: f64,
    /// Arrivals on one ramp: `None` (default) = balanced, one arrival for every vehicle that
    /// left at the exit 100 m before it (the interchange's traffic is conserved, so the preset's
    /// density holds as with the hole-filling entry it replaces); `Some(h)` = one arrival every
    /// h seconds (jittered by the spacing jitter), whatever left.
    pub arrival_headway_s: Option<f64>,
    /// Arrival speed as a share of the highway's limit \[-\]. Default 0.6 (synthetic: ramps
    /// are slower than the mainline).
    pub entry_speed_factor: f64,
}

impl Default for RampMergeParams {
    fn default() -> Self {
        Self {
            acceleration_lane_m: 250.0,
            approach_m: 150.0,
            arrival_headway_s: None,
            entry_speed_factor: 0.6,
        }
    }
}

/// Whether a merge with these bumper-to-bumper gaps \[m\] and resulting accelerations [m/s²] is
/// acceptable with the safe deceleration `safe_decel_mps2` (positive).
pub fn is_acceptable_gap(
    gap_ahead_m: Option<f64>,
    gap_behind_m: Option<f64>,
    own_after_mps2: f64,
    follower_after_mps2: Option<f64>,
    safe_decel_mps2: f64,
) -> bool {
    gap_ahead_m.is_none_or(|g| g > 0.0)
        && gap_behind_m.is_none_or(|g| g > 0.0)
        && own_after_mps2 >= -safe_decel_mps2
        && follower_after_mps2.is_none_or(|a| a >= -safe_decel_mps2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlaps_and_hard_braking_reject_a_gap() {
        assert!(is_acceptable_gap(
            Some(10.0),
            Some(10.0),
            0.0,
            Some(-1.0),
            4.0
        ));
        assert!(is_acceptable_gap(None, None, 0.5, None, 4.0));
        assert!(!is_acceptable_gap(Some(-0.1), Some(10.0), 0.0, None, 4.0));
        assert!(!is_acceptable_gap(Some(10.0), Some(0.0), 0.0, None, 4.0));
        assert!(!is_acceptable_gap(Some(10.0), Some(10.0), -4.5, None, 4.0));
        assert!(!is_acceptable_gap(
            Some(10.0),
            Some(10.0),
            0.0,
            Some(-4.1),
            4.0
        ));
    }
}
