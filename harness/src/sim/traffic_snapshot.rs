//! The traffic as the safety monitor sees it between planner ticks: every vehicle's footprint
//! captured at the tick, moved on at its speed for the FMU steps until the next tick.
//!
//! The monitor needs only the vehicles near the ego ([`SafetyMonitor::fronts_that_matter_m`]).
//! The first FMU step of a tick lists the vehicles in a window around that (a linear scan with
//! [`NEAR_PAD_M`] to spare), and the steps until the next tick reuse the list as long as their
//! own window lies inside it (else they scan again): the vehicles given are a superset of those
//! that matter, in the world's order, as the full list would give them.
//!
//! [`SafetyMonitor::fronts_that_matter_m`]: super::safety::SafetyMonitor::fronts_that_matter_m

use multicruise_world::World;

use super::pose::RoadPose;
use super::safety::{Footprint, OthersBounds};

/// Slack [m] of the list of nearby vehicles on each side: more than the ego and the window
/// move in a tick (0.1 s) at any road speed, so one scan per tick is the rule.
pub const NEAR_PAD_M: f64 = 25.0;

/// Footprints of every traffic vehicle at the last planner tick, by vehicle id. Its buffers are
/// reused from tick to tick.
#[derive(Debug, Clone, Default)]
pub struct TrafficSnapshot {
    /// In the world's order.
    vehicles: Vec<(u64, Footprint)>,
    /// Slowest and fastest speed [m/s] and longest vehicle [m] of the capture.
    v_min_mps: f64,
    v_max_mps: f64,
    length_max_m: f64,
    /// Indices into `vehicles` (ascending) of those whose front bumper at the capture lies in
    /// the open interval `near_fronts_m` [m]; `None`: not listed since the capture.
    near: Vec<u32>,
    near_fronts_m: Option<(f64, f64)>,
}

impl TrafficSnapshot {
    /// The traffic of `world` now.
    pub fn capture(world: &World) -> Self {
        let mut s = Self::default();
        s.recapture(world);
        s
    }

    /// Replaces the capture by the traffic of `world` now (keeping the buffers).
    pub fn recapture(&mut self, world: &World) {
        self.recapture_from(world.vehicles().map(|tv| {
            (
                u64::from(tv.id.0),
                // The world gives no yaw (its lane changes are a lateral offset only).
                Footprint {
                    pose: RoadPose::road_aligned(tv.s_m, tv.lateral_m),
                    length_m: tv.length_m,
                    width_m: tv.width_m,
                    v_mps: tv.v_mps,
                },
            )
        }));
    }

    /// Replaces the capture by `vehicles` (id, footprint at the tick), in the world's order.
    pub fn recapture_from(&mut self, vehicles: impl IntoIterator<Item = (u64, Footprint)>) {
        self.vehicles.clear();
        self.vehicles.extend(vehicles);
        let (mut v_min, mut v_max, mut len_max) = (f64::INFINITY, f64::NEG_INFINITY, 0.0_f64);
        for (_, f) in &self.vehicles {
            v_min = v_min.min(f.v_mps);
            v_max = v_max.max(f.v_mps);
            len_max = len_max.max(f.length_m);
        }
        (self.v_min_mps, self.v_max_mps, self.length_max_m) = (v_min, v_max, len_max);
        self.near_fronts_m = None;
    }

    /// What the safety monitor's window needs to know of these vehicles.
    pub fn bounds(&self) -> OthersBounds {
        OthersBounds {
            v_min_mps: self.v_min_mps,
            length_max_m: self.length_max_m,
        }
    }

    /// The footprints `since_tick_s` after the capture, each vehicle at constant speed.
    pub fn extrapolated(&self, since_tick_s: f64) -> impl Iterator<Item = (u64, Footprint)> + '_ {
        self.vehicles
            .iter()
            .map(move |(id, f)| (*id, extrapolated(f, since_tick_s)))
    }

    /// [`TrafficSnapshot::extrapolated`] of the vehicles whose front bumper `since_tick_s`
    /// after the capture may lie inside `(behind_m, ahead_m)` [m], in the same order: every
    /// vehicle there is given, and some outside may be too.
    pub fn extrapolated_within(
        &mut self,
        since_tick_s: f64,
        (behind_m, ahead_m): (f64, f64),
    ) -> impl Iterator<Item = (u64, Footprint)> + '_ {
        // Moved on by v·dt with v in [v_min, v_max] (dt ≥ 0): where they were at the capture,
        // with a metre to spare for the rounding of the addition.
        let dt_s = since_tick_s.max(0.0);
        let lo_m = behind_m - (self.v_max_mps * dt_s).max(0.0) - 1.0;
        let hi_m = ahead_m - (self.v_min_mps * dt_s).min(0.0) + 1.0;
        let listed = self
            .near_fronts_m
            .is_some_and(|(lo, hi)| lo <= lo_m && hi_m <= hi);
        if !listed {
            let (lo, hi) = (lo_m - NEAR_PAD_M, hi_m + NEAR_PAD_M);
            self.near.clear();
            self.near.extend(
                self.vehicles
                    .iter()
                    .enumerate()
                    .filter(|(_, (_, f))| lo < f.pose.front_m() && f.pose.front_m() < hi)
                    .map(|(i, _)| i as u32),
            );
            self.near_fronts_m = Some((lo, hi));
        }
        let vehicles = &self.vehicles;
        self.near.iter().map(move |&i| {
            let (id, f) = &vehicles[i as usize];
            (*id, extrapolated(f, since_tick_s))
        })
    }
}

/// `f` moved on `since_tick_s` at its speed.
fn extrapolated(f: &Footprint, since_tick_s: f64) -> Footprint {
    Footprint {
        pose: f
            .pose
            .moved_along_m(extrapolated_advance_m(f.v_mps, since_tick_s)),
        ..*f
    }
}

/// Distance [m] covered in `dt_s` at constant speed `v_mps`.
fn extrapolated_advance_m(v_mps: f64, dt_s: f64) -> f64 {
    v_mps * dt_s
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::super::safety::SafetyMonitor;
    use super::*;

    fn footprint(front_m: f64, lateral_m: f64, yaw_rad: f64, len_m: f64, v_mps: f64) -> Footprint {
        Footprint {
            pose: RoadPose::new(front_m, lateral_m, yaw_rad),
            length_m: len_m,
            width_m: if len_m > 8.0 { 2.5 } else { 1.85 },
            v_mps,
        }
    }

    /// (front [m], lane, length [m], speed [m/s]) of a traffic vehicle.
    fn traffic() -> impl Strategy<Value = Vec<(f64, u8, f64, f64)>> {
        prop::collection::vec((0.0..600.0f64, 0u8..3, 4.0..18.0f64, 0.0..35.0f64), 0..80)
    }

    proptest! {
        /// The monitor fed the vehicles near the ego gives the same figures and collisions, bit
        /// for bit and step by step, as fed all of them: over ticks of ten steps, the ego
        /// changing lanes (yawed) and speed, among traffic that it drives into.
        #[test]
        fn the_nearby_vehicles_give_the_same_figures_as_all(
            ticks in prop::collection::vec(traffic(), 1..6),
            ego_v_mps in 0.0..40.0f64,
            ego_a_mps2 in -8.0..4.0f64,
            yaw_rad in -0.08..0.08f64,
        ) {
            let (mut all, mut near) = (SafetyMonitor::default(), SafetyMonitor::default());
            let mut snapshot = TrafficSnapshot::default();
            let (mut s_m, mut v_mps) = (250.0, ego_v_mps);
            let h = 0.01;
            for (tick, cars) in ticks.iter().enumerate() {
                snapshot.recapture_from(cars.iter().enumerate().map(|(i, &(s, lane, len, v))| {
                    ((tick * 1000 + i) as u64, footprint(s, 1.75 + 3.5 * f64::from(lane), 0.0, len, v))
                }));
                for j in 0..10 {
                    let since = j as f64 * h;
                    let t = tick as f64 * 0.1 + since;
                    let lateral = 1.75 + 3.5 * ((t * 3.0).sin() + 1.0);
                    let ego = footprint(s_m, lateral, yaw_rad, 4.8, v_mps);
                    let hit_all = all.check(t, &ego, snapshot.extrapolated(since));
                    let window = near.fronts_that_matter_m(&ego, snapshot.bounds());
                    let hit_near = near.check(t, &ego, snapshot.extrapolated_within(since, window));
                    prop_assert_eq!(hit_all, hit_near);
                    prop_assert_eq!(&all, &near);
                    prop_assert_eq!(all.min_gap_m.to_bits(), near.min_gap_m.to_bits());
                    prop_assert_eq!(all.min_ttc_s.to_bits(), near.min_ttc_s.to_bits());
                    s_m += v_mps * h;
                    v_mps = (v_mps + ego_a_mps2 * h).max(0.0);
                }
            }
        }
    }

    #[test]
    fn far_vehicles_are_left_out_and_near_ones_kept_in_order() {
        let cars = [
            (900.0, 30.0),
            (105.0, 20.0),
            (5000.0, 0.0),
            (60.0, 25.0),
            (120.0, 31.0),
        ];
        let capture = |snapshot: &mut TrafficSnapshot| {
            snapshot.recapture_from(
                cars.iter()
                    .enumerate()
                    .map(|(i, &(s, v))| (i as u64, footprint(s, 1.75, 0.0, 4.8, v))),
            )
        };
        let mut snapshot = TrafficSnapshot::default();
        capture(&mut snapshot);
        let mut m = SafetyMonitor::default();
        let ego = footprint(100.0, 1.75, 0.0, 4.8, 30.0);
        // Nothing seen yet: everything ahead of the ego's rear matters.
        let window = m.fronts_that_matter_m(&ego, snapshot.bounds());
        let ids: Vec<u64> = snapshot
            .extrapolated_within(0.0, window)
            .map(|v| v.0)
            .collect();
        assert_eq!(ids, [0, 1, 2, 4]);
        assert!(!m.check(0.0, &ego, snapshot.extrapolated(0.0)));
        assert!((m.min_gap_m - 0.2).abs() < 1e-9);
        // A gap of 0.2 m seen, closing at most at 30 m/s for 0.2/10 s: only the cars within
        // reach of a collision (and the slack) are left.
        let window = m.fronts_that_matter_m(&ego, snapshot.bounds());
        assert!(window.1 < 130.0, "{window:?}");
        // Within the tick the wider list is reused; the next tick lists the vehicles anew.
        let ids: Vec<u64> = snapshot
            .extrapolated_within(0.05, window)
            .map(|v| v.0)
            .collect();
        assert_eq!(ids, [0, 1, 2, 4]);
        capture(&mut snapshot);
        let ids: Vec<u64> = snapshot
            .extrapolated_within(0.05, window)
            .map(|v| v.0)
            .collect();
        assert_eq!(ids, [1, 4]);
    }
}
