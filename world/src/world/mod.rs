//! The traffic world: the map, the traffic on it, signals, and the ego as an obstacle.
//!
//! Storage: all traffic vehicles in one vector (creation order = id order); per lane a vector of
//! indices into it, sorted by front position (ascending). A vehicle changing lanes is listed in
//! both lanes. Leaders and followers are the neighbours in those lists (O(1) while sweeping a
//! lane, O(log n) by binary search from an arbitrary position); the lists are re-sorted after
//! each step by insertion sort, which is O(n) since order barely changes.

mod boundary;
mod interval_sweep;
mod model;
mod prune;
mod queries;
mod ramps;
mod route_index;
mod script;
mod step;
mod window;

use crate::Ego;
use crate::map::{Map, VehicleKind};
use crate::rng::Rng;
use crate::traffic::{TrafficParams, TrafficPreset, Vehicle, VehicleId};

pub use boundary::{Sink, Source, SourceKind};
pub use queries::TrafficExtremes;
pub use window::{MAX_WINDOW_M, TrafficWindow};

/// Mixed into the seed for the driver-noise stream.
const NOISE_STREAM: u64 = 0x6E6F_6973_655F_7331;

/// Default step \[s\].
pub const DEFAULT_STEP_S: f64 = 0.1;

/// Errors from stepping the world with bad input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorldError {
    /// The step is not a positive finite time.
    #[error("step dt = {dt_s} s is not allowed; allowed: a finite step > 0 and <= 1 s")]
    BadStep {
        /// The step given \[s\].
        dt_s: f64,
    },
    /// A hand-placed vehicle is not possible.
    #[error("cannot spawn vehicle: {problem}; allowed: {allowed}")]
    BadSpawn {
        /// What is wrong.
        problem: String,
        /// What would be accepted.
        allowed: String,
    },
    /// The ego state has a non-finite value or an impossible lane.
    #[error("ego state rejected: {problem}; allowed: {allowed}")]
    BadEgo {
        /// What is wrong.
        problem: String,
        /// What would be accepted.
        allowed: String,
    },
    /// The traffic window's extents are not possible.
    #[error("traffic window rejected: {problem}; allowed: {allowed}")]
    BadWindow {
        /// What is wrong.
        problem: String,
        /// What would be accepted.
        allowed: String,
    },
}

/// Counters over the world's life.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct WorldStats {
    /// Steps taken.
    pub steps: u64,
    /// Σ over steps of traffic vehicles updated (the benchmark's unit).
    pub vehicle_updates: u64,
    /// Vehicles created (initial population, inflow, scripted).
    pub spawned: u64,
    /// Vehicles that left (downstream end, diverges, exits).
    pub removed: u64,
    /// Traffic lane changes begun.
    pub lane_changes: u64,
    /// Vehicles merged from on-ramps into lane 0 (only with the preset's `ramp_merge`).
    pub ramp_merges: u64,
}

/// The traffic world.
#[derive(Debug, Clone)]
pub struct World {
    map: Map,
    params: TrafficParams,
    preset: TrafficPreset,
    t_s: f64,
    vehicles: Vec<Vehicle>,
    /// Per lane: indices into `vehicles`, ascending front position.
    lanes: Vec<Vec<u32>>,
    sources: Vec<Source>,
    sinks: Vec<Sink>,
    /// On-ramps with merging (only with the preset's `ramp_merge`).
    ramps: Vec<ramps::Ramp>,
    rng: Rng,
    /// The run's seed (streams of the opt-in disturbance models derive from it without touching
    /// `rng`).
    seed: u64,
    /// Run-time state of each scripted vehicle of the map (by index in `map.scripted`).
    scripts: Vec<script::ScriptRun>,
    /// Stream of the driver noise (seeded from `seed`; drawn only when the preset has noise).
    noise_rng: Rng,
    next_id: u32,
    ego: Option<Ego>,
    stats: WorldStats,
    /// Scratch: per-vehicle acceleration of the current step.
    acc: Vec<f64>,
    /// Scratch: per-vehicle desired speed [m/s] of the current step, at its position before
    /// integration (computed once per step; the accelerations and every lane-change decision
    /// of the step read it).
    v0: Vec<f64>,
    /// Scratch: per-vehicle signal obstacle of the current step ([`World::signal_obstacle`] at
    /// its position before integration; the same in every lane, so found once per step).
    signal_lead: Vec<Option<model::Lead>>,
    /// Scratch: every signal's state in the current step (`model::signal_states`).
    signal_states: Vec<crate::map::SignalState>,
    /// The segment and next-signal lookups of the step (`route_index.rs`).
    route: route_index::RouteIndex,
    /// Per segment of the map, what the desired speed reads of it: limits, end, and the
    /// desired speed up to which no curve there lowers it (`model::SegmentSpeeds`; the map and
    /// the parameters never change in a world).
    segment_speeds: Vec<model::SegmentSpeeds>,
    /// Scratch: per lane, the front positions \[m\] of the vehicles in `lanes` (same order),
    /// mirrored while lane changes are decided so that the neighbour searches read one
    /// contiguous array instead of the vehicles.
    lane_s: Vec<Vec<f64>>,
    /// Scratch: per vehicle, where its front position falls in `lane_s` of the lane to its
    /// right, its own lane and the lane to its left (`partition_point(x < s)` when mirrored;
    /// in its own lane its index there, the same but for equal positions before it), the
    /// starting guess of its neighbour searches (`step::partition_point_from`: any guess gives
    /// the same answer).
    lane_hint: Vec<[u32; 3]>,
    /// Per vehicle, where its lookups of the route fell in the last step
    /// (`route_index::RouteHint`; kept in line with `vehicles` by [`World::compact`], a vehicle added
    /// since has none). Only a starting guess: any values give the same answers.
    route_hints: Vec<route_index::RouteHint>,
    /// Scratch: vehicles to remove this step.
    remove: Vec<bool>,
    /// The traffic window (`window.rs`); `None`: the whole route is simulated.
    window: Option<window::WindowState>,
}

impl World {
    /// A world on `map` with `preset` background traffic (ignored if the map has
    /// `background_traffic = false`), all randomness from `seed`, default parameters.
    pub fn new(map: &Map, preset: &TrafficPreset, seed: u64) -> World {
        Self::with_params(map, preset, seed, TrafficParams::default())
    }

    /// As [`World::new`] with explicit traffic parameters (a preset's `car_idm` replacements
    /// are applied on top of them).
    pub fn with_params(
        map: &Map,
        preset: &TrafficPreset,
        seed: u64,
        params: TrafficParams,
    ) -> World {
        Self::build(map, preset, seed, params, None)
    }

    /// As [`World::with_params`], with background traffic simulated only inside `window`
    /// around the ego (`None`: on the whole route, as [`World::with_params`]; see `window.rs`).
    /// Fails if the window's extents are not finite and positive.
    pub fn with_window(
        map: &Map,
        preset: &TrafficPreset,
        seed: u64,
        params: TrafficParams,
        window: Option<TrafficWindow>,
    ) -> Result<World, WorldError> {
        if let Some(w) = &window {
            w.validate()?;
        }
        Ok(Self::build(map, preset, seed, params, window))
    }

    fn build(
        map: &Map,
        preset: &TrafficPreset,
        seed: u64,
        mut params: TrafficParams,
        window: Option<TrafficWindow>,
    ) -> World {
        let preset = if map.background_traffic {
            preset.clone()
        } else {
            TrafficPreset::none()
        };
        if let Some(o) = preset.car_idm {
            o.apply(&mut params);
        }
        let lanes = vec![Vec::new(); map.max_lanes() as usize];
        let segment_speeds = model::segment_speeds(map, params.lateral_accel_max_mps2);
        let mut w = World {
            map: map.clone(),
            params,
            preset,
            t_s: 0.0,
            vehicles: Vec::new(),
            lanes,
            sources: Vec::new(),
            sinks: Vec::new(),
            ramps: Vec::new(),
            rng: Rng::seed_from_u64(seed),
            seed,
            scripts: Vec::new(),
            noise_rng: Rng::seed_from_u64(seed ^ NOISE_STREAM),
            next_id: 0,
            ego: None,
            stats: WorldStats::default(),
            acc: Vec::new(),
            v0: Vec::new(),
            signal_lead: Vec::new(),
            signal_states: Vec::new(),
            route: route_index::RouteIndex::new(map),
            segment_speeds,
            lane_s: Vec::new(),
            lane_hint: Vec::new(),
            route_hints: Vec::new(),
            remove: Vec::new(),
            window: window.map(|p| {
                window::WindowState::new(p, map.ego_start.s_m, map.max_lanes() as usize, seed)
            }),
        };
        w.build_boundaries();
        w.init_scripts();
        w.spawn_scripted();
        w.populate();
        w
    }

    /// Adds a vehicle to the arena and its lane list (kept sorted).
    fn push_vehicle(&mut self, mut v: Vehicle) -> VehicleId {
        let id = VehicleId(self.next_id);
        self.next_id += 1;
        v.id = id;
        let idx = self.vehicles.len() as u32;
        let lane = v.lane as usize;
        let s = v.s_m;
        self.vehicles.push(v);
        let list = &mut self.lanes[lane];
        let pos = list.partition_point(|&j| self.vehicles[j as usize].s_m <= s);
        list.insert(pos, idx);
        self.stats.spawned += 1;
        id
    }

    /// A new background vehicle for `lane` at front position `s_m` with random attributes.
    fn random_vehicle(&mut self, lane: u8, s_m: f64) -> Vehicle {
        let p = &self.params;
        let is_truck = lane <= p.truck_max_lane && self.rng.bernoulli(self.preset.truck_share);
        let z = self.rng.standard_normal().clamp(-2.0, 2.0);
        let factor = (self.preset.desired_speed_factor_mean
            + z * self.preset.desired_speed_factor_sd)
            .max(0.3);
        let (kind, idm, length_m, width_m, max_speed) = if is_truck {
            (
                VehicleKind::Truck,
                p.truck_idm,
                crate::map::TRUCK_LENGTH_M,
                crate::map::TRUCK_WIDTH_M,
                self.preset.truck_max_speed_mps,
            )
        } else {
            let (a0, a1) = p.car_max_accel_range_mps2;
            let (b0, b1) = p.car_comfortable_decel_range_mps2;
            let idm = crate::traffic::IdmParams {
                max_accel_mps2: self.rng.uniform_in(a0, a1),
                comfortable_decel_mps2: self.rng.uniform_in(b0, b1),
                ..p.car_idm
            };
            (
                VehicleKind::Car,
                idm,
                crate::map::CAR_LENGTH_M,
                crate::map::CAR_WIDTH_M,
                f64::INFINITY,
            )
        };
        Vehicle {
            id: VehicleId(u32::MAX),
            kind,
            scripted: None,
            s_m,
            prev_s_m: s_m,
            v_mps: 0.0,
            a_mps2: 0.0,
            lane,
            lane_change: None,
            length_m,
            width_m,
            idm,
            idm_braking_scale_mps2: crate::traffic::idm::braking_scale_mps2(&idm),
            desired_speed_factor: factor,
            max_speed_mps: max_speed,
            cooldown_s: 0.0,
            noise_mps2: 0.0,
        }
    }

    /// Scripted vehicles from the map, at their start positions and initial scheduled speed.
    fn spawn_scripted(&mut self) {
        for (i, sv) in self.map.scripted.clone().iter().enumerate() {
            let idm = if sv.kind == VehicleKind::Truck {
                self.params.truck_idm
            } else {
                self.params.car_idm
            };
            let v = Vehicle {
                id: VehicleId(u32::MAX),
                kind: sv.kind,
                scripted: Some(i),
                s_m: sv.start_s_m,
                prev_s_m: sv.start_s_m,
                v_mps: self.scripted_target_mps(i, 0.0),
                a_mps2: 0.0,
                lane: sv.lane,
                lane_change: None,
                length_m: sv.length_m,
                width_m: sv.width_m,
                idm,
                idm_braking_scale_mps2: crate::traffic::idm::braking_scale_mps2(&idm),
                desired_speed_factor: 1.0,
                max_speed_mps: f64::INFINITY,
                cooldown_s: 0.0,
                noise_mps2: 0.0,
            };
            self.push_vehicle(v);
        }
    }

    /// Initial population at the preset density: along every lane stretch, one vehicle per
    /// spacing (jittered), clear of the ego's start and of scripted vehicles, each at a speed it
    /// can hold behind the one ahead. With a traffic window, only the vehicles inside it are
    /// kept (the walk and its random draws are those of the whole route).
    fn populate(&mut self) {
        let (win_lo, win_hi) = self.simulated_range_m();
        let Some(spacing) = self.preset.spacing_m else {
            return;
        };
        let ego = self.map.ego_start;
        let jitter = self.params.spacing_jitter;
        for lane in 0..self.lanes.len() as u8 {
            for iv in self.map.lane_intervals(lane).to_vec() {
                // Walk downstream from the interval start.
                let mut s = iv.start_m;
                loop {
                    let seg = self.map.segment_at(s);
                    let sp = spacing.for_kind(seg.kind);
                    s += sp * (1.0 + self.rng.uniform_in(-jitter, jitter));
                    if s >= iv.end_m - 1.0 {
                        break;
                    }
                    let mut v = self.random_vehicle(lane, s);
                    if v.s_m < win_lo || v.s_m > win_hi {
                        continue;
                    }
                    let (lo, hi) = if lane == ego.lane {
                        (
                            ego.s_m - self.params.ego_clearance_behind_m,
                            ego.s_m + self.params.ego_clearance_ahead_m,
                        )
                    } else {
                        (
                            ego.s_m - self.params.ego_clearance_side_m,
                            ego.s_m + self.params.ego_clearance_side_m,
                        )
                    };
                    if v.s_m > lo && v.rear_m() < hi {
                        continue;
                    }
                    if !self.is_clear(lane, v.rear_m() - 0.5 * sp, v.s_m + 0.5 * sp) {
                        continue;
                    }
                    let gap_for_speed = sp - v.length_m;
                    let v_cap = ((gap_for_speed - v.idm.min_gap_m) / v.idm.time_headway_s).max(0.0);
                    v.v_mps = self.desired_speed(&v, s).min(v_cap);
                    if let Some(cap) = self.stop_behind_scripted_cap(&v) {
                        v.v_mps = v.v_mps.min(cap);
                    }
                    self.push_vehicle(v);
                }
            }
        }
    }

    /// If the next vehicle ahead of `v` in its lane is scripted (it may be slow or stopped: a
    /// breakdown), the highest speed [m/s] from which `v` can still stop behind it at its
    /// comfortable deceleration: √(v_l² + 2·b·(gap − s0)). Placing background vehicles at their
    /// spacing's speed right behind a stopped car would crash them. (Maps without scripted
    /// vehicles in traffic never reach this, so their populations are unchanged.)
    fn stop_behind_scripted_cap(&self, v: &Vehicle) -> Option<f64> {
        let list = &self.lanes[v.lane as usize];
        let p = list.partition_point(|&j| self.vehicles[j as usize].s_m <= v.s_m);
        let l = &self.vehicles[*list.get(p)? as usize];
        l.scripted?;
        let gap = (l.rear_m() - v.s_m - v.idm.min_gap_m).max(0.0);
        Some((l.v_mps * l.v_mps + 2.0 * v.idm.comfortable_decel_mps2 * gap).sqrt())
    }

    /// Whether no vehicle in `lane` overlaps `[lo, hi]`.
    fn is_clear(&self, lane: u8, lo: f64, hi: f64) -> bool {
        let list = &self.lanes[lane as usize];
        let p = list.partition_point(|&j| self.vehicles[j as usize].s_m <= lo);
        match list.get(p) {
            Some(&j) => self.vehicles[j as usize].rear_m() >= hi,
            None => true,
        }
    }

    /// The map.
    pub fn map(&self) -> &Map {
        &self.map
    }

    /// The traffic parameters.
    pub fn params(&self) -> &TrafficParams {
        &self.params
    }

    /// The traffic preset in use (`none` on maps without background traffic).
    pub fn preset(&self) -> &TrafficPreset {
        &self.preset
    }

    /// Simulation time \[s\].
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// Counters.
    pub fn stats(&self) -> WorldStats {
        self.stats
    }

    /// Total route length \[m\] (the ego's destination).
    pub fn route_length_m(&self) -> f64 {
        self.map.length_m()
    }

    /// Inflow points and sinks derived from the map and preset.
    pub fn boundaries(&self) -> (&[Source], &[Sink]) {
        (&self.sources, &self.sinks)
    }
}

/// A vehicle placed by hand (tests, scenario scripts): a background car or truck with the
/// default driver, at the given state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpawnSpec {
    /// Lane.
    pub lane: u8,
    /// Front-bumper position \[m\].
    pub s_m: f64,
    /// Speed [m/s].
    pub v_mps: f64,
    /// Car or truck.
    pub kind: VehicleKind,
    /// Desired speed as a multiple of the limit.
    pub desired_speed_factor: f64,
}

impl World {
    /// Adds a vehicle; it must be on an existing lane and not overlap another vehicle there.
    pub fn spawn(&mut self, spec: SpawnSpec) -> Result<VehicleId, WorldError> {
        let bad = |problem: String, allowed: &str| WorldError::BadSpawn {
            problem,
            allowed: allowed.into(),
        };
        let finite =
            spec.s_m.is_finite() && spec.v_mps.is_finite() && spec.desired_speed_factor.is_finite();
        if !(finite && spec.v_mps >= 0.0 && spec.desired_speed_factor > 0.0) {
            return Err(bad(format!("{spec:?}"), "finite s, v >= 0, factor > 0"));
        }
        if spec.kind == VehicleKind::Ego {
            return Err(bad("kind ego".into(), "car or truck"));
        }
        if !self.map.lane_exists(spec.lane, spec.s_m) {
            return Err(bad(
                format!("lane {} does not exist at s = {} m", spec.lane, spec.s_m),
                "a lane of the road there",
            ));
        }
        let (length, width, idm, max_speed) = match spec.kind {
            VehicleKind::Truck => (
                crate::map::TRUCK_LENGTH_M,
                crate::map::TRUCK_WIDTH_M,
                self.params.truck_idm,
                self.preset.truck_max_speed_mps,
            ),
            _ => (
                crate::map::CAR_LENGTH_M,
                crate::map::CAR_WIDTH_M,
                self.params.car_idm,
                f64::INFINITY,
            ),
        };
        if !self.is_clear(spec.lane, spec.s_m - length, spec.s_m) {
            return Err(bad(
                format!(
                    "overlaps a vehicle in lane {} at s = {} m",
                    spec.lane, spec.s_m
                ),
                "a free place",
            ));
        }
        let v = Vehicle {
            id: VehicleId(u32::MAX),
            kind: spec.kind,
            scripted: None,
            s_m: spec.s_m,
            prev_s_m: spec.s_m,
            v_mps: spec.v_mps,
            a_mps2: 0.0,
            lane: spec.lane,
            lane_change: None,
            length_m: length,
            width_m: width,
            idm,
            idm_braking_scale_mps2: crate::traffic::idm::braking_scale_mps2(&idm),
            desired_speed_factor: spec.desired_speed_factor,
            max_speed_mps: max_speed,
            cooldown_s: 0.0,
            noise_mps2: 0.0,
        };
        Ok(self.push_vehicle(v))
    }
}
