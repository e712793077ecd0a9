//! Where traffic enters and leaves the route: inflow points that keep the preset density and
//! sinks at the downstream end, diverges, lane drops and exits.
//!
//! Rules (from the map and preset):
//! - every lane stretch gets a `LaneStart` source at its start;
//! - where the next segment's spacing is smaller (denser, e.g. arterial → on_ramp → highway),
//!   each continuing lane gets a `FillHole` source at the boundary (mainline traffic joining);
//! - where it is larger (sparser), vehicles crossing the boundary leave with probability
//!   `1 − spacing_before / spacing_after` (they stay on the road the route turns off);
//! - every highway exit the route passes: lane-0 vehicles leave with the exit's share, and a
//!   `FillHole` source 100 m downstream (the interchange's on-ramp) refills lane 0 — or, with
//!   the preset's `ramp_merge`, an on-ramp there whose vehicles merge into gaps (`ramps.rs`);
//! - every lane stretch ends in a sink that removes all (route end, diverge; for a lane drop
//!   only vehicles that failed to merge and reached its end).

use serde::Serialize;

use super::World;
use crate::map::VehicleKind;

/// Distance downstream of an exit at which its entry source sits \[m\].
pub const EXIT_ENTRY_OFFSET_M: f64 = 100.0;

/// How a source decides to insert.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SourceKind {
    /// Start of a lane stretch: insert when the vehicle ahead is a (jittered) spacing away.
    LaneStart,
    /// Inside a lane: insert when there is at least a spacing free both ahead and behind.
    FillHole,
}

/// An inflow point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Source {
    /// Lane.
    pub lane: u8,
    /// Position of the inserted vehicle's rear bumper \[m\].
    pub s_m: f64,
    /// Spacing to keep [m per vehicle]: front-to-front distance.
    pub spacing_m: f64,
    /// Rule.
    pub kind: SourceKind,
    /// Spacing required for the next insertion (jittered) \[m\].
    pub next_spacing_m: f64,
}

/// A point where vehicles in one lane leave the route.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sink {
    /// Lane.
    pub lane: u8,
    /// Position \[m\]: a vehicle whose front crosses it may leave.
    pub s_m: f64,
    /// Probability that a crossing vehicle leaves.
    pub leave_probability: f64,
}

impl World {
    pub(super) fn build_boundaries(&mut self) {
        let map = &self.map;
        let mut sources = Vec::new();
        let mut sinks = Vec::new();
        let mut ramps = Vec::new();
        for lane in 0..map.max_lanes() {
            for iv in map.lane_intervals(lane) {
                sinks.push(Sink {
                    lane,
                    s_m: iv.end_m,
                    leave_probability: 1.0,
                });
                if let Some(sp) = self.preset.spacing_m {
                    let spacing_m = sp.for_kind(map.segment_at(iv.start_m).kind);
                    sources.push(Source {
                        lane,
                        s_m: iv.start_m,
                        spacing_m,
                        kind: SourceKind::LaneStart,
                        next_spacing_m: spacing_m,
                    });
                }
            }
        }
        if let Some(sp) = self.preset.spacing_m {
            for w in map.segments.windows(2) {
                let (a, b) = (&w[0], &w[1]);
                let (sa, sb) = (sp.for_kind(a.kind), sp.for_kind(b.kind));
                for lane in 0..a.lanes.min(b.lanes) {
                    if sb < sa {
                        sources.push(Source {
                            lane,
                            s_m: b.start_m,
                            spacing_m: sb,
                            kind: SourceKind::FillHole,
                            next_spacing_m: sb,
                        });
                    } else if sb > sa {
                        sinks.push(Sink {
                            lane,
                            s_m: b.start_m,
                            leave_probability: 1.0 - sa / sb,
                        });
                    }
                }
            }
            for seg in &map.segments {
                for e in &seg.exits {
                    sinks.push(Sink {
                        lane: 0,
                        s_m: e.at_m,
                        leave_probability: e.exit_share,
                    });
                    let at = e.at_m + EXIT_ENTRY_OFFSET_M;
                    if let Some(rm) = self.preset.ramp_merge {
                        if at < seg.end_m {
                            ramps.push(super::ramps::Ramp::new(e.at_m, at, seg.end_m, &rm));
                        }
                    } else if at < seg.end_m {
                        let spacing_m = sp.for_kind(seg.kind);
                        sources.push(Source {
                            lane: 0,
                            s_m: at,
                            spacing_m,
                            kind: SourceKind::FillHole,
                            next_spacing_m: spacing_m,
                        });
                    }
                }
            }
        }
        // Deterministic order: by lane, then position.
        sources.sort_by(|a, b| a.lane.cmp(&b.lane).then(a.s_m.total_cmp(&b.s_m)));
        sinks.sort_by(|a, b| a.lane.cmp(&b.lane).then(a.s_m.total_cmp(&b.s_m)));
        self.sources = sources;
        self.sinks = sinks;
        self.ramps = ramps;
    }

    /// Removes vehicles whose front crossed a sink this step (with the sink's probability).
    pub(super) fn apply_sinks(&mut self) {
        self.remove.clear();
        self.remove.resize(self.vehicles.len(), false);
        let mut any = false;
        for k in 0..self.sinks.len() {
            let sink = self.sinks[k];
            let mut taken = 0u32;
            let list = &self.lanes[sink.lane as usize];
            let start = list.partition_point(|&j| self.vehicles[j as usize].s_m < sink.s_m);
            for &j in &list[start..] {
                let v = &self.vehicles[j as usize];
                if v.prev_s_m >= sink.s_m {
                    // Order in a lane is by position: later entries crossed earlier, if at all.
                    if v.s_m - sink.s_m > 100.0 {
                        break;
                    }
                    continue;
                }
                if v.lane != sink.lane || self.remove[j as usize] {
                    continue;
                }
                let p = sink.leave_probability;
                if p >= 1.0 || (p > 0.0 && self.rng.bernoulli(p)) {
                    self.remove[j as usize] = true;
                    any = true;
                    taken += u32::from(p < 1.0);
                }
            }
            if taken > 0 && !self.ramps.is_empty() {
                self.exit_taken(sink.s_m, taken);
            }
        }
        if any {
            self.compact();
        }
    }

    /// Drops the vehicles marked in `self.remove`, keeping creation order and lane order.
    pub(super) fn compact(&mut self) {
        let mut new_index = vec![u32::MAX; self.vehicles.len()];
        let mut n = 0u32;
        for (i, &r) in self.remove.iter().enumerate() {
            if !r {
                new_index[i] = n;
                n += 1;
            }
        }
        let removed = self.vehicles.len() - n as usize;
        let mut i = 0;
        let remove = &self.remove;
        self.vehicles.retain(|_| {
            let keep = !remove[i];
            i += 1;
            keep
        });
        // The route hints of the vehicles that were there at the last lookups (the rest have
        // none yet), as the vehicles.
        let mut i = 0;
        self.route_hints.retain(|_| {
            let keep = !remove.get(i).copied().unwrap_or(false);
            i += 1;
            keep
        });
        for list in &mut self.lanes {
            list.retain_mut(|j| {
                let m = new_index[*j as usize];
                *j = m;
                m != u32::MAX
            });
        }
        self.stats.removed += removed as u64;
    }

    /// Inserts vehicles where sources have room.
    pub(super) fn apply_sources(&mut self) {
        let jitter = self.params.spacing_jitter;
        for k in 0..self.sources.len() {
            let src = self.sources[k];
            if !self.in_window(src.s_m) {
                continue;
            }
            if let Some(v) = self.try_insert(&src) {
                self.push_vehicle(v);
                let spacing = src.spacing_m * (1.0 + self.rng.uniform_in(-jitter, jitter));
                self.sources[k].next_spacing_m = spacing;
            }
        }
    }

    /// A vehicle for `src` if there is room now; its speed is one it can hold behind its leader.
    pub(super) fn try_insert(&mut self, src: &Source) -> Option<crate::traffic::Vehicle> {
        let lane = src.lane;
        let list = &self.lanes[lane as usize];
        let p = list.partition_point(|&j| self.vehicles[j as usize].s_m < src.s_m);
        // Leader: first vehicle whose front is at or past the source (the ego if nearer).
        let mut lead: Option<(f64, f64, f64)> = list.get(p).map(|&j| {
            let l = &self.vehicles[j as usize];
            (l.s_m, l.rear_m(), l.v_mps)
        });
        let mut behind: Option<f64> = p
            .checked_sub(1)
            .map(|q| self.vehicles[list[q] as usize].s_m);
        if let Some(e) = self.ego.filter(|e| e.occupies(lane)) {
            if e.s_m >= src.s_m {
                if lead.is_none_or(|(s, _, _)| e.s_m < s) {
                    lead = Some((e.s_m, e.rear_m(), e.v_mps));
                }
            } else if behind.is_none_or(|b| e.s_m > b) {
                behind = Some(e.s_m);
            }
        }
        if src.kind == SourceKind::FillHole && behind.is_some_and(|b| src.s_m - b < src.spacing_m) {
            return None;
        }
        // Peek at the attributes without consuming randomness unless we insert: decide on room
        // with a car's length first (a truck needs a little more, checked below).
        let min_front_gap = src.next_spacing_m;
        if let Some((ls, _, _)) = lead
            && ls - src.s_m < min_front_gap
        {
            return None;
        }
        let mut v = self.random_vehicle(lane, src.s_m);
        v.s_m = src.s_m + v.length_m;
        v.prev_s_m = v.s_m;
        let v0 = self.desired_speed(&v, v.s_m);
        let speed = match lead {
            Some((_, rear, lv)) => {
                let gap = rear - v.s_m;
                if gap <= v.idm.min_gap_m {
                    return None;
                }
                let v_gap = (gap - v.idm.min_gap_m) / v.idm.time_headway_s;
                v0.min(v_gap).min(lv + 0.5 * v_gap)
            }
            None => v0,
        };
        v.v_mps = speed.max(0.0);
        if v.kind == VehicleKind::Truck && v.v_mps > v.max_speed_mps {
            v.v_mps = v.max_speed_mps;
        }
        Some(v)
    }
}
