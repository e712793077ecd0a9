//! The safety monitor: collisions (oriented-box overlap), gaps and time-to-collision, every step.

use nalgebra::Vector2;
use serde::Serialize;

use super::oriented_box::OrientedBox;
use super::pose::RoadPose;

/// A vehicle's footprint: its pose in the road frame and its size. During a lane change the
/// ego is yawed (a few degrees), and its rectangle is checked as it is (see [`collides`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// Front bumper along the route, centre lateral position, yaw.
    pub pose: RoadPose,
    /// Length [m].
    pub length_m: f64,
    /// Width [m].
    pub width_m: f64,
    /// Longitudinal speed [m/s].
    pub v_mps: f64,
}

impl Footprint {
    /// The vehicle's rectangle.
    pub fn oriented_box(&self) -> OrientedBox {
        OrientedBox {
            centre: self.pose.centre(self.length_m),
            heading: self.pose.heading(),
            half_extents: Vector2::new(0.5 * self.length_m, 0.5 * self.width_m),
        }
    }

    /// The rectangle's extents along and across the road.
    fn road_extents(&self) -> RoadExtents {
        let h = self.pose.heading();
        let (cos, sin) = (h.cos_angle(), h.sin_angle().abs());
        let front_m = self.pose.front_m();
        RoadExtents {
            foremost_m: front_m + 0.5 * self.width_m * sin,
            rearmost_m: front_m - self.length_m * cos - 0.5 * self.width_m * sin,
            lateral_m: self.pose.lateral_m(),
            lateral_half_m: 0.5 * self.length_m * sin + 0.5 * self.width_m * cos,
        }
    }
}

/// A rectangle's projections onto the road's axes, written from the front bumper so that a
/// road-aligned vehicle's are its bumpers and sides exactly: along the route from
/// `front − length·cos ψ − ½·width·|sin ψ|` to `front + ½·width·|sin ψ|` (the front corner's
/// reach), across it `lateral ± (½·length·|sin ψ| + ½·width·cos ψ)` [m]. They are
/// [`OrientedBox::radius_along`] the road's axes about the centre.
#[derive(Debug, Clone, Copy)]
struct RoadExtents {
    foremost_m: f64,
    rearmost_m: f64,
    lateral_m: f64,
    lateral_half_m: f64,
}

impl RoadExtents {
    fn overlaps_laterally(&self, other: &RoadExtents) -> bool {
        (self.lateral_m - other.lateral_m).abs() < self.lateral_half_m + other.lateral_half_m
    }

    fn overlaps_longitudinally(&self, other: &RoadExtents) -> bool {
        self.rearmost_m < other.foremost_m && other.rearmost_m < self.foremost_m
    }
}

/// Whether two footprints overlap (a collision): their rectangles share an area. The road's
/// axes are tried first (most vehicles are clear along the route), then the separating-axis
/// test of the rectangles themselves.
pub fn collides(a: &Footprint, b: &Footprint) -> bool {
    collides_with(a, &a.road_extents(), b, &b.road_extents())
}

/// [`collides`] with the footprints' road extents `ea`, `eb` already known.
fn collides_with(a: &Footprint, ea: &RoadExtents, b: &Footprint, eb: &RoadExtents) -> bool {
    ea.overlaps_laterally(eb)
        && ea.overlaps_longitudinally(eb)
        && a.oriented_box().overlaps(&b.oriented_box())
}

/// Gap [m] along the route from the foremost point of `ego` to the rearmost point of `other`
/// when `other` is ahead (its front bumper beyond the ego's) and their extents across the road
/// overlap. For road-aligned vehicles this is the bumper-to-bumper gap; for a yawed one it is
/// conservative: the foremost corner may lie beside `other` rather than behind it, so the gap
/// is at most `½·width·|sin ψ|` (5 cm at 3°) short of the clearance, and 0 when that corner
/// is already beyond `other`'s rear without touching it.
pub fn gap_ahead_m(ego: &Footprint, other: &Footprint) -> Option<f64> {
    gap_ahead_with_m(ego, &ego.road_extents(), other, &other.road_extents())
}

/// [`gap_ahead_m`] with the footprints' road extents known.
fn gap_ahead_with_m(
    ego: &Footprint,
    e_ego: &RoadExtents,
    other: &Footprint,
    e_other: &RoadExtents,
) -> Option<f64> {
    (e_ego.overlaps_laterally(e_other) && other.pose.front_m() > ego.pose.front_m())
        .then(|| (e_other.rearmost_m - e_ego.foremost_m).max(0.0))
}

/// Time-to-collision [s] with a vehicle `gap_m` ahead, closing at `v_ego − v_other`; `None` when
/// not closing.
pub fn time_to_collision_s(gap_m: f64, v_ego_mps: f64, v_other_mps: f64) -> Option<f64> {
    let closing = v_ego_mps - v_other_mps;
    (closing > 1e-6).then(|| gap_m.max(0.0) / closing)
}

/// A collision as recorded in the summary and the event log.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Collision {
    pub time_s: f64,
    pub other_vehicle: u64,
    pub ego_s_m: f64,
}

/// Running safety figures of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SafetyMonitor {
    /// Smallest gap to a vehicle ahead seen so far [m] (infinite if never one).
    pub min_gap_m: f64,
    /// Smallest time-to-collision seen so far [s] (infinite if never closing).
    pub min_ttc_s: f64,
    pub collisions: Vec<Collision>,
}

impl Default for SafetyMonitor {
    fn default() -> Self {
        Self {
            min_gap_m: f64::INFINITY,
            min_ttc_s: f64::INFINITY,
            collisions: Vec::new(),
        }
    }
}

/// What the safety monitor needs to know of the other vehicles to bound where they matter
/// ([`SafetyMonitor::fronts_that_matter_m`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OthersBounds {
    /// The slowest of them [m/s].
    pub v_min_mps: f64,
    /// The longest of them [m].
    pub length_max_m: f64,
}

/// Absolute slack [m] of [`SafetyMonitor::fronts_that_matter_m`], far above any rounding of
/// positions along a route (an ulp of 100 km is 1.5e-11 m).
const BOUND_SLACK_M: f64 = 1.0;

/// Relative slack of the time-to-collision bound, far above the rounding of one division.
const TTC_BOUND_SLACK: f64 = 1e-9;

impl SafetyMonitor {
    /// The open interval `(behind_m, ahead_m)` of front-bumper positions [m] outside which a
    /// road-aligned vehicle of `others` can change nothing in [`SafetyMonitor::check`] with
    /// `ego` now: behind the ego's rearmost point it neither overlaps it nor is ahead of it;
    /// beyond `ahead_m` it cannot overlap the ego, and its gap is larger than the smallest gap
    /// seen and its time-to-collision (closing at most at `v_ego − v_min`) longer than the
    /// smallest one seen. Checking only the vehicles inside gives the same figures and
    /// collisions bit for bit, whatever the rounding (the bound has [`BOUND_SLACK_M`] to
    /// spare); with no gap or time-to-collision seen yet it is unbounded ahead.
    pub fn fronts_that_matter_m(&self, ego: &Footprint, others: OthersBounds) -> (f64, f64) {
        let e = ego.road_extents();
        let closing_max_mps = ego.v_mps - others.v_min_mps;
        // Gaps beyond this cannot lower a minimum: the larger of the two gaps that matter.
        let ttc_gap_m = if closing_max_mps > 1e-6 {
            self.min_ttc_s * closing_max_mps * (1.0 + TTC_BOUND_SLACK)
        } else {
            0.0 // never closing: no time-to-collision at all
        };
        let gap_m = if self.min_gap_m >= ttc_gap_m {
            self.min_gap_m
        } else {
            ttc_gap_m
        };
        let behind_m = e.rearmost_m - BOUND_SLACK_M;
        let ahead_m = e.foremost_m + others.length_max_m + gap_m + BOUND_SLACK_M;
        // A NaN anywhere (never in a plausible run) bounds nothing.
        (
            if behind_m.is_nan() {
                f64::NEG_INFINITY
            } else {
                behind_m
            },
            if ahead_m.is_nan() {
                f64::INFINITY
            } else {
                ahead_m
            },
        )
    }

    /// Checks the ego against the other vehicles `(id, footprint)` at `time_s`; returns whether a
    /// new collision happened. A collision with the same vehicle is recorded once.
    pub fn check<B: std::borrow::Borrow<Footprint>>(
        &mut self,
        time_s: f64,
        ego: &Footprint,
        others: impl IntoIterator<Item = (u64, B)>,
    ) -> bool {
        let mut new_collision = false;
        let e_ego = ego.road_extents();
        for (id, other) in others {
            let other = other.borrow();
            let e_other = other.road_extents();
            if collides_with(ego, &e_ego, other, &e_other) {
                if !self.collisions.iter().any(|c| c.other_vehicle == id) {
                    self.collisions.push(Collision {
                        time_s,
                        other_vehicle: id,
                        ego_s_m: ego.pose.front_m(),
                    });
                    new_collision = true;
                }
                continue;
            }
            if let Some(gap) = gap_ahead_with_m(ego, &e_ego, other, &e_other) {
                self.min_gap_m = self.min_gap_m.min(gap);
                if let Some(ttc) = time_to_collision_s(gap, ego.v_mps, other.v_mps) {
                    self.min_ttc_s = self.min_ttc_s.min(ttc);
                }
            }
        }
        new_collision
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn car(front_m: f64, y_m: f64, v_mps: f64) -> Footprint {
        yawed(front_m, y_m, 0.0, v_mps)
    }

    fn yawed(front_m: f64, y_m: f64, yaw_rad: f64, v_mps: f64) -> Footprint {
        Footprint {
            pose: RoadPose::new(front_m, y_m, yaw_rad),
            length_m: 4.8,
            width_m: 1.85,
            v_mps,
        }
    }

    #[test]
    fn overlap_is_a_collision_adjacent_lane_is_not() {
        assert!(collides(&car(100.0, 0.0, 30.0), &car(103.0, 0.0, 20.0)));
        assert!(!collides(&car(100.0, 0.0, 30.0), &car(103.0, 3.5, 20.0)));
        assert!(!collides(&car(100.0, 0.0, 30.0), &car(110.0, 0.0, 20.0)));
        // mid lane change: half-way across, both lanes are touched
        assert!(collides(&car(100.0, 1.75, 30.0), &car(103.0, 3.5, 20.0)));
    }

    #[test]
    fn gap_and_ttc() {
        let ego = car(100.0, 0.0, 30.0);
        let lead = car(120.0, 0.0, 20.0);
        let gap = gap_ahead_m(&ego, &lead).unwrap();
        assert!((gap - 15.2).abs() < 1e-12);
        assert!((time_to_collision_s(gap, 30.0, 20.0).unwrap() - 1.52).abs() < 1e-12);
        assert_eq!(time_to_collision_s(gap, 20.0, 30.0), None);
        assert_eq!(gap_ahead_m(&ego, &car(90.0, 0.0, 1.0)), None);
    }

    #[test]
    fn monitor_records_each_collision_once_and_tracks_minima() {
        let mut m = SafetyMonitor::default();
        let ego = car(100.0, 0.0, 30.0);
        let far = car(150.0, 0.0, 25.0);
        assert!(!m.check(1.0, &ego, [(1, &far)]));
        assert!((m.min_gap_m - 45.2).abs() < 1e-9);
        assert!((m.min_ttc_s - 45.2 / 5.0).abs() < 1e-9);
        let hit = car(102.0, 0.0, 20.0);
        assert!(m.check(2.0, &ego, [(2, &hit)]));
        assert!(!m.check(2.1, &ego, [(2, &hit)]));
        assert_eq!(m.collisions.len(), 1);
        assert_eq!(m.collisions[0].other_vehicle, 2);
    }

    #[test]
    fn road_aligned_extents_are_the_bumpers_exactly() {
        let e = car(100.1, 5.25, 30.0).road_extents();
        assert_eq!(e.foremost_m, 100.1);
        assert_eq!(e.rearmost_m, 100.1 - 4.8);
        assert_eq!((e.lateral_m, e.lateral_half_m), (5.25, 0.5 * 1.85));
    }

    #[test]
    fn road_extents_are_the_rectangles_projections() {
        for yaw_rad in [-0.3, -0.05, 0.0, 0.02, 0.1, 0.7] {
            let f = yawed(250.0, 3.0, yaw_rad, 30.0);
            let (b, e) = (f.oriented_box(), f.road_extents());
            let (rx, ry) = (b.radius_along(&Vector2::x()), b.radius_along(&Vector2::y()));
            assert!(
                (e.foremost_m - (b.centre.x + rx)).abs() < 1e-12,
                "{yaw_rad}"
            );
            assert!(
                (e.rearmost_m - (b.centre.x - rx)).abs() < 1e-12,
                "{yaw_rad}"
            );
            assert!((e.lateral_half_m - ry).abs() < 1e-12, "{yaw_rad}");
            assert_eq!(e.lateral_m, b.centre.y);
        }
    }

    #[test]
    fn a_yawed_ego_is_checked_with_its_real_footprint() {
        // A car in the next lane, its right side 1.025 m left of the ego's centre line, beside
        // the ego's front. Road-aligned, the ego's left side is at 0.925 m: clear. Yawed 5° to
        // the left (a lane change), its front-left corner is at 2.4·sin 5° + 0.925·cos 5° =
        // 1.131 m, 8 cm behind the front bumper: inside the car.
        let other = car(103.0, 1.95, 25.0);
        assert!(!collides(&car(100.0, 0.0, 30.0), &other));
        let ego = yawed(100.0, 0.0, 5f64.to_radians(), 30.0);
        assert!(collides(&ego, &other));
        assert!(collides(&other, &ego));
        // Yawed to the right, the front swings away from it.
        assert!(!collides(
            &yawed(100.0, 0.0, -5f64.to_radians(), 30.0),
            &other
        ));
    }

    #[test]
    fn yawed_boxes_whose_road_bounds_overlap_can_be_clear() {
        // The ego yawed 5° left; a car ahead-left whose rear-right corner is inside the ego's
        // road-aligned bounds (foremost 100.08 m, left 1.131 m) but beyond the ego's rotated
        // front edge: the separating axis is the ego's heading.
        let ego = yawed(100.0, 0.0, 5f64.to_radians(), 30.0);
        let ahead_left = car(104.85, 1.95, 25.0);
        let (e, e_ahead) = (ego.road_extents(), ahead_left.road_extents());
        assert!(e.overlaps_laterally(&e_ahead) && e.overlaps_longitudinally(&e_ahead));
        assert!(!collides(&ego, &ahead_left));
        // Its rear is 3 cm behind the ego's foremost corner: the conservative gap is 0.
        assert_eq!(gap_ahead_m(&ego, &ahead_left), Some(0.0));
    }

    #[test]
    fn a_yawed_egos_gap_is_taken_from_its_foremost_corner() {
        let ego = yawed(100.0, 0.0, 5f64.to_radians(), 30.0);
        let lead = car(120.0, 0.0, 20.0);
        let gap = gap_ahead_m(&ego, &lead).unwrap();
        assert!(
            (gap - (15.2 - 0.925 * 5f64.to_radians().sin())).abs() < 1e-9,
            "{gap}"
        );
        // Road-aligned the car 1.95 m to the left is in no lane of the ego's; yawed 5°, the
        // ego's extent across the road (±1.131 m) reaches its lane.
        let left = car(120.0, 1.95, 20.0);
        assert_eq!(gap_ahead_m(&car(100.0, 0.0, 30.0), &left), None);
        assert!(gap_ahead_m(&ego, &left).is_some());
    }
}
