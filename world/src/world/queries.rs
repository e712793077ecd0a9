//! Read-only queries for the co-simulation master and the planner's observation.

use super::World;
use crate::BoundingBox;
use crate::map::{NavDeadline, RoadPoint, RoadSample, SignalAhead};
use crate::traffic::{Neighbour, Vehicle, VehicleView};

/// Smooth lateral progress of a lane change over normalised time τ ∈ [0, 1] (quintic with zero
/// velocity and acceleration at both ends).
/// Bounds over every traffic vehicle ([`World::traffic_extremes`]); folded with `f64::min` and
/// `f64::max`, so a NaN is passed over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrafficExtremes {
    /// The slowest speed [m/s] (+∞ with no vehicle).
    pub v_min_mps: f64,
    /// The fastest speed [m/s] (−∞ with no vehicle).
    pub v_max_mps: f64,
    /// The longest length \[m\] (0 with no vehicle).
    pub length_max_m: f64,
}

impl TrafficExtremes {
    /// The bounds of no vehicle at all.
    pub const NONE: Self = Self {
        v_min_mps: f64::INFINITY,
        v_max_mps: f64::NEG_INFINITY,
        length_max_m: 0.0,
    };
}

fn quintic_progress(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
}

impl World {
    fn neighbour(v: &Vehicle, gap_m: f64) -> Neighbour {
        Neighbour {
            id: v.id,
            kind: v.kind,
            gap_m,
            s_m: v.s_m,
            v_mps: v.v_mps,
            a_mps2: v.a_mps2,
            length_m: v.length_m,
            changing_lanes: v.lane_change.is_some(),
        }
    }

    /// Traffic vehicles in `lane` whose front is ahead of `s_front_m` (the querying vehicle's
    /// front), nearest first, with gap = their rear − `s_front_m` ≤ `range_m` (a negative gap:
    /// alongside). Vehicles changing into or out of the lane are included.
    pub fn ahead(&self, lane: u8, s_front_m: f64, range_m: f64) -> Vec<Neighbour> {
        let Some(list) = self.lanes.get(lane as usize) else {
            return Vec::new();
        };
        let p = list.partition_point(|&j| self.vehicles[j as usize].s_m <= s_front_m);
        list[p..]
            .iter()
            .map(|&j| &self.vehicles[j as usize])
            .map(|v| Self::neighbour(v, v.rear_m() - s_front_m))
            .take_while(|n| n.gap_m <= range_m)
            .collect()
    }

    /// Traffic vehicles in `lane` whose front is at or behind `s_front_m`, nearest first, with
    /// gap = (`s_front_m` − `length_m`) − their front ≤ `range_m` (negative: alongside).
    pub fn behind(&self, lane: u8, s_front_m: f64, length_m: f64, range_m: f64) -> Vec<Neighbour> {
        let Some(list) = self.lanes.get(lane as usize) else {
            return Vec::new();
        };
        let p = list.partition_point(|&j| self.vehicles[j as usize].s_m <= s_front_m);
        let rear = s_front_m - length_m;
        list[..p]
            .iter()
            .rev()
            .map(|&j| &self.vehicles[j as usize])
            .map(|v| Self::neighbour(v, rear - v.s_m))
            .take_while(|n| n.gap_m <= range_m)
            .collect()
    }

    /// The road at `s`.
    pub fn road_at(&self, s_m: f64) -> RoadPoint {
        self.map.road_at(s_m)
    }

    /// Road samples every `step_m` over `[s, s + horizon_m]`.
    pub fn preview(&self, s_m: f64, horizon_m: f64, step_m: f64) -> Vec<RoadSample> {
        self.map.preview(s_m, horizon_m, step_m)
    }

    /// The speed limit [m/s] in `lane` at `s` now: the segment's, or a lane slowdown's in force
    /// there (`Map::lane_slowdowns`).
    pub fn lane_speed_limit_mps(&self, lane: u8, s_m: f64) -> f64 {
        self.map.lane_speed_limit_mps(lane, s_m, self.t_s)
    }

    /// Signals ahead within `range_m`, with state and time to change at the current time.
    pub fn signals_ahead(&self, s_m: f64, range_m: f64) -> Vec<SignalAhead> {
        self.map.signals_ahead(s_m, range_m, self.t_s)
    }

    /// The next navigation deadline (D_NAV and the lanes allowed past it).
    pub fn nav_deadline(&self, s_m: f64) -> Option<NavDeadline> {
        self.map.nav_deadline(s_m)
    }

    /// Lanes a route-following vehicle at `s` should be in.
    pub fn required_lanes(&self, s_m: f64) -> std::ops::Range<u8> {
        self.map.required_lanes(s_m)
    }

    /// Lateral position \[m\] of a vehicle's centre line from the right edge of lane 0.
    fn lateral_m(&self, v: &Vehicle) -> f64 {
        let w = self.map.lane_width_m;
        let centre = |lane: u8| (f64::from(lane) + 0.5) * w;
        match v.lane_change {
            Some(lc) => {
                let x = quintic_progress(lc.elapsed_s / self.params.lane_change_duration_s);
                centre(lc.from) + (centre(lc.to) - centre(lc.from)) * x
            }
            None => centre(v.lane),
        }
    }

    fn view(&self, v: &Vehicle) -> VehicleView {
        VehicleView {
            id: v.id,
            kind: v.kind,
            scripted: v.scripted.is_some(),
            lane: v.lane,
            from_lane: v.lane_change.map(|lc| lc.from),
            s_m: v.s_m,
            lateral_m: self.lateral_m(v),
            v_mps: v.v_mps,
            a_mps2: v.a_mps2,
            length_m: v.length_m,
            width_m: v.width_m,
        }
    }

    /// Every traffic vehicle, in id order (for logging).
    pub fn vehicles(&self) -> impl Iterator<Item = VehicleView> + '_ {
        self.vehicles.iter().map(|v| self.view(v))
    }

    /// The traffic vehicles whose front bumper position \[m\] satisfies `keep`, in id order:
    /// [`World::vehicles`] filtered on `s_m`, without building the views of the others.
    pub fn vehicles_with_front<'a>(
        &'a self,
        keep: impl Fn(f64) -> bool + 'a,
    ) -> impl Iterator<Item = VehicleView> + 'a {
        self.vehicles
            .iter()
            .filter(move |v| keep(v.s_m))
            .map(|v| self.view(v))
    }

    /// The slowest and fastest speed and the longest length of the traffic vehicles, in one
    /// pass over the speeds and lengths only.
    pub fn traffic_extremes(&self) -> TrafficExtremes {
        let mut e = TrafficExtremes::NONE;
        for v in &self.vehicles {
            e.v_min_mps = e.v_min_mps.min(v.v_mps);
            e.v_max_mps = e.v_max_mps.max(v.v_mps);
            e.length_max_m = e.length_max_m.max(v.length_m);
        }
        e
    }

    /// Number of traffic vehicles.
    pub fn vehicle_count(&self) -> usize {
        self.vehicles.len()
    }

    /// Bounding boxes of every traffic vehicle in the route frame, in id order.
    pub fn bounding_boxes(
        &self,
    ) -> impl Iterator<Item = (crate::traffic::VehicleId, BoundingBox)> + '_ {
        self.vehicles().map(|v| (v.id, v.bounding_box()))
    }

    /// Number of vehicles whose front lies in `[s0, s1)` in `lane` (counting a changing vehicle
    /// in both its lanes).
    pub fn count_in(&self, lane: u8, s0_m: f64, s1_m: f64) -> usize {
        let Some(list) = self.lanes.get(lane as usize) else {
            return 0;
        };
        let a = list.partition_point(|&j| self.vehicles[j as usize].s_m < s0_m);
        let b = list.partition_point(|&j| self.vehicles[j as usize].s_m < s1_m);
        b.saturating_sub(a)
    }

    /// Smallest bumper-to-bumper gap between consecutive traffic vehicles in any lane \[m\]
    /// (`None` with fewer than two vehicles in every lane). Negative means an overlap.
    pub fn min_traffic_gap_m(&self) -> Option<f64> {
        let mut min: Option<f64> = None;
        for list in &self.lanes {
            for w in list.windows(2) {
                let (b, a) = (&self.vehicles[w[0] as usize], &self.vehicles[w[1] as usize]);
                let gap = a.rear_m() - b.s_m;
                min = Some(min.map_or(gap, |m: f64| m.min(gap)));
            }
        }
        min
    }
}
