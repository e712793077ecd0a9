//! The safety monitor: collisions (bounding-box overlap), gaps and time-to-collision, every step.

use serde::Serialize;

/// An axis-aligned footprint in road coordinates: `s` along the route [m], `y` lateral [m] (left
/// positive). Yaw during a lane change stays below a few degrees, so road-aligned boxes are used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// Front bumper position along the route [m].
    pub front_m: f64,
    /// Length [m].
    pub length_m: f64,
    /// Lateral position of the centre [m].
    pub y_m: f64,
    /// Width [m].
    pub width_m: f64,
    /// Longitudinal speed [m/s].
    pub v_mps: f64,
}

impl Footprint {
    fn rear_m(&self) -> f64 {
        self.front_m - self.length_m
    }
    fn overlaps_laterally(&self, other: &Footprint) -> bool {
        (self.y_m - other.y_m).abs() < 0.5 * (self.width_m + other.width_m)
    }
}

/// Whether two footprints overlap (a collision).
pub fn collides(a: &Footprint, b: &Footprint) -> bool {
    a.overlaps_laterally(b) && a.rear_m() < b.front_m && b.rear_m() < a.front_m
}

/// Bumper-to-bumper gap [m] from `ego` to `other` when `other` is ahead and overlaps laterally.
pub fn gap_ahead_m(ego: &Footprint, other: &Footprint) -> Option<f64> {
    (ego.overlaps_laterally(other) && other.front_m > ego.front_m)
        .then(|| other.rear_m() - ego.front_m)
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

impl SafetyMonitor {
    /// Checks the ego against the other vehicles `(id, footprint)` at `time_s`; returns whether a
    /// new collision happened. A collision with the same vehicle is recorded once.
    pub fn check<B: std::borrow::Borrow<Footprint>>(
        &mut self,
        time_s: f64,
        ego: &Footprint,
        others: impl IntoIterator<Item = (u64, B)>,
    ) -> bool {
        let mut new_collision = false;
        for (id, other) in others {
            let other = other.borrow();
            if collides(ego, other) {
                if !self.collisions.iter().any(|c| c.other_vehicle == id) {
                    self.collisions.push(Collision {
                        time_s,
                        other_vehicle: id,
                        ego_s_m: ego.front_m,
                    });
                    new_collision = true;
                }
                continue;
            }
            if let Some(gap) = gap_ahead_m(ego, other) {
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
        Footprint {
            front_m,
            length_m: 4.8,
            y_m,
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
}
