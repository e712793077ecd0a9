//! On-ramps with merging (opt-in: the preset's `ramp_merge`, `crate::traffic::merge`): each
//! interchange entry the route passes becomes a ramp whose vehicles arrive upstream, drive an
//! acceleration lane alongside lane 0 and merge into lane 0 only into an acceptable gap.
//!
//! Per step, after the route's own traffic has moved (so merges see this step's lane 0):
//! 1. from the front of each ramp's queue back, a vehicle fully alongside lane 0 merges if the
//!    gap is acceptable (it enters lane 0's list as an ordinary background vehicle);
//! 2. the others follow their ramp leader with the IDM and treat the end of the acceleration
//!    lane as a stopped obstacle (they wait there for a gap);
//! 3. arrivals at the ramp's upstream end, if free: one for each vehicle that left at the exit
//!    before it (balanced, the default), or one every `arrival_headway_s` (jittered).

use super::World;
use super::model::Lead;
use crate::Ego;
use crate::traffic::merge::{RampMergeParams, is_acceptable_gap};
use crate::traffic::{Vehicle, VehicleView, idm};

/// One on-ramp with its acceleration lane and the vehicles on it.
#[derive(Debug, Clone)]
pub(crate) struct Ramp {
    /// Start of the acceleration lane along the route \[m\] (where the entry used to insert).
    pub entry_m: f64,
    /// End of the acceleration lane \[m\].
    pub end_m: f64,
    /// Upstream end of the ramp, where arrivals appear (their rear) \[m\].
    pub arrival_m: f64,
    /// Position of the exit whose traffic this ramp gives back (balanced arrivals) \[m\].
    pub exit_m: f64,
    /// Balanced arrivals: vehicles that left at the exit and have not arrived yet.
    pub pending: u32,
    /// Fixed-headway arrivals: time of the next arrival \[s\].
    pub next_arrival_s: f64,
    /// Vehicles on the ramp, ascending front position.
    pub queue: Vec<Vehicle>,
}

impl Ramp {
    pub fn new(exit_m: f64, entry_m: f64, segment_end_m: f64, p: &RampMergeParams) -> Ramp {
        Ramp {
            exit_m,
            pending: 0,
            entry_m,
            end_m: (entry_m + p.acceleration_lane_m).min(segment_end_m - 1.0),
            arrival_m: entry_m - p.approach_m,
            next_arrival_s: 0.0,
            queue: Vec::new(),
        }
    }
}

impl World {
    /// Balanced arrivals: `n` vehicles left at the exit at `exit_m`; the ramp after it gets as
    /// many.
    pub(super) fn exit_taken(&mut self, exit_m: f64, n: u32) {
        if let Some(r) = self.ramps.iter_mut().find(|r| r.exit_m == exit_m) {
            r.pending += n;
        }
    }

    /// Moves the ramps by one step `dt_s` (see the module documentation).
    pub(super) fn step_ramps(&mut self, dt_s: f64) {
        let Some(p) = self.preset.ramp_merge else {
            return;
        };
        let mut ramps = std::mem::take(&mut self.ramps);
        for r in &mut ramps {
            // Outside the traffic window a ramp does nothing (and keeps no vehicles).
            if !self.overlaps_window(r.arrival_m, r.end_m) {
                r.queue.clear();
                continue;
            }
            self.merge_from(r);
            self.move_ramp(r, dt_s);
            self.arrive(r, &p);
        }
        self.ramps = ramps;
    }

    /// Step 1: merges, front vehicle first.
    fn merge_from(&mut self, r: &mut Ramp) {
        let mut k = r.queue.len();
        while k > 0 {
            k -= 1;
            let v = &r.queue[k];
            if v.rear_m() < r.entry_m || !self.is_merge_acceptable(v) {
                continue;
            }
            let mut v = r.queue.remove(k);
            v.lane = 0;
            v.cooldown_s = self.params.lane_change_cooldown_s;
            self.push_vehicle(v);
            self.stats.ramp_merges += 1;
        }
    }

    /// Whether `v` (on a ramp, alongside lane 0) may move into lane 0 now.
    fn is_merge_acceptable(&self, v: &Vehicle) -> bool {
        let list = &self.lanes[0];
        let p = list.partition_point(|&j| self.vehicles[j as usize].s_m <= v.s_m);
        // (front, rear, speed) of the nearest vehicle ahead and the nearest behind.
        let mut lead = list.get(p).map(|&j| {
            let l = &self.vehicles[j as usize];
            (l.s_m, l.rear_m(), l.v_mps)
        });
        let mut behind: Option<(f64, Option<usize>)> = p
            .checked_sub(1)
            .map(|q| (self.vehicles[list[q] as usize].s_m, Some(list[q] as usize)));
        let ego = self.ego.filter(|e| e.occupies(0));
        if let Some(e) = ego {
            if e.s_m > v.s_m {
                if lead.is_none_or(|(s, _, _)| e.s_m < s) {
                    lead = Some((e.s_m, e.rear_m(), e.v_mps));
                }
            } else if behind.is_none_or(|(s, _)| e.s_m > s) {
                behind = Some((e.s_m, None));
            }
        }
        let gap_ahead = lead.map(|(_, rear, _)| rear - v.s_m);
        let gap_behind = behind.map(|(front, _)| v.rear_m() - front);
        if gap_ahead.is_some_and(|g| g <= 0.0) || gap_behind.is_some_and(|g| g <= 0.0) {
            return false;
        }
        let v0 = self.desired_speed(v, v.s_m);
        let own_after = self.accel_in_lane(
            v,
            v0,
            0,
            lead.map(|(_, rear, lv)| Lead {
                gap_m: rear - v.s_m,
                v_mps: lv,
            }),
        );
        let me = Lead {
            gap_m: gap_behind.unwrap_or(f64::INFINITY),
            v_mps: v.v_mps,
        };
        let follower_after = behind.map(|(_, who)| match who {
            Some(j) => {
                let f = &self.vehicles[j];
                let v0f = self.desired_speed(f, f.s_m);
                self.follow_accel(f, self.lane_desired_speed(f, v0f, 0), Some(me))
            }
            None => ego_accel_behind(self, ego.as_ref(), me),
        });
        is_acceptable_gap(
            gap_ahead,
            gap_behind,
            own_after,
            follower_after,
            self.params.mobil.safe_decel_mps2,
        )
    }

    /// Step 2: IDM along the ramp, the acceleration lane's end a stopped obstacle.
    fn move_ramp(&mut self, r: &mut Ramp, dt_s: f64) {
        let n = r.queue.len();
        let mut acc = Vec::with_capacity(n);
        for k in 0..n {
            let v = &r.queue[k];
            let v0 = self.desired_speed(v, v.s_m);
            let lead = r.queue.get(k + 1).map(|l| Lead {
                gap_m: l.rear_m() - v.s_m,
                v_mps: l.v_mps,
            });
            let end = Lead {
                gap_m: r.end_m - v.s_m + v.idm.min_gap_m - self.params.stop_line_margin_m,
                v_mps: 0.0,
            };
            let a = self
                .follow_accel(v, v0, lead)
                .min(self.follow_accel(v, v0, Some(end)));
            acc.push(a);
        }
        for (v, a) in r.queue.iter_mut().zip(acc) {
            super::step::integrate_one(v, a, dt_s);
            v.cooldown_s -= dt_s;
        }
    }

    /// Step 3: an arrival when it is due and the ramp's upstream end is free.
    fn arrive(&mut self, r: &mut Ramp, p: &RampMergeParams) {
        let due = match p.arrival_headway_s {
            None => r.pending > 0,
            Some(_) => self.t_s >= r.next_arrival_s,
        };
        if !due {
            return;
        }
        let last = r.queue.first().map(|l| (l.rear_m(), l.v_mps));
        if last.is_some_and(|(rear, _)| rear - r.arrival_m < crate::map::TRUCK_LENGTH_M + 3.0) {
            return; // backed up to the ramp's start: the arrival waits
        }
        let mut v = self.random_vehicle(0, r.arrival_m);
        v.s_m = r.arrival_m + v.length_m;
        v.prev_s_m = v.s_m;
        let limit = self.map.road_at(r.entry_m).speed_limit_mps;
        let mut speed = p.entry_speed_factor * limit;
        if let Some((rear, lv)) = last {
            let gap = rear - v.s_m;
            speed = speed.min(
                (lv * lv + 2.0 * v.idm.comfortable_decel_mps2 * (gap - v.idm.min_gap_m)).sqrt(),
            );
        }
        v.v_mps = speed.min(v.max_speed_mps);
        r.queue.insert(0, v);
        match p.arrival_headway_s {
            None => r.pending -= 1,
            Some(h) => {
                let jitter = self.params.spacing_jitter;
                r.next_arrival_s = self.t_s + h * (1.0 + self.rng.uniform_in(-jitter, jitter));
            }
        }
    }

    /// Vehicles on the on-ramps (not yet merged; not in [`World::vehicles`]), in ramp order,
    /// each with lane 0 and the lateral position of an acceleration lane right of lane 0. Their
    /// id is `u32::MAX` until they merge (ids are given in creation order of route vehicles).
    pub fn ramp_vehicles(&self) -> impl Iterator<Item = VehicleView> + '_ {
        let y = -0.5 * self.map.lane_width_m;
        self.ramps
            .iter()
            .flat_map(|r| r.queue.iter())
            .map(move |v| VehicleView {
                id: v.id,
                kind: v.kind,
                scripted: false,
                lane: 0,
                from_lane: None,
                s_m: v.s_m,
                lateral_m: y,
                v_mps: v.v_mps,
                a_mps2: v.a_mps2,
                length_m: v.length_m,
                width_m: v.width_m,
            })
    }

    /// Number of vehicles on the on-ramps (waiting or driving to merge).
    pub fn ramp_vehicle_count(&self) -> usize {
        self.ramps.iter().map(|r| r.queue.len()).sum()
    }

    /// The acceleration lanes of the on-ramps, as (start, end) along the route \[m\].
    pub fn acceleration_lanes(&self) -> Vec<(f64, f64)> {
        self.ramps.iter().map(|r| (r.entry_m, r.end_m)).collect()
    }
}

/// The ego's acceleration behind `lead` (modelled, as in MOBIL, as a default IDM car at the
/// speed limit).
fn ego_accel_behind(w: &World, ego: Option<&Ego>, lead: Lead) -> f64 {
    let Some(e) = ego else { return 0.0 };
    let v0 = w.map.road_at(e.s_m).speed_limit_mps;
    idm::acceleration(
        &w.params.car_idm,
        e.v_mps,
        v0,
        Some((lead.gap_m, e.v_mps - lead.v_mps)),
    )
}
