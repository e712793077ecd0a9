//! The traffic as the safety monitor sees it between planner ticks: every vehicle's footprint
//! at the tick, moved on at its speed for the FMU steps until the next tick.
//!
//! The monitor needs only the vehicles near the ego ([`SafetyMonitor::fronts_that_matter_m`]).
//! The world does not move between ticks, so nothing is copied at a tick but the bounds of the
//! window (the slowest, fastest and longest vehicle: [`World::traffic_extremes`]). The first FMU
//! step of a tick lists the vehicles in a window around what matters ([`NEAR_PAD_M`] to spare)
//! from the world itself ([`World::vehicles_with_front`]: one pass over the front positions,
//! a view only of those listed), and the steps until the next tick reuse the list as long as
//! their own window lies inside it (else they list again): the vehicles given are a superset
//! of those that matter, in the world's order, as the full list would give them.
//!
//! [`SafetyMonitor::fronts_that_matter_m`]: super::safety::SafetyMonitor::fronts_that_matter_m
//! [`World::traffic_extremes`]: multicruise_world::World::traffic_extremes
//! [`World::vehicles_with_front`]: multicruise_world::World::vehicles_with_front

use multicruise_world::{TrafficExtremes, World};

use super::pose::RoadPose;
use super::safety::{Footprint, OthersBounds};

/// Slack [m] of the list of nearby vehicles on each side: more than the ego and the window
/// move in a tick (0.1 s) at any road speed, so one listing per tick is the rule.
pub const NEAR_PAD_M: f64 = 25.0;

/// Where the snapshot lists the traffic from: the world of a run, or a list `(id, footprint)`
/// (tests). It must not change between a capture and the listings of that capture.
pub trait TrafficSource {
    /// Slowest and fastest speed [m/s] and longest vehicle [m] of all the vehicles.
    fn extremes(&self) -> TrafficExtremes;
    /// Appends to `out` every vehicle whose front bumper lies in the open interval `(lo_m,
    /// hi_m)` [m], as `(id, footprint)`, in the source's order.
    fn list_fronts_in(&self, lo_m: f64, hi_m: f64, out: &mut Vec<(u64, Footprint)>);
}

impl TrafficSource for World {
    fn extremes(&self) -> TrafficExtremes {
        self.traffic_extremes()
    }

    fn list_fronts_in(&self, lo_m: f64, hi_m: f64, out: &mut Vec<(u64, Footprint)>) {
        out.extend(
            self.vehicles_with_front(|s_m| lo_m < s_m && s_m < hi_m)
                .map(|tv| {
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
                }),
        );
    }
}

impl TrafficSource for [(u64, Footprint)] {
    fn extremes(&self) -> TrafficExtremes {
        let mut e = TrafficExtremes::NONE;
        for (_, f) in self {
            e.v_min_mps = e.v_min_mps.min(f.v_mps);
            e.v_max_mps = e.v_max_mps.max(f.v_mps);
            e.length_max_m = e.length_max_m.max(f.length_m);
        }
        e
    }

    fn list_fronts_in(&self, lo_m: f64, hi_m: f64, out: &mut Vec<(u64, Footprint)>) {
        out.extend(
            self.iter()
                .filter(|(_, f)| lo_m < f.pose.front_m() && f.pose.front_m() < hi_m),
        );
    }
}

/// The traffic at the last planner tick as the safety monitor reads it: the bounds of all
/// vehicles, and the vehicles near the ego once listed. Its buffer is reused from tick to tick.
#[derive(Debug, Clone)]
pub struct TrafficSnapshot {
    /// Of every vehicle at the capture.
    extremes: TrafficExtremes,
    /// The vehicles whose front bumper at the capture lies in the open interval
    /// `near_fronts_m` [m], in the source's order; `None`: not listed since the capture.
    near: Vec<(u64, Footprint)>,
    near_fronts_m: Option<(f64, f64)>,
}

impl Default for TrafficSnapshot {
    fn default() -> Self {
        Self {
            extremes: TrafficExtremes::NONE,
            near: Vec::new(),
            near_fronts_m: None,
        }
    }
}

impl TrafficSnapshot {
    /// Replaces the capture by one of `source` now (keeping the buffer). Until the next
    /// capture, `source` must stay as it is now.
    pub fn recapture(&mut self, source: &(impl TrafficSource + ?Sized)) {
        self.extremes = source.extremes();
        self.near_fronts_m = None;
    }

    /// What the safety monitor's window needs to know of these vehicles.
    pub fn bounds(&self) -> OthersBounds {
        OthersBounds {
            v_min_mps: self.extremes.v_min_mps,
            length_max_m: self.extremes.length_max_m,
        }
    }

    /// The footprints `since_tick_s` after the capture, each vehicle at constant speed, of the
    /// vehicles of `source` (the one captured, unchanged) whose front bumper may then lie inside
    /// `(behind_m, ahead_m)` [m], in the source's order: every vehicle there is given, and
    /// some outside may be too.
    pub fn extrapolated_within(
        &mut self,
        source: &(impl TrafficSource + ?Sized),
        since_tick_s: f64,
        (behind_m, ahead_m): (f64, f64),
    ) -> impl Iterator<Item = (u64, Footprint)> + '_ {
        // Moved on by v·dt with v in [v_min, v_max] (dt ≥ 0): where they were at the capture,
        // with a metre to spare for the rounding of the addition.
        let dt_s = since_tick_s.max(0.0);
        let lo_m = behind_m - (self.extremes.v_max_mps * dt_s).max(0.0) - 1.0;
        let hi_m = ahead_m - (self.extremes.v_min_mps * dt_s).min(0.0) + 1.0;
        let listed = self
            .near_fronts_m
            .is_some_and(|(lo, hi)| lo <= lo_m && hi_m <= hi);
        if !listed {
            let (lo, hi) = (lo_m - NEAR_PAD_M, hi_m + NEAR_PAD_M);
            self.near.clear();
            source.list_fronts_in(lo, hi, &mut self.near);
            self.near_fronts_m = Some((lo, hi));
        }
        self.near
            .iter()
            .map(move |(id, f)| (*id, extrapolated(f, since_tick_s)))
    }
}

/// Every vehicle of `vehicles` `since_tick_s` after the capture (the full list that
/// [`TrafficSnapshot::extrapolated_within`] must agree with).
#[cfg(test)]
pub fn all_extrapolated(
    vehicles: &[(u64, Footprint)],
    since_tick_s: f64,
) -> impl Iterator<Item = (u64, Footprint)> + '_ {
    vehicles
        .iter()
        .map(move |(id, f)| (*id, extrapolated(f, since_tick_s)))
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
                let vehicles: Vec<(u64, Footprint)> = cars
                    .iter()
                    .enumerate()
                    .map(|(i, &(s, lane, len, v))| {
                        let y = 1.75 + 3.5 * f64::from(lane);
                        ((tick * 1000 + i) as u64, footprint(s, y, 0.0, len, v))
                    })
                    .collect();
                let source = vehicles.as_slice();
                snapshot.recapture(source);
                for j in 0..10 {
                    let since = j as f64 * h;
                    let t = tick as f64 * 0.1 + since;
                    let lateral = 1.75 + 3.5 * ((t * 3.0).sin() + 1.0);
                    let ego = footprint(s_m, lateral, yaw_rad, 4.8, v_mps);
                    let hit_all = all.check(t, &ego, all_extrapolated(source, since));
                    let window = near.fronts_that_matter_m(&ego, snapshot.bounds());
                    let listed = snapshot.extrapolated_within(source, since, window);
                    let hit_near = near.check(t, &ego, listed);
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
        let vehicles: Vec<(u64, Footprint)> = cars
            .iter()
            .enumerate()
            .map(|(i, &(s, v))| (i as u64, footprint(s, 1.75, 0.0, 4.8, v)))
            .collect();
        let source = vehicles.as_slice();
        let mut snapshot = TrafficSnapshot::default();
        snapshot.recapture(source);
        let mut m = SafetyMonitor::default();
        let ego = footprint(100.0, 1.75, 0.0, 4.8, 30.0);
        // Nothing seen yet: everything ahead of the ego's rear matters.
        let window = m.fronts_that_matter_m(&ego, snapshot.bounds());
        let ids: Vec<u64> = snapshot
            .extrapolated_within(source, 0.0, window)
            .map(|v| v.0)
            .collect();
        assert_eq!(ids, [0, 1, 2, 4]);
        assert!(!m.check(0.0, &ego, all_extrapolated(source, 0.0)));
        assert!((m.min_gap_m - 0.2).abs() < 1e-9);
        // A gap of 0.2 m seen, closing at most at 30 m/s for 0.2/10 s: only the cars within
        // reach of a collision (and the slack) are left.
        let window = m.fronts_that_matter_m(&ego, snapshot.bounds());
        assert!(window.1 < 130.0, "{window:?}");
        // Within the tick the wider list is reused; the next tick lists the vehicles anew.
        let ids: Vec<u64> = snapshot
            .extrapolated_within(source, 0.05, window)
            .map(|v| v.0)
            .collect();
        assert_eq!(ids, [0, 1, 2, 4]);
        snapshot.recapture(source);
        let ids: Vec<u64> = snapshot
            .extrapolated_within(source, 0.05, window)
            .map(|v| v.0)
            .collect();
        assert_eq!(ids, [1, 4]);
    }

    /// The world as a source: listed from the world itself, the monitor gives the figures and
    /// collisions of every vehicle of the world, bit for bit and step by step, over 60 s of
    /// heavy traffic on Map A (lane changes, the lane drop) with an ego driven through it
    /// at the speed of a queue and across the lanes, one that hits vehicles.
    #[test]
    fn the_world_listed_near_the_ego_gives_the_figures_of_all_its_vehicles() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let map = multicruise_world::Map::load(root.join("maps/map_a.toml")).unwrap();
        let presets =
            multicruise_world::TrafficPresets::load(root.join("maps/traffic.toml")).unwrap();
        let mut world = World::new(&map, &presets.get("heavy").unwrap(), 5);
        let (mut all, mut near) = (SafetyMonitor::default(), SafetyMonitor::default());
        let mut snapshot = TrafficSnapshot::default();
        let (mut s_m, h) = (map.ego_start.s_m + 300.0, 0.01);
        let mut listed_total = 0usize;
        for tick in 0..600 {
            if tick > 0 {
                world.step(0.1, None).unwrap();
            }
            let every: Vec<(u64, Footprint)> = {
                let mut v = Vec::new();
                world.list_fronts_in(f64::NEG_INFINITY, f64::INFINITY, &mut v);
                v
            };
            assert_eq!(every.len(), world.vehicle_count());
            snapshot.recapture(&world);
            assert_eq!(snapshot.bounds(), {
                let mut s = TrafficSnapshot::default();
                s.recapture(every.as_slice());
                s.bounds()
            });
            for j in 0..10 {
                let since = f64::from(j) * h;
                let t = f64::from(tick) * 0.1 + since;
                let v_mps = 12.0 + 10.0 * (0.05 * t).sin();
                let lateral = 1.75 + 3.5 * ((0.2 * t).sin() + 1.0);
                let ego = footprint(s_m, lateral, 0.03 * (0.2 * t).cos(), 4.8, v_mps);
                let hit_all = all.check(t, &ego, all_extrapolated(&every, since));
                let window = near.fronts_that_matter_m(&ego, snapshot.bounds());
                let listed: Vec<_> = snapshot
                    .extrapolated_within(&world, since, window)
                    .collect();
                listed_total += listed.len();
                let hit_near = near.check(t, &ego, listed);
                assert_eq!(hit_all, hit_near, "t = {t}");
                assert_eq!(all, near, "t = {t}");
                assert_eq!(all.min_gap_m.to_bits(), near.min_gap_m.to_bits());
                assert_eq!(all.min_ttc_s.to_bits(), near.min_ttc_s.to_bits());
                s_m += v_mps * h;
            }
        }
        // The test has a point: collisions happened, and far fewer vehicles were listed than
        // there are.
        assert!(!all.collisions.is_empty());
        assert!(
            listed_total < 6000 * world.vehicle_count() / 10,
            "{listed_total}"
        );
    }
}
