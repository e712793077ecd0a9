//! The traffic window (opt-in): background traffic is simulated only in a stretch of road
//! around the ego, `[ego_s − behind_m, ego_s + ahead_m]` in route coordinates, instead of on the
//! whole route. Off (the default, `World::new`), nothing here runs and the world is what it was.
//!
//! With the window on:
//! - the initial population (`World::populate`) keeps only the vehicles inside the window;
//! - every step, after the traffic moved, background vehicles whose front left the window are
//!   removed (scripted vehicles of the map are always simulated, never removed by the window);
//! - inflow sources and on-ramps outside the window do nothing; inside they work as without the
//!   window; sinks work everywhere (outside the window only scripted vehicles can reach them);
//! - the edges keep the preset's density, each by a gap rule (per lane, a spacing jittered as
//!   `populate` does, for the segment kind at the edge):
//!   - front edge: as it advances into road, when the frontmost vehicle of the lane is at least
//!     a spacing behind it, a vehicle is placed with its front at the edge, at a speed it can
//!     hold (`populate`'s speed for the spacing; nothing is simulated ahead of it), but only if
//!     that speed is below the edge's own speed: the advancing edge overtakes slower traffic,
//!     faster traffic would have driven away already;
//!   - rear edge: when the rearmost vehicle of the lane is at least a spacing ahead of the
//!     edge, a vehicle is placed with its rear at the edge, at an IDM-consistent speed behind its
//!     leader (the rule of a lane-start source), but only if that speed is above the edge's
//!     speed: traffic from behind catches up with the ego's surroundings, slower traffic would
//!     have fallen behind;
//!   - no vehicle is placed overlapping another vehicle or the ego, where its lane does not exist
//!     along its whole length, or where the vehicle behind it could not stop behind it at its
//!     comfortable deceleration.
//! - The attributes of edge vehicles come from their own random stream (derived from the seed),
//!   so a run is bit-identical on rerun.
//!
//! The window follows the ego handed to [`World::step`]; without an ego it stays where the map's
//! ego starts.

use super::{World, WorldError};
use crate::rng::Rng;
use crate::traffic::Vehicle;

/// Mixed into the seed for the stream of the vehicles placed at the window's edges.
const WINDOW_STREAM: u64 = 0x7769_6E64_6F77_5F31;

/// Largest window extent accepted either way \[m\] (longer than any route of `maps/`).
pub const MAX_WINDOW_M: f64 = 1.0e6;

/// How far around the ego the traffic is simulated, in route coordinates.
///
/// Defaults (ahead 1000 m, behind 500 m), chosen against what looks at the traffic: the
/// planner's observation sees vehicles within 250 m ahead and 150 m behind (`sensor_ahead_m`,
/// `sensor_behind_m` of the harness's `CoSimParams`), its 10 s horizon covers at most 10 s ×
/// the highway limit ≈ 300 m, the recorder's `/scene` reaches 300 m at most, the safety monitor
/// only the ego's neighbours. Ahead is 4 × the sensor range so that the edge's disturbances (a
/// vehicle that leaves at the front no longer brakes its follower; a vehicle placed there starts
/// at its spacing's speed) reach the sensor range only after travelling 750 m upstream through
/// the traffic, and so that queues at signals and lane drops form ahead of the ego as they
/// would. Behind is 3 × the rear sensor range: traffic from behind that overtakes the ego has
/// driven 350 m in the simulated traffic before the ego sees it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrafficWindow {
    /// Extent ahead of the ego's front bumper \[m\]; finite, > 0.
    pub ahead_m: f64,
    /// Extent behind the ego's front bumper \[m\]; finite, > 0.
    pub behind_m: f64,
    /// Length inside each edge over which the traffic stream's speed is averaged \[m\]; a
    /// vehicle placed at an edge is never faster than that mean (when there are vehicles
    /// there); finite, > 0.
    #[serde(default = "default_edge_sample_m")]
    pub edge_sample_m: f64,
}

fn default_edge_sample_m() -> f64 {
    TrafficWindow::default().edge_sample_m
}

impl Default for TrafficWindow {
    fn default() -> Self {
        Self {
            ahead_m: 2000.0,
            behind_m: 500.0,
            edge_sample_m: 300.0,
        }
    }
}

impl TrafficWindow {
    /// Checks the extents: finite, > 0 and at most [`MAX_WINDOW_M`].
    pub fn validate(&self) -> Result<(), WorldError> {
        for (name, x) in [
            ("ahead_m", self.ahead_m),
            ("behind_m", self.behind_m),
            ("edge_sample_m", self.edge_sample_m),
        ] {
            if !(x.is_finite() && x > 0.0 && x <= MAX_WINDOW_M) {
                return Err(WorldError::BadWindow {
                    problem: format!("{name} = {x} m"),
                    allowed: format!("a finite extent > 0 m and <= {MAX_WINDOW_M} m"),
                });
            }
        }
        Ok(())
    }
}

/// The window's state in a world.
#[derive(Debug, Clone)]
pub(super) struct WindowState {
    pub params: TrafficWindow,
    /// The ego's front position the window is centred on \[m\].
    pub center_m: f64,
    /// Speed of the edges over the last step [m/s] (the window's displacement / step).
    pub edge_speed_mps: f64,
    /// Per lane: front-to-front spacing \[m\] the next vehicle at the front edge needs.
    pub front_spacing_m: Vec<f64>,
    /// Per lane: the same at the rear edge \[m\].
    pub rear_spacing_m: Vec<f64>,
    /// Stream of the vehicles placed at the edges.
    pub rng: Rng,
}

impl WindowState {
    pub fn new(params: TrafficWindow, center_m: f64, lanes: usize, seed: u64) -> Self {
        Self {
            params,
            center_m,
            edge_speed_mps: 0.0,
            front_spacing_m: vec![f64::NAN; lanes],
            rear_spacing_m: vec![f64::NAN; lanes],
            rng: Rng::seed_from_u64(seed ^ WINDOW_STREAM),
        }
    }

    /// `[rear, front]` edges \[m\].
    pub fn bounds_m(&self) -> (f64, f64) {
        (
            self.center_m - self.params.behind_m,
            self.center_m + self.params.ahead_m,
        )
    }
}

impl World {
    /// The traffic window in use, if any.
    pub fn traffic_window(&self) -> Option<TrafficWindow> {
        self.window.as_ref().map(|w| w.params)
    }

    /// The stretch `[rear, front]` \[m\] in which background traffic is simulated now: the
    /// window around the ego, or the whole real line without a window.
    pub fn simulated_range_m(&self) -> (f64, f64) {
        self.window
            .as_ref()
            .map_or((f64::NEG_INFINITY, f64::INFINITY), WindowState::bounds_m)
    }

    /// Whether position `s_m` is inside the window (always, without one).
    pub(super) fn in_window(&self, s_m: f64) -> bool {
        let (lo, hi) = self.simulated_range_m();
        (lo..=hi).contains(&s_m)
    }

    /// Whether the stretch `[from_m, to_m]` overlaps the window (always, without one).
    pub(super) fn overlaps_window(&self, from_m: f64, to_m: f64) -> bool {
        let (lo, hi) = self.simulated_range_m();
        to_m >= lo && from_m <= hi
    }

    /// The leader the frontmost vehicle of a lane follows with the window on: the traffic
    /// beyond the front edge, which is not simulated, as a vehicle at the speed of `v` whose
    /// rear is at the front edge or one preset spacing (less a car's length) ahead of `v`,
    /// whichever is farther. Without it the front of the window would be an open end: the
    /// frontmost vehicles would accelerate to their desired speeds and the traffic in the window
    /// would thin out from the front as a rarefaction wave, whereas the road ahead carries the
    /// preset's density. `None` without a window (the frontmost vehicle has no leader) and for
    /// scripted vehicles.
    pub(super) fn phantom_lead(&self, v: &Vehicle) -> Option<super::model::Lead> {
        let w = self.window.as_ref()?;
        if v.scripted.is_some() {
            return None; // scripted vehicles drive as without the window
        }
        let spacing = self
            .preset
            .spacing_m?
            .for_kind(self.map.segment_at(v.s_m).kind);
        let (_, hi) = w.bounds_m();
        Some(super::model::Lead {
            gap_m: (hi - v.s_m).max(spacing - crate::map::CAR_LENGTH_M),
            v_mps: v.v_mps,
        })
    }

    /// Moves the window to the ego handed to this step (start of a step).
    pub(super) fn follow_ego(&mut self, dt_s: f64) {
        let Some(s) = self.ego.map(|e| e.s_m) else {
            if let Some(w) = self.window.as_mut() {
                w.edge_speed_mps = 0.0;
            }
            return;
        };
        if let Some(w) = self.window.as_mut() {
            w.edge_speed_mps = (s - w.center_m) / dt_s;
            w.center_m = s;
        }
    }

    /// End of a step: removes background vehicles outside the window and fills the edges.
    pub(super) fn apply_window(&mut self) {
        if self.window.is_none() {
            return;
        }
        self.remove_outside_window();
        let Some(spacing) = self.preset.spacing_m else {
            return;
        };
        // The edge vehicles draw from the window's stream, not the world's.
        let Some(mut w) = self.window.take() else {
            return;
        };
        std::mem::swap(&mut self.rng, &mut w.rng);
        let (lo, hi) = w.bounds_m();
        let jitter = self.params.spacing_jitter;
        for lane in 0..self.lanes.len() {
            for (edge, at) in [(Edge::Front, hi), (Edge::Rear, lo)] {
                let sp = spacing.for_kind(self.map.segment_at(at.max(0.0)).kind);
                let slot = match edge {
                    Edge::Front => &mut w.front_spacing_m[lane],
                    Edge::Rear => &mut w.rear_spacing_m[lane],
                };
                if slot.is_nan() {
                    *slot = sp * (1.0 + self.rng.uniform_in(-jitter, jitter));
                }
                let at_edge = EdgeState {
                    at_m: at,
                    need_m: *slot,
                    spacing_m: sp,
                    speed_mps: w.edge_speed_mps,
                    sample_m: w.params.edge_sample_m,
                };
                let placed = match edge {
                    Edge::Front => self.front_vehicle(lane as u8, &at_edge),
                    Edge::Rear => self.rear_vehicle(lane as u8, &at_edge),
                };
                if let Some(v) = placed {
                    self.push_vehicle(v);
                    let slot = match edge {
                        Edge::Front => &mut w.front_spacing_m[lane],
                        Edge::Rear => &mut w.rear_spacing_m[lane],
                    };
                    *slot = sp * (1.0 + self.rng.uniform_in(-jitter, jitter));
                }
            }
        }
        std::mem::swap(&mut self.rng, &mut w.rng);
        self.window = Some(w);
    }

    /// Marks and drops the background vehicles whose front is outside the window.
    fn remove_outside_window(&mut self) {
        let (lo, hi) = self.simulated_range_m();
        self.remove.clear();
        let mut any = false;
        for v in &self.vehicles {
            let out = v.scripted.is_none() && !(lo..=hi).contains(&v.s_m);
            self.remove.push(out);
            any |= out;
        }
        if any {
            self.compact();
        }
    }

    /// Where lane `lane` can take a vehicle with its rear at `rear_m` and its front at
    /// `front_m`: the lane exists along the whole vehicle, and not within a metre of its end.
    fn lane_takes(&self, lane: u8, rear_m: f64, front_m: f64) -> bool {
        self.map
            .lane_interval_at(lane, rear_m)
            .is_some_and(|iv| front_m < iv.end_m - 1.0)
    }

    /// The vehicle nearest behind `rear_m` in `lane` (its front at or behind `rear_m`), or the
    /// ego if nearer: (front \[m\], speed [m/s], comfortable deceleration [m/s²], standstill
    /// gap \[m\]).
    fn follower_at(&self, lane: u8, rear_m: f64) -> Option<(f64, f64, f64, f64)> {
        let list = &self.lanes[lane as usize];
        let p = list.partition_point(|&j| self.vehicles[j as usize].s_m <= rear_m);
        let mut f = p.checked_sub(1).map(|q| {
            let v = &self.vehicles[list[q] as usize];
            (
                v.s_m,
                v.v_mps,
                v.idm.comfortable_decel_mps2,
                v.idm.min_gap_m,
            )
        });
        if let Some(e) = self.ego.filter(|e| e.occupies(lane))
            && e.s_m <= rear_m
            && f.is_none_or(|(s, ..)| e.s_m > s)
        {
            let p = &self.params.car_idm;
            f = Some((e.s_m, e.v_mps, p.comfortable_decel_mps2, p.min_gap_m));
        }
        f
    }

    /// Mean speed [m/s] of the vehicles in `lane` whose front is in `[from_m, to_m]`, if any:
    /// the speed of the traffic stream at an edge.
    fn stream_speed_mps(&self, lane: u8, from_m: f64, to_m: f64) -> Option<f64> {
        let list = &self.lanes[lane as usize];
        let a = list.partition_point(|&j| self.vehicles[j as usize].s_m < from_m);
        let b = list.partition_point(|&j| self.vehicles[j as usize].s_m <= to_m);
        let n = b.saturating_sub(a);
        (n > 0).then(|| {
            list[a..b]
                .iter()
                .map(|&j| self.vehicles[j as usize].v_mps)
                .sum::<f64>()
                / n as f64
        })
    }

    /// Whether the vehicle behind `v` (if any) can stop behind it at its comfortable
    /// deceleration, and nothing overlaps `v`'s length in its lane, the ego included.
    fn is_safe_placement(&self, v: &Vehicle) -> bool {
        if !self.is_clear(v.lane, v.rear_m(), v.s_m) {
            return false;
        }
        if let Some(e) = self.ego.filter(|e| e.occupies(v.lane))
            && e.s_m > v.rear_m()
            && e.rear_m() < v.s_m
        {
            return false;
        }
        match self.follower_at(v.lane, v.rear_m()) {
            None => true,
            Some((front, vf, b, s0)) => {
                follower_can_stop_behind(v.rear_m() - front, vf, v.v_mps, b, s0)
            }
        }
    }

    /// A vehicle for the front edge in `lane` if the frontmost vehicle there is at least the
    /// edge's `need_m` behind it and the new one would be slower than the edge.
    fn front_vehicle(&mut self, lane: u8, edge: &EdgeState) -> Option<Vehicle> {
        let hi_m = edge.at_m;
        let list = &self.lanes[lane as usize];
        let mut frontmost = list.last().map(|&j| self.vehicles[j as usize].s_m);
        if let Some(e) = self.ego.filter(|e| e.occupies(lane)) {
            frontmost = Some(frontmost.map_or(e.s_m, |f| f.max(e.s_m)));
        }
        if frontmost.is_some_and(|f| hi_m - f < edge.need_m) {
            return None;
        }
        if !self.lane_takes(lane, hi_m - crate::map::TRUCK_LENGTH_M, hi_m) {
            return None;
        }
        let mut v = self.random_vehicle(lane, hi_m);
        let v_cap = spacing_speed_mps(
            edge.spacing_m - v.length_m,
            v.idm.min_gap_m,
            v.idm.time_headway_s,
        );
        v.v_mps = self.desired_speed(&v, hi_m).min(v_cap);
        if let Some(cap) = self.stop_behind_scripted_cap(&v) {
            v.v_mps = v.v_mps.min(cap);
        }
        if let Some(vs) = self.stream_speed_mps(lane, hi_m - edge.sample_m, hi_m) {
            v.v_mps = v.v_mps.min(vs);
        }
        (v.v_mps < edge.speed_mps && self.is_safe_placement(&v)).then_some(v)
    }

    /// A vehicle for the rear edge in `lane` if the rearmost vehicle there is at least the
    /// edge's `need_m` ahead of it and the new one would be faster than the edge.
    fn rear_vehicle(&mut self, lane: u8, edge: &EdgeState) -> Option<Vehicle> {
        let lo_m = edge.at_m;
        if !self.lane_takes(lane, lo_m, lo_m + crate::map::TRUCK_LENGTH_M) {
            return None;
        }
        let src = super::Source {
            lane,
            s_m: lo_m,
            spacing_m: edge.spacing_m,
            kind: super::SourceKind::LaneStart,
            next_spacing_m: edge.need_m,
        };
        let mut v = self.try_insert(&src)?;
        if let Some(vs) = self.stream_speed_mps(lane, lo_m, lo_m + edge.sample_m) {
            v.v_mps = v.v_mps.min(vs);
        }
        (v.v_mps > edge.speed_mps && self.is_safe_placement(&v)).then_some(v)
    }
}

/// One edge of the window in one lane, this step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct EdgeState {
    /// The edge's position \[m\].
    at_m: f64,
    /// Front-to-front distance \[m\] the lane's nearest vehicle must have to the edge.
    need_m: f64,
    /// The preset's spacing for the segment kind at the edge \[m\].
    spacing_m: f64,
    /// The edge's speed [m/s].
    speed_mps: f64,
    /// [`TrafficWindow::edge_sample_m`] \[m\].
    sample_m: f64,
}

/// Which edge of the window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Edge {
    Front,
    Rear,
}

/// The speed [m/s] a vehicle can hold with a bumper gap `gap_m` to its leader: (gap − s0) / T,
/// never negative (`populate`'s speed for a spacing).
fn spacing_speed_mps(gap_m: f64, min_gap_m: f64, time_headway_s: f64) -> f64 {
    ((gap_m - min_gap_m) / time_headway_s).max(0.0)
}

/// Whether a follower at speed `vf` [m/s] with bumper gap `gap_m` to a leader at `vl` [m/s] can
/// keep `s0` \[m\] to it braking at most `b` [m/s²]: vf ≤ vl or (vf² − vl²) / (2 (gap − s0)) ≤ b,
/// and the gap is positive.
fn follower_can_stop_behind(gap_m: f64, vf: f64, vl: f64, b: f64, s0: f64) -> bool {
    if gap_m <= 0.0 {
        return false;
    }
    if vf <= vl {
        return true;
    }
    let room = gap_m - s0;
    room > 0.0 && (vf * vf - vl * vl) / (2.0 * room) <= b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follower_rule() {
        assert!(follower_can_stop_behind(10.0, 10.0, 10.0, 1.5, 2.0));
        assert!(!follower_can_stop_behind(-0.1, 0.0, 10.0, 1.5, 2.0));
        // 20 → 10 m/s over 100 m: 300 / 196 ≈ 1.53 m/s² > 1.5
        assert!(!follower_can_stop_behind(100.0, 20.0, 10.0, 1.5, 2.0));
        assert!(follower_can_stop_behind(110.0, 20.0, 10.0, 1.5, 2.0));
    }

    #[test]
    fn bad_extents_are_rejected() {
        for (a, b) in [
            (-1.0, 500.0),
            (1000.0, f64::NAN),
            (f64::INFINITY, 1.0),
            (0.0, 1.0),
        ] {
            let w = TrafficWindow {
                ahead_m: a,
                behind_m: b,
                ..TrafficWindow::default()
            };
            let e = w.validate().unwrap_err().to_string();
            assert!(e.contains("allowed"), "{e}");
        }
        TrafficWindow::default().validate().unwrap();
    }
}
