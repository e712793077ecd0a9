//! Eco-Cruise for one candidate lane (docs/design.md §5; Jan et al., DSCC 2020): generate the candidate
//! speed trajectories, keep the feasible ones, and return the cheapest, whose Γ is the lane's
//! cruise cost and whose acceleration at the next tick is the command.
//!
//! The velocity-keeping family does not depend on the lane (all lanes share the road preview),
//! so it is generated, checked against the road and costed once per tick
//! ([`CruiseContext::velocity_keeping`]); each lane then only checks those candidates' gaps to
//! its own leads and adds its following candidates ([`CruiseContext::plan`]).

use crate::cost::{
    CostAccumulator, CostBreakdown, CostWeights, lead_excess_cost_g, lead_reference_speed_mps,
    terminal_cost_g,
};
use crate::feasibility::{
    GapConstraint, GapTable, LeadPrediction, LeadSource, PreviewCursor, RoadTable,
    STANDSTILL_SPEED_TOLERANCE_MPS, SampleLimits, TOLERANCE, required_gap_m, stop_line_lead,
    within_dynamic_limits,
};
use crate::following_memo::{FollowingCost, FollowingMemo};
use crate::fuel_table::{FuelTable, SpeedCell, equivalent_accel_mps2};
use crate::lower_bound::{
    BoundContext, FOLLOWING_PIECES, MinorantMemo, PowerSums, candidate_lower_bound_until_g,
    held_tail_lower_bound_g,
};
use crate::observation::{LaneObservation, Observation};
use crate::params::{PlannerParams, sample_time_s};
use crate::trajectory::{Kinematics, SpeedTrajectory};
use crate::visit_order::VisitOrder;
use serde::{Deserialize, Serialize};

/// Candidate family.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "family")]
pub enum CandidateKind {
    /// Quartic to a terminal speed.
    VelocityKeeping,
    /// Quintic to the desired gap behind a lead, offset by `offset_m`.
    Following {
        /// `δ` [m].
        offset_m: f64,
        /// Vehicle or stop line.
        lead: LeadSource,
    },
}

/// Which member of a tick's candidate family a candidate is, by the parameters it was
/// generated from, so that the member with the same parameters can be found in the family of
/// the next tick (the warm start of [`CruiseContext::plan_warm`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CandidateId {
    /// Velocity keeping: duration `T` [s] and the terminal speed asked for `v1` [m/s].
    VelocityKeeping {
        /// `T` [s].
        duration_s: f64,
        /// `v1` [m/s] (the grid value; [`SpeedTrajectory::terminal_speed_mps`] is `v(T)`).
        terminal_speed_mps: f64,
    },
    /// Following: the lead's place in the lane's leads and its source, the duration's and the
    /// offset's place in [`crate::params::CandidateParams`].
    Following {
        /// Index into the leads the lane was planned with [-].
        lead_index: usize,
        /// Vehicle or stop line.
        lead: LeadSource,
        /// Index into `durations_s` [-].
        duration_index: usize,
        /// Index into `following_offsets_m` [-].
        offset_index: usize,
    },
}

/// A feasible candidate with its cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Family.
    pub kind: CandidateKind,
    /// Which member of the family.
    pub id: CandidateId,
    /// The trajectory (relative to the ego at t = 0).
    pub trajectory: SpeedTrajectory,
    /// Γ and its parts.
    pub cost: CostBreakdown,
    /// Acceleration to command for the next tick [m/s²].
    pub accel_cmd_mps2: f64,
}

/// Result of Eco-Cruise on one lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LanePlan {
    /// The cheapest feasible candidate, `None` if nothing is feasible.
    pub best: Option<Candidate>,
    /// Candidates generated [-].
    pub candidates: u32,
    /// Candidates checked against this lane's constraints before the best was certain [-]:
    /// every following candidate, plus velocity keeping in ascending lower bound until the
    /// bound passed the best Γ.
    pub checked: u32,
}

/// The lane-independent velocity-keeping family of one tick.
///
/// Candidates are sorted by a lower bound of their Γ — the terminal cost, which is exact and
/// O(1) (the other terms are sums of non-negative samples) — and their exact Γ is computed
/// lazily and memoised, so that a lane's search stops as soon as the bound exceeds the best Γ
/// found: the result is the same as costing every candidate, at a fraction of the work.
///
/// The summation of a candidate's Γ is itself resumable: a lane stops it as soon as the partial
/// sums plus the terminal cost reach that lane's best Γ (the candidate cannot win there), and
/// keeps where it got to, so that a lane with a higher best Γ resumes it from that sample. The
/// samples are added in the same order either way, so a Γ that is completed has the same bits
/// as one summed in a single pass.
///
/// The set also holds the per-lane gap table's buffers, so that it can be reused from tick to
/// tick without allocating ([`CruiseContext::velocity_keeping_into`]).
#[derive(Debug, Clone, Default)]
pub struct VelocityKeepingSet {
    /// Dynamically feasible candidates, in generation order.
    entries: Vec<VkEntry>,
    /// Indices into `entries` by ascending lower bound (ties in generation order).
    order: VisitOrder,
    /// Terminal speeds of this tick [m/s] (buffer).
    speeds: Vec<f64>,
    /// Gap constraints of the lane being planned (buffer).
    gaps: GapTable,
    /// Power sums of the sample times, for the lower bounds.
    sums: PowerSums,
    /// The fuel-table minorants of the lower bounds (of this tick, or of every tick when the
    /// set is only ever filled with one table).
    minorants: MinorantMemo,
    /// How far each following candidate of this tick got, for the lanes after the first.
    following: FollowingMemo,
    /// `(v_T, cap, terminal cost)` per terminal speed (buffer).
    terminal_memo: Vec<(f64, f64, f64)>,
    /// Candidates generated [-].
    generated: u32,
    /// Candidates whose exact Γ has been computed [-].
    costed: u32,
    /// Samples summed into velocity-keeping costs [-].
    samples: u32,
}

#[derive(Debug, Clone, Copy)]
struct VkEntry {
    trajectory: SpeedTrajectory,
    /// The terminal speed asked for `v1` [m/s].
    v1_mps: f64,
    /// Lower bound of Γ used for the order [g].
    lower_bound_g: f64,
    /// Terminal cost minus a rounding margin [g], for the stop test of the summation.
    terminal_lb_g: f64,
    /// Highest speed over the horizon [m/s] (start, end or where `a = 0`), plus a margin.
    max_speed_mps: f64,
    /// Exact terminal cost [g] and position after the horizon [m], for the tight bound.
    terminal_g: f64,
    s_end_m: f64,
    /// Whether the tight lower bound ([`crate::lower_bound`]) is in `cost` yet.
    bounded: bool,
    cost: VkCost,
}

/// How far a velocity-keeping candidate's Γ has been summed.
#[derive(Debug, Clone, Copy)]
enum VkCost {
    /// Summed up to (excluding) a sample; possibly not started.
    Partial(PartialCost),
    /// Infeasible against the road.
    Infeasible,
    /// Complete.
    Done(CostBreakdown),
}

/// A candidate's Γ summed over samples `1 … next_k − 1`.
#[derive(Debug, Clone, Copy)]
struct PartialCost {
    next_k: usize,
    acc: CostAccumulator,
    /// Speed [m/s] and cap [m/s] at the last sample summed.
    v_end_mps: f64,
    cap_end_mps: f64,
    /// A lower bound of the complete Γ [g].
    lower_bound_g: f64,
}

/// Outcome of the checks of one sample.
enum SampleCheck {
    Feasible,
    /// A road constraint (speed, cap, acceleration, jerk) fails: in every lane.
    Road,
    /// A gap constraint of this lane fails.
    Gap,
}

/// Result of summing (part of) a candidate's Γ.
enum Summation {
    Done(CostBreakdown),
    Infeasible,
    /// Stopped: Γ cannot come out below the bound.
    Stopped,
}

impl VelocityKeepingSet {
    /// Candidates generated [-].
    pub fn generated(&self) -> u32 {
        self.generated
    }

    /// Candidates whose Γ had to be computed completely so far [-].
    pub fn costed(&self) -> u32 {
        self.costed
    }

    /// Samples summed into velocity-keeping costs so far [-] (a horizon is
    /// `PlannerParams::sample_count` samples; a uniform stretch counts once).
    pub fn samples_summed(&self) -> u32 {
        self.samples
    }
}

/// One tick's Eco-Cruise inputs shared by all lanes.
#[derive(Debug, Clone)]
pub struct CruiseContext<'a> {
    params: &'a PlannerParams,
    table: &'a FuelTable,
    obs: &'a Observation,
    /// Ego speed [m/s].
    v0_mps: f64,
    /// Ego acceleration used for planning [m/s²]: measured, clamped into `[a_min, a_max]`.
    a0_mps2: f64,
    /// Speed cap at the ego [m/s].
    cap_here_mps: f64,
    /// Speed limit at the ego [m/s].
    limit_here_mps: f64,
    weights: CostWeights,
    stop_line: Option<LeadPrediction>,
    /// The preview resampled over everything the candidates can reach.
    road: RoadTable,
    /// Samples of the horizon `N` [-] ([`PlannerParams::sample_count`]).
    samples: usize,
}

impl<'a> CruiseContext<'a> {
    /// Prepares one tick (the observation must have passed [`Observation::validate`]).
    pub fn new(params: &'a PlannerParams, table: &'a FuelTable, obs: &'a Observation) -> Self {
        Self::with_road(params, table, obs, RoadTable::default())
    }

    /// [`CruiseContext::new`] reusing the buffers of a road table from an earlier tick
    /// (get them back with [`CruiseContext::into_road`]).
    pub fn with_road(
        params: &'a PlannerParams,
        table: &'a FuelTable,
        obs: &'a Observation,
        mut road: RoadTable,
    ) -> Self {
        let l = &params.limits;
        let mut cursor = PreviewCursor::new(&obs.road_preview, l.lateral_accel_max_mps2);
        let here = cursor.at(obs.ego.s_m);
        road.tabulate_point_caps(&obs.road_preview, l.lateral_accel_max_mps2);
        let max_cap = road
            .point_caps_mps()
            .iter()
            .copied()
            .fold(here.cap_mps, f64::max);
        let reach_m = (obs.ego.v_mps.max(max_cap) + 1.0) * params.horizon.horizon_s + 5.0;
        road.rebuild(
            &obs.road_preview,
            l.lateral_accel_max_mps2,
            obs.ego.s_m,
            reach_m,
            params.horizon.road_sample_spacing_m,
        );
        let stop_line = obs
            .signals
            .iter()
            .filter_map(|s| stop_line_lead(s, obs.ego.s_m, obs.ego.v_mps, l, &params.following))
            .min_by(|a, b| a.gap0_m.total_cmp(&b.gap0_m));
        Self {
            params,
            table,
            obs,
            v0_mps: obs.ego.v_mps,
            a0_mps2: obs.ego.a_mps2.clamp(l.accel_min_mps2, l.accel_max_mps2),
            cap_here_mps: here.cap_mps,
            limit_here_mps: here.speed_limit_mps,
            weights: CostWeights::at_speed_limit(&params.cost, table, here.speed_limit_mps),
            stop_line,
            road,
            // At most 10 000 for validated parameters; never above `u32::MAX`, so that every
            // sample index converts to f64 through a `u32` ([`sample_time_s`]).
            samples: params.sample_count().min(u32::MAX as usize),
        }
    }

    /// The road table, for reuse in the next tick.
    pub fn into_road(self) -> RoadTable {
        self.road
    }

    /// The cost weights of this tick.
    pub fn weights(&self) -> CostWeights {
        self.weights
    }

    /// Speed limit at the ego [m/s].
    pub fn speed_limit_here_mps(&self) -> f64 {
        self.limit_here_mps
    }

    /// Speed cap at the ego [m/s].
    pub fn speed_cap_here_mps(&self) -> f64 {
        self.cap_here_mps
    }

    /// The stop line the ego must stop at, if any (the nearest).
    pub fn stop_line(&self) -> Option<LeadPrediction> {
        self.stop_line
    }

    /// Predicted leads of a lane: its lead vehicle and the stop line.
    pub fn lane_leads(&self, lane: &LaneObservation) -> Vec<LeadPrediction> {
        let mut leads = Vec::with_capacity(2);
        if let Some(v) = lane.lead {
            leads.push(LeadPrediction {
                gap0_m: v.gap_m,
                v_mps: v.v_mps,
                a_mps2: v.a_mps2,
                source: LeadSource::Vehicle,
            });
        }
        leads.extend(self.stop_line);
        leads
    }

    /// Terminal speeds of the velocity-keeping family: a `speed_step` grid from 0 up to the
    /// highest cap within reach, plus the exact cap at the ego and the lowest cap within reach.
    fn terminal_speeds_into(&self, speeds: &mut Vec<f64>) {
        let p = self.params;
        let h = p.horizon.horizon_s;
        let reach_end = self.obs.ego.s_m + (self.v0_mps + p.limits.accel_max_mps2 * h).max(1.0) * h;
        let (mut lo, mut hi) = (self.cap_here_mps, self.cap_here_mps);
        let caps = self.road.point_caps_mps();
        for (pt, &c) in self.obs.road_preview.iter().zip(caps) {
            if pt.s_m > self.obs.ego.s_m && pt.s_m <= reach_end {
                lo = lo.min(c);
                hi = hi.max(c);
            }
        }
        let step = p.candidates.speed_step_mps;
        // `as usize` is `⌊·⌋` here (it truncates toward zero and saturates negatives and NaN
        // to 0, as `⌊·⌋ as usize` does), without the library call.
        let n = (hi / step + 1e-9) as usize;
        speeds.clear();
        speeds.extend((0..=n).map(|i| i as f64 * step));
        for extra in [self.cap_here_mps, lo, hi] {
            if speeds.iter().all(|&v| (v - extra).abs() > 1e-6) {
                speeds.push(extra);
            }
        }
        speeds.sort_by(f64::total_cmp);
    }

    /// Generates the velocity-keeping family and checks its dynamic limits (costs come lazily).
    pub fn velocity_keeping(&self) -> VelocityKeepingSet {
        let mut set = VelocityKeepingSet::default();
        self.velocity_keeping_into(&mut set);
        set
    }

    /// [`CruiseContext::velocity_keeping`] into the buffers of a set from an earlier tick.
    pub fn velocity_keeping_into(&self, set: &mut VelocityKeepingSet) {
        self.fill_velocity_keeping(set, false);
    }

    /// [`CruiseContext::velocity_keeping_into`] for a set that has only ever been filled with
    /// this tick's fuel table (the planner owns both): the fuel-table minorants it remembers
    /// from earlier ticks are kept ([`MinorantMemo`]; a minorant is a function of the table
    /// and its cells alone).
    pub(crate) fn velocity_keeping_into_same_table(&self, set: &mut VelocityKeepingSet) {
        self.fill_velocity_keeping(set, true);
    }

    /// Fills `set` with this tick's velocity-keeping family; `keep_minorants`: see
    /// [`CruiseContext::velocity_keeping_into_same_table`].
    fn fill_velocity_keeping(&self, set: &mut VelocityKeepingSet, keep_minorants: bool) {
        let p = self.params;
        let lim = SampleLimits::new(&p.limits, self.v0_mps);
        let mut speeds = std::mem::take(&mut set.speeds);
        self.terminal_speeds_into(&mut speeds);
        let h = self.samples as f64 * p.horizon.sample_dt_s;
        let entries = &mut set.entries;
        entries.clear();
        let mut generated = 0u32;
        // Terminal costs by terminal speed: the durations share them whenever the cap at the
        // end is the same (the same inputs, so the same bits).
        let mut terminal_memo = std::mem::take(&mut set.terminal_memo);
        terminal_memo.clear();
        terminal_memo.resize(speeds.len(), (f64::NAN, f64::NAN, 0.0));
        let fuel_g = self.weak_bound_fuel_g();
        for &t in &p.candidates.durations_s {
            let counts = self.weak_bound_counts(t);
            for (iv, &v1) in speeds.iter().enumerate() {
                generated += 1;
                // Necessary condition: the mean acceleration (v1 − v0)/T lies within bounds.
                let mean_a = (v1 - self.v0_mps) / t;
                if !lim.accel_ok(mean_a) {
                    continue;
                }
                let tr = SpeedTrajectory::velocity_keeping(self.v0_mps, self.a0_mps2, v1, t);
                if !quartic_dynamics_ok(&tr, &lim) {
                    continue;
                }
                let (s_end, v_end) = tr.position_speed(h);
                let (cap_end, _) = self.road.at(self.obs.ego.s_m + s_end);
                let memo = &mut terminal_memo[iv];
                let terminal_g = if memo.0.to_bits() == v_end.to_bits()
                    && memo.1.to_bits() == cap_end.to_bits()
                {
                    memo.2
                } else {
                    let g = terminal_cost_g(&self.weights, self.table, v_end, cap_end);
                    *memo = (v_end, cap_end, g);
                    g
                };
                let max_speed_mps = tr.max_speed_until_end_mps();
                let lower_bound_g =
                    self.lower_bound_g(&tr, terminal_g, max_speed_mps, counts, fuel_g);
                entries.push(VkEntry {
                    trajectory: tr,
                    v1_mps: v1,
                    lower_bound_g,
                    terminal_lb_g: terminal_g - 1e-9,
                    terminal_g,
                    s_end_m: s_end,
                    bounded: false,
                    max_speed_mps: max_speed_mps + 1e-6 * (1.0 + max_speed_mps.abs()),
                    cost: VkCost::Partial(PartialCost {
                        next_k: 1,
                        acc: CostAccumulator::default(),
                        v_end_mps: self.v0_mps,
                        cap_end_mps: self.cap_here_mps,
                        lower_bound_g,
                    }),
                });
            }
        }
        // Ascending lower bound, ties in generation order (what a stable sort gives).
        set.order.sort(entries.iter().map(|e| e.lower_bound_g));
        set.speeds = speeds;
        set.terminal_memo = terminal_memo;
        set.sums.prepare(self.samples, p.horizon.sample_dt_s);
        set.sums.prepare_durations(&p.candidates.durations_s);
        if !keep_minorants {
            set.minorants.clear();
        }
        set.following.clear();
        set.gaps.forget_leads();
        set.generated = generated;
        set.costed = 0;
        set.samples = 0;
    }

    /// A lower bound of a velocity-keeping candidate's Γ [g]: its terminal cost (exact), plus
    /// the progress shortfall against the lowest cap within reach using the highest speed of
    /// the polynomial part and the held speed, plus the lowest fuel rate of the table over
    /// the horizon. Every other contribution to Γ is a sum of non-negative samples.
    /// `counts`: [`CruiseContext::weak_bound_counts`] of the candidate's duration; `fuel_g`:
    /// [`CruiseContext::weak_bound_fuel_g`] (both the same for the whole family, so the caller
    /// works them out once).
    fn lower_bound_g(
        &self,
        tr: &SpeedTrajectory,
        terminal_g: f64,
        max_speed_mps: f64,
        counts: WeakBoundCounts,
        fuel_g: f64,
    ) -> f64 {
        let dt = self.params.horizon.sample_dt_s;
        let w = &self.weights;
        let cap_min = self.road.min_cap_mps();
        let shortfall_m = dt
            * (counts.polynomial * (cap_min - max_speed_mps).max(0.0)
                + counts.held * (cap_min - tr.terminal_speed_mps()).max(0.0));
        terminal_g + w.progress_g_per_m * shortfall_m + w.fuel_per_g * fuel_g - 1e-9
    }

    /// The sample counts of [`CruiseContext::lower_bound_g`] for a candidate of duration
    /// `duration_s` [s].
    fn weak_bound_counts(&self, duration_s: f64) -> WeakBoundCounts {
        let (dt, n) = (self.params.horizon.sample_dt_s, self.samples);
        // `as usize` is `⌊·⌋ as usize` (see `terminal_speeds_into`).
        let n_poly = ((duration_s / dt + 1e-9) as usize).min(n);
        WeakBoundCounts {
            polynomial: n_poly as f64,
            held: (n - n_poly) as f64,
        }
    }

    /// The fuel term of [`CruiseContext::lower_bound_g`] [g]: the table's lowest rate over the
    /// horizon.
    fn weak_bound_fuel_g(&self) -> f64 {
        let (dt, n) = (self.params.horizon.sample_dt_s, self.samples);
        n as f64 * dt * self.table.min_rate_gps()
    }

    /// Eco-Cruise on a lane with the given predicted leads: the cheapest feasible candidate.
    pub fn plan(&self, vk: &mut VelocityKeepingSet, leads: &[LeadPrediction]) -> LanePlan {
        self.plan_warm(vk, leads, None)
    }

    /// [`CruiseContext::plan`], warm-started from `hint` (the member of the family that won
    /// this lane in the previous tick, [`Candidate::id`]): that member of this tick's family is
    /// costed first, and if it is feasible here its Γ bounds every candidate from the start.
    /// The plan is the same, bit for bit, as without the hint (see
    /// [`CruiseContext::warm_bound_g`] for why); only work is skipped.
    pub fn plan_warm(
        &self,
        vk: &mut VelocityKeepingSet,
        leads: &[LeadPrediction],
        hint: Option<CandidateId>,
    ) -> LanePlan {
        let p = self.params;
        let h = p.horizon.horizon_s;
        let c = &p.candidates;
        vk.gaps.rebuild(
            leads
                .iter()
                .map(|&l| GapConstraint::new(l, self.v0_mps, h, &p.following)),
            self.samples,
            p.horizon.sample_dt_s,
            &p.following,
        );
        let warm_g = hint.map_or(f64::INFINITY, |id| self.warm_bound_g(vk, leads, id));
        let VelocityKeepingSet {
            entries,
            order,
            gaps,
            sums,
            minorants,
            following,
            generated: vk_generated,
            costed,
            samples,
            ..
        } = vk;
        let bounds = BoundContext {
            table: self.table,
            road: &self.road,
            weights: &self.weights,
            sums,
            samples: self.samples,
            dt_s: p.horizon.sample_dt_s,
            ego_s_m: self.obs.ego.s_m,
        };
        let gaps = &*gaps;
        let mut best: Option<(SpeedTrajectory, CostBreakdown, CandidateKind, CandidateId)> = None;
        let mut checked = 0u32;
        let mut generated = *vk_generated;
        // Following first: in a lane with a lead they give the bound that prunes the rest.
        for (lead_index, lead) in leads.iter().enumerate() {
            let memo = following.block(lead, c.durations_s.len() * c.following_offsets_m.len());
            let mut memo = memo.iter_mut();
            for (duration_index, &t) in c.durations_s.iter().enumerate() {
                let (lead_s, lead_v) = lead.at(t);
                for (offset_index, &offset_m) in c.following_offsets_m.iter().enumerate() {
                    generated += 1;
                    checked += 1;
                    let memo = memo.next().expect("one memo per following candidate");
                    let tr = self.following_trajectory(lead, lead_s, lead_v, offset_m, t);
                    let bound = pruning_bound_g(
                        best.as_ref().map_or(f64::INFINITY, |b| b.1.total_g),
                        warm_g,
                    );
                    if let Some(cost) =
                        self.evaluate_following(&tr, gaps, bound, memo, &bounds, minorants)
                    {
                        let cost = self.with_lead_terminal(cost, &tr, leads);
                        if best.as_ref().is_none_or(|b| cost.total_g < b.1.total_g) {
                            let kind = CandidateKind::Following {
                                offset_m,
                                lead: lead.source,
                            };
                            let id = CandidateId::Following {
                                lead_index,
                                lead: lead.source,
                                duration_index,
                                offset_index,
                            };
                            best = Some((tr, cost, kind, id));
                        }
                    }
                }
            }
        }
        // Velocity keeping in ascending lower bound, until the bound passes the best Γ.
        // Neighbours in that order tend to violate a lane's gaps at the same sample: the
        // sample at which the last violation was found is tried first.
        let mut violated_k = self.samples;
        for &index in order.indices() {
            let e = &mut entries[index as usize];
            let bounded = best.is_some() || warm_g.is_finite();
            let best_g =
                pruning_bound_g(best.as_ref().map_or(f64::INFINITY, |b| b.1.total_g), warm_g);
            if bounded && e.lower_bound_g >= best_g {
                break;
            }
            checked += 1;
            // A memoised Γ (or lower bound) that is infeasible or no better than the best is
            // skipped whatever the gaps: the same outcome as checking the gaps first.
            match &e.cost {
                VkCost::Infeasible => continue,
                VkCost::Done(c) if bounded && c.total_g >= best_g => continue,
                VkCost::Partial(pc) if pc.lower_bound_g >= best_g => continue,
                _ => {}
            }
            // A gap violation where the last candidate violated its gaps (at first the end of
            // the horizon, the usual one of a candidate faster than the lead): infeasible in
            // this lane, as the full check below would find.
            if !gaps.is_empty()
                && !gaps.surely_satisfied(e.max_speed_mps)
                && !self.gap_sample_ok(&e.trajectory, gaps, violated_k)
            {
                continue;
            }
            // The tight bound, once per candidate, only for candidates a lane gets to and only
            // once there is a best Γ to compare it with.
            // A looser bound that already reaches the best Γ leaves the tight one to a lane
            // with a higher best Γ.
            if !e.bounded && bounded {
                e.bounded = true;
                if let VkCost::Partial(pc) = &mut e.cost
                    && let Some(lb) = candidate_lower_bound_until_g(
                        &bounds,
                        minorants,
                        &e.trajectory,
                        e.terminal_g,
                        e.s_end_m,
                        1,
                        best_g,
                    )
                {
                    e.bounded = lb.complete;
                    pc.lower_bound_g = pc.lower_bound_g.max(lb.lower_bound_g);
                }
            }
            if let VkCost::Partial(pc) = &e.cost
                && pc.lower_bound_g >= best_g
            {
                continue;
            }
            if !self.gaps_ok(&e.trajectory, e.max_speed_mps, gaps, &mut violated_k) {
                continue;
            }
            let Some(cost) =
                self.velocity_keeping_cost(e, best_g, costed, samples, &bounds, minorants)
            else {
                continue;
            };
            // The lane's lead-aware terminal cost (≥ 0, so every bound above stays valid).
            let cost = self.with_lead_terminal(cost, &e.trajectory, leads);
            if best.as_ref().is_none_or(|b| cost.total_g < b.1.total_g) {
                let id = CandidateId::VelocityKeeping {
                    duration_s: e.trajectory.duration_s(),
                    terminal_speed_mps: e.v1_mps,
                };
                best = Some((e.trajectory, cost, CandidateKind::VelocityKeeping, id));
            }
        }
        let cmd_t = p.horizon.command_lookahead_s;
        let l = &p.limits;
        LanePlan {
            best: best.map(|(trajectory, cost, kind, id)| Candidate {
                kind,
                id,
                trajectory,
                cost,
                accel_cmd_mps2: trajectory
                    .at(cmd_t)
                    .a_mps2
                    .clamp(l.accel_min_mps2, l.accel_max_mps2),
            }),
            candidates: generated,
            checked,
        }
    }

    /// The following candidate behind `lead` (at `lead_s_m` [m] with `lead_v_mps` [m/s] after
    /// `T` [s]) with offset `δ` [m].
    fn following_trajectory(
        &self,
        lead: &LeadPrediction,
        lead_s_m: f64,
        lead_v_mps: f64,
        offset_m: f64,
        duration_s: f64,
    ) -> SpeedTrajectory {
        let s1 = lead_s_m - required_gap_m(lead, lead_v_mps, &self.params.following) + offset_m;
        SpeedTrajectory::following(self.v0_mps, self.a0_mps2, s1, lead_v_mps, duration_s)
    }

    /// Γ of velocity-keeping entry `e` (memoised; summed on from where it got, stopping once
    /// it cannot come out below `bound_g` [g]), `None` if it is infeasible against the road or
    /// stopped. `costed` and `samples` count the work.
    fn velocity_keeping_cost(
        &self,
        e: &mut VkEntry,
        bound_g: f64,
        costed: &mut u32,
        samples: &mut u32,
        bounds: &BoundContext<'_>,
        minorants: &mut MinorantMemo,
    ) -> Option<CostBreakdown> {
        match &mut e.cost {
            VkCost::Done(c) => Some(*c),
            VkCost::Infeasible => None,
            VkCost::Partial(pc) => {
                let before = pc.next_k;
                let outcome = self.sum_velocity_keeping(
                    &e.trajectory,
                    pc,
                    e.terminal_lb_g,
                    bound_g,
                    bounds,
                    minorants,
                );
                *samples += (pc.next_k.max(before) - before) as u32;
                match outcome {
                    Summation::Done(c) => {
                        e.cost = VkCost::Done(c);
                        *costed += 1;
                        Some(c)
                    }
                    Summation::Infeasible => {
                        e.cost = VkCost::Infeasible;
                        None
                    }
                    Summation::Stopped => None,
                }
            }
        }
    }

    /// The warm bound of a lane [g]: Γ (with the lane's lead-aware terminal cost) of the
    /// member `id` of this tick's family if it is feasible against the road and the lane's
    /// gaps (`vk.gaps`, already built for `leads`), else `∞`.
    ///
    /// Why the plan stays the same: let `m` be the lowest Γ of the lane's feasible candidates
    /// and `w` the first of them with Γ = `m` in the order the plan visits candidates (the
    /// following ones, then velocity keeping by ascending weak bound). Without a hint the plan
    /// returns `w`: it skips a candidate only when a lower bound of its Γ reaches the best Γ
    /// found before it, which `w`'s cannot (every candidate before `w` costs more than `m`),
    /// and only a strictly lower Γ replaces the best. With the warm bound `B ≥ m` the plan
    /// also skips a candidate whose lower bound reaches `B⁺`, the next double above `B`: its
    /// Γ exceeds `B ≥ m`, so it is not `w`; `w` itself is never skipped (its bounds are at
    /// most `m < B⁺`), and since the best Γ found before `w` is still that of a subset of
    /// the candidates before `w`, all costing more than `m`, `w` becomes the best and stays.
    /// The loop over velocity keeping ends at the same candidate too (so the checked count
    /// is the same): a weak bound at least `B⁺` comes after `w`, where the best is `m` with or
    /// without the hint. Completed Γs have the same bits however far a summation got before.
    fn warm_bound_g(
        &self,
        vk: &mut VelocityKeepingSet,
        leads: &[LeadPrediction],
        id: CandidateId,
    ) -> f64 {
        let c = &self.params.candidates;
        let VelocityKeepingSet {
            entries,
            gaps,
            sums,
            minorants,
            following,
            costed,
            samples,
            ..
        } = vk;
        let bounds = BoundContext {
            table: self.table,
            road: &self.road,
            weights: &self.weights,
            sums,
            samples: self.samples,
            dt_s: self.params.horizon.sample_dt_s,
            ego_s_m: self.obs.ego.s_m,
        };
        let (trajectory, cost) = match id {
            CandidateId::VelocityKeeping {
                duration_s,
                terminal_speed_mps,
            } => {
                let Some(e) = entries.iter_mut().find(|e| {
                    e.trajectory.duration_s().to_bits() == duration_s.to_bits()
                        && e.v1_mps.to_bits() == terminal_speed_mps.to_bits()
                }) else {
                    return f64::INFINITY;
                };
                let mut violated_k = self.samples;
                if !self.gaps_ok(&e.trajectory, e.max_speed_mps, gaps, &mut violated_k) {
                    return f64::INFINITY;
                }
                let Some(cost) = self.velocity_keeping_cost(
                    e,
                    f64::INFINITY,
                    costed,
                    samples,
                    &bounds,
                    minorants,
                ) else {
                    return f64::INFINITY;
                };
                (e.trajectory, cost)
            }
            CandidateId::Following {
                lead_index,
                lead,
                duration_index,
                offset_index,
            } => {
                let (Some(l), Some(&t), Some(&offset_m)) = (
                    leads.get(lead_index),
                    c.durations_s.get(duration_index),
                    c.following_offsets_m.get(offset_index),
                ) else {
                    return f64::INFINITY;
                };
                if l.source != lead {
                    return f64::INFINITY;
                }
                let per_lead = c.durations_s.len() * c.following_offsets_m.len();
                let memo = &mut following.block(l, per_lead)
                    [duration_index * c.following_offsets_m.len() + offset_index];
                let (lead_s, lead_v) = l.at(t);
                let tr = self.following_trajectory(l, lead_s, lead_v, offset_m, t);
                let Some(cost) =
                    self.evaluate_following(&tr, gaps, f64::INFINITY, memo, &bounds, minorants)
                else {
                    return f64::INFINITY;
                };
                (tr, cost)
            }
        };
        let total_g = self.with_lead_terminal(cost, &trajectory, leads).total_g;
        if total_g.is_finite() {
            next_up(total_g)
        } else {
            f64::INFINITY
        }
    }

    /// `cost` plus the lead-aware terminal cost of ending the horizon on `tr` behind the vehicle
    /// `leads` ([`crate::params::CostParams::lead_anticipation_decel_mps2`]; the binding lead
    /// counts). Unchanged, bit for bit, when that is off or no lead binds.
    fn with_lead_terminal(
        &self,
        cost: CostBreakdown,
        tr: &SpeedTrajectory,
        leads: &[LeadPrediction],
    ) -> CostBreakdown {
        let p = self.params;
        let b_l = p.cost.lead_anticipation_decel_mps2;
        if b_l <= 0.0 || self.weights.terminal_reaccel_mps2 <= 0.0 {
            return cost;
        }
        let h = self.samples as f64 * p.horizon.sample_dt_s;
        let mut v_ref = f64::INFINITY;
        let mut s_v_end: Option<(f64, f64)> = None;
        for lead in leads.iter().filter(|l| l.source == LeadSource::Vehicle) {
            let (s_end, _) = *s_v_end.get_or_insert_with(|| tr.position_speed(h));
            let (lead_s, lead_v) = lead.at(h);
            let gap_req = required_gap_m(lead, lead_v, &p.following);
            v_ref = v_ref.min(lead_reference_speed_mps(
                lead_v,
                lead_s - s_end,
                gap_req,
                b_l,
            ));
        }
        let Some((_, v_end)) = s_v_end else {
            return cost;
        };
        let extra_g = lead_excess_cost_g(&self.weights, self.table, v_end, v_ref);
        if extra_g <= 0.0 {
            return cost;
        }
        CostBreakdown {
            terminal_g: cost.terminal_g + extra_g,
            total_g: cost.total_g + extra_g,
            ..cost
        }
    }

    /// Emergency fallback when nothing is feasible: IDM (Treiber & Kesting) toward the cap at
    /// the ego, braking for the nearest of `leads`, in `[−max_decel, a_max]`.
    pub fn fallback_accel_mps2(&self, leads: &[LeadPrediction]) -> f64 {
        let p = self.params;
        let a_max = p.limits.accel_max_mps2;
        let b = p.fallback.comfortable_decel_mps2;
        let v = self.v0_mps;
        let v_des = self.cap_here_mps.max(1.0);
        let free = a_max * (1.0 - (v / v_des).powi(4));
        let interaction = leads
            .iter()
            .map(|l| {
                let s_star = p.following.standstill_gap_m
                    + (v * p.following.time_headway_s
                        + v * (v - l.v_mps) / (2.0 * (a_max * b).sqrt()))
                    .max(0.0);
                let s = l.gap0_m.max(0.1);
                -a_max * (s_star / s).powi(2)
            })
            .fold(0.0, f64::min);
        (free + interaction).clamp(-p.fallback.max_decel_mps2, a_max)
    }

    /// Full check and cost of one following candidate against the road and `gaps`; `None` if
    /// infeasible.
    ///
    /// With a finite `bound_g` [g] the evaluation also stops (`None`) as soon as Γ can no longer
    /// come out below it: the partial sums only grow, and the terminal cost is known upfront.
    ///
    /// `memo` is how far the road part of this candidate's Γ got in an earlier lane of the
    /// tick ([`crate::following_memo`]): the evaluation checks this lane's gaps over the samples
    /// summed there and resumes the summation from where it stopped, and leaves in `memo` how
    /// far it got. A candidate whose Γ can come out below `bound_g` gets the Γ of a single
    /// pass, bit for bit; one returned although its Γ is not below `bound_g` (its sums were
    /// already further than this lane's stop test looks) is never chosen either.
    fn evaluate_following(
        &self,
        tr: &SpeedTrajectory,
        gaps: &GapTable,
        bound_g: f64,
        memo: &mut FollowingCost,
        bounds: &BoundContext<'_>,
        minorants: &mut MinorantMemo,
    ) -> Option<CostBreakdown> {
        let p = self.params;
        let lim = SampleLimits::new(&p.limits, self.v0_mps);
        let (dt, n) = (p.horizon.sample_dt_s, self.samples);
        let ego_s = self.obs.ego.s_m;
        let (next_k, mut acc, mut v_end, mut cap_end, known_lb_g, bounded) = match *memo {
            FollowingCost::RoadInfeasible => return None,
            // A lower bound of its Γ found in an earlier lane (the road part of Γ is the same
            // in every lane) already reaches the bound.
            FollowingCost::Partial { lower_bound_g, .. }
                if bound_g.is_finite() && lower_bound_g >= bound_g =>
            {
                return None;
            }
            // Its Γ (without the lane's lead-aware terminal cost, which only adds) cannot come
            // out below the bound: not chosen, whatever the gaps.
            FollowingCost::Done(cost) if bound_g.is_finite() && cost.total_g >= bound_g => {
                return None;
            }
            FollowingCost::Done(cost) => {
                return (1..n + 1)
                    .all(|k| self.gap_sample_ok(tr, gaps, k))
                    .then_some(cost);
            }
            FollowingCost::Partial {
                next_k: 1,
                lower_bound_g,
                bounded,
                ..
            } => (
                1,
                CostAccumulator::default(),
                self.v0_mps,
                self.cap_here_mps,
                lower_bound_g,
                bounded,
            ),
            FollowingCost::Partial {
                next_k,
                acc,
                v_end_mps,
                cap_end_mps,
                lower_bound_g,
                bounded,
            } => (next_k, acc, v_end_mps, cap_end_mps, lower_bound_g, bounded),
        };
        let (terminal_g, s_h) = if bound_g.is_finite() {
            let (s_h, v_h) = tr.position_speed(n as f64 * dt);
            let (cap_h, _) = self.road.at(ego_s + s_h);
            (terminal_cost_g(&self.weights, self.table, v_h, cap_h), s_h)
        } else {
            (f64::NEG_INFINITY, f64::NAN)
        };
        let terminal_lb_g = terminal_g - 1e-9;
        let t_end = tr.duration_s();
        let v_t = tr.terminal_speed_mps();
        // Held at v_T after T: a = 0, j = 0, the same speed cell of the fuel table.
        let hold_ok =
            v_t >= -STANDSTILL_SPEED_TOLERANCE_MPS && within_dynamic_limits(0.0, 0.0, &p.limits);
        // Probe a few samples first (the end, the end of the manoeuvre, its middle): a
        // violation there makes the candidate infeasible, which the loop would find too; most
        // infeasible following candidates fail at a probe without summing anything.
        // `as usize` is `⌊·⌋.max(0) as usize` (see `terminal_speeds_into`).
        let k_poly = ((t_end / dt) as usize).min(n);
        for k in [n, k_poly, k_poly / 2] {
            match self.sample_check(tr, gaps, k) {
                SampleCheck::Feasible => {}
                SampleCheck::Road => {
                    *memo = FollowingCost::RoadInfeasible;
                    return None;
                }
                SampleCheck::Gap => return None,
            }
        }
        // This lane's gaps over the samples an earlier lane summed.
        if !(1..next_k).all(|k| self.gap_sample_ok(tr, gaps, k)) {
            return None;
        }
        // The tight bound (bounds before integration), once per candidate and tick: a
        // candidate that cannot come out below the bound is not summed (the memo keeps how far
        // it got, and the bound for the lanes after this one).
        let mut known_lb_g = known_lb_g;
        let bounded = bounded || bound_g.is_finite();
        if bound_g.is_finite() && !matches!(*memo, FollowingCost::Partial { bounded: true, .. }) {
            // A looser bound that already reaches `bound_g` leaves the tight one to a lane
            // with a higher bound.
            let mut complete = true;
            if let Some(lb) = candidate_lower_bound_until_g(
                bounds,
                minorants,
                tr,
                terminal_g,
                s_h,
                FOLLOWING_PIECES,
                bound_g,
            ) {
                known_lb_g = known_lb_g.max(lb.lower_bound_g);
                complete = lb.complete;
            }
            if let FollowingCost::Partial {
                lower_bound_g,
                bounded,
                ..
            } = memo
            {
                (*lower_bound_g, *bounded) = (known_lb_g, complete);
            }
            if known_lb_g >= bound_g {
                return None;
            }
        }
        let hold_cell = self.table.speed_cell(v_t);
        let held_lb_g = self.held_sample_lower_bound_g(v_t, hold_cell);
        let stop = |k: usize, acc, v_end_mps, cap_end_mps, lower_bound_g| FollowingCost::Partial {
            next_k: k,
            acc,
            v_end_mps,
            cap_end_mps,
            lower_bound_g,
            bounded,
        };
        // The polynomial part (a loop of its own: the same samples, in the same order, as one
        // loop over both parts with a branch per sample).
        let mut k = next_k;
        while k <= n {
            let t = sample_time_s(k, dt);
            if t > t_end {
                break;
            }
            let kin = tr.at(t);
            if kin.v_mps < -STANDSTILL_SPEED_TOLERANCE_MPS
                || !lim.dynamic_ok(kin.a_mps2, kin.jerk_mps3)
            {
                *memo = FollowingCost::RoadInfeasible;
                return None;
            }
            let (cap, sin_grade) = self.road.at(ego_s + kin.s_m);
            if kin.v_mps > lim.relaxed_cap_mps(cap, t) + TOLERANCE {
                *memo = FollowingCost::RoadInfeasible;
                return None;
            }
            if !gaps.satisfied(k, kin.s_m, kin.v_mps) {
                *memo = stop(k, acc, v_end, cap_end, known_lb_g);
                return None;
            }
            acc.add(
                self.table,
                dt,
                kin.v_mps,
                kin.a_mps2,
                kin.jerk_mps3,
                sin_grade,
                cap,
            );
            (v_end, cap_end) = (kin.v_mps, cap);
            if k % 8 == 0 {
                // Nothing is counted for the rest while on the polynomial (`+ 0.0`: the bits
                // of the single loop's sum with its rest term).
                let lb = acc.partial_total_g(&self.weights) + terminal_lb_g + 0.0;
                if lb >= bound_g {
                    *memo = stop(k + 1, acc, v_end, cap_end, known_lb_g.max(lb));
                    return None;
                }
            }
            k += 1;
        }
        // Held at v_T from here.
        // The tight bound of the held rest, tried once, at the first stop test while held.
        let mut tail_tried = false;
        while k <= n {
            let t = sample_time_s(k, dt);
            if !hold_ok {
                *memo = FollowingCost::RoadInfeasible;
                return None;
            }
            let (s_m, _) = tr.position_speed(t);
            let (cap, sin_grade) = self.road.at(ego_s + s_m);
            if v_t > lim.relaxed_cap_mps(cap, t) + TOLERANCE {
                *memo = FollowingCost::RoadInfeasible;
                return None;
            }
            if !gaps.satisfied(k, s_m, v_t) {
                *memo = stop(k, acc, v_end, cap_end, known_lb_g);
                return None;
            }
            let rate = self
                .table
                .rate_in_cell_gps(hold_cell, equivalent_accel_mps2(0.0, sin_grade));
            acc.add_held(rate, dt, v_t, cap);
            (v_end, cap_end) = (v_t, cap);
            if k % 8 == 0 {
                let partial_g = acc.partial_total_g(&self.weights) + terminal_lb_g;
                let mut lb = partial_g + held_rest_lower_bound_g(held_lb_g, n - k);
                if lb < bound_g && bound_g.is_finite() && !tail_tried {
                    tail_tried = true;
                    if let Some(tail_g) = self.held_tail_lower_bound_g(bounds, minorants, tr, k) {
                        lb = lb.max(partial_g + tail_g);
                    }
                }
                if lb >= bound_g {
                    *memo = stop(k + 1, acc, v_end, cap_end, known_lb_g.max(lb));
                    return None;
                }
            }
            k += 1;
        }
        let cost = acc.finish(&self.weights, self.table, v_end, cap_end);
        *memo = FollowingCost::Done(cost);
        Some(cost)
    }

    /// A lower bound of what one sample held at `v_T` [m/s] (`hold_cell` its speed cell) adds
    /// to Γ [g]: the lowest fuel rate at `v_T` over the grades of the road, and the
    /// shortfall against the lowest cap, for one `Δt`.
    fn held_sample_lower_bound_g(&self, v_t_mps: f64, hold_cell: SpeedCell) -> f64 {
        let (sin_lo, sin_hi) = self.road.sin_range();
        let rate_gps = self.table.min_rate_in_cell_gps(
            hold_cell,
            equivalent_accel_mps2(0.0, sin_lo),
            equivalent_accel_mps2(0.0, sin_hi),
        );
        let dt = self.params.horizon.sample_dt_s;
        let w = &self.weights;
        w.fuel_per_g * rate_gps * dt
            + w.progress_g_per_m * (self.road.min_cap_mps() - v_t_mps).max(0.0) * dt
    }

    /// Whether sample `k` (1…N) of a candidate keeps every gap.
    #[inline(always)]
    fn gap_sample_ok(&self, tr: &SpeedTrajectory, gaps: &GapTable, k: usize) -> bool {
        let (s, v) = tr.position_speed(sample_time_s(k, self.params.horizon.sample_dt_s));
        gaps.satisfied(k, s, v)
    }

    /// Whether sample `k` (1…N; none for 0) of a candidate passes every check of the
    /// summation loop, and if not whether a road or a gap check fails.
    fn sample_check(&self, tr: &SpeedTrajectory, gaps: &GapTable, k: usize) -> SampleCheck {
        if k == 0 {
            return SampleCheck::Feasible;
        }
        let p = self.params;
        let lim = SampleLimits::new(&p.limits, self.v0_mps);
        let t = sample_time_s(k, p.horizon.sample_dt_s);
        let kin = tr.at(t);
        if kin.v_mps < -STANDSTILL_SPEED_TOLERANCE_MPS || !lim.dynamic_ok(kin.a_mps2, kin.jerk_mps3)
        {
            return SampleCheck::Road;
        }
        let (cap, _) = self.road.at(self.obs.ego.s_m + kin.s_m);
        if kin.v_mps > lim.relaxed_cap_mps(cap, t) + TOLERANCE {
            SampleCheck::Road
        } else if gaps.satisfied(k, kin.s_m, kin.v_mps) {
            SampleCheck::Feasible
        } else {
            SampleCheck::Gap
        }
    }

    /// Sums a velocity-keeping candidate's Γ from where `pc` got to, checking the road
    /// constraints, until it is complete, infeasible, or (at a multiple of 8 samples) the
    /// partial sums plus `terminal_lb_g` reach `bound_g` [g]; `pc` then keeps the sums and the
    /// lower bound reached. The samples and their order are those of a single pass.
    fn sum_velocity_keeping(
        &self,
        tr: &SpeedTrajectory,
        pc: &mut PartialCost,
        terminal_lb_g: f64,
        bound_g: f64,
        bounds: &BoundContext<'_>,
        minorants: &mut MinorantMemo,
    ) -> Summation {
        let p = self.params;
        let lim = SampleLimits::new(&p.limits, self.v0_mps);
        let (dt, n) = (p.horizon.sample_dt_s, self.samples);
        let ego_s = self.obs.ego.s_m;
        let t_end = tr.duration_s();
        let v_t = tr.terminal_speed_mps();
        // Held at v_T after T: a = 0, j = 0, the same speed cell of the fuel table, and the
        // end of the stretch the uniform-road shortcut looks at is the same for every sample.
        let hold_ok =
            v_t >= -STANDSTILL_SPEED_TOLERANCE_MPS && within_dynamic_limits(0.0, 0.0, &p.limits);
        let hold_cell = self.table.speed_cell(v_t);
        let held_lb_g = self.held_sample_lower_bound_g(v_t, hold_cell);
        let uniform_end = self
            .road
            .uniform_end(ego_s + tr.position_speed(n as f64 * dt).0);
        let mut acc = pc.acc;
        let (mut v_end, mut cap_end) = (pc.v_end_mps, pc.cap_end_mps);
        let mut k = pc.next_k;
        let quartic = tr.quartic_sampler();
        // The stop test's lower bound of Γ [g]: the sums so far and the terminal cost, and
        // with `rest_g` [g] (a lower bound of the samples after the last summed) added.
        let lower_bound = |acc: &CostAccumulator, rest_g: f64| {
            let partial_g = acc.partial_total_g(&self.weights) + terminal_lb_g;
            (partial_g, partial_g + rest_g)
        };
        // The polynomial part (a loop of its own: the same samples, in the same order, as one
        // loop over both parts with a branch per sample).
        while k <= n {
            let t = sample_time_s(k, dt);
            if t > t_end {
                break;
            }
            // `t ≤ T` here: the polynomial's state (by the quartic's folded coefficients, the
            // same bits, when it is one, as every velocity-keeping candidate is).
            let kin = match &quartic {
                Some(q) => {
                    let [s_m, v_mps, a_mps2, jerk_mps3] = q.eval(t);
                    Kinematics {
                        s_m,
                        v_mps,
                        a_mps2,
                        jerk_mps3,
                    }
                }
                None => tr.at(t),
            };
            if kin.v_mps < -STANDSTILL_SPEED_TOLERANCE_MPS
                || !lim.dynamic_ok(kin.a_mps2, kin.jerk_mps3)
            {
                return Summation::Infeasible;
            }
            let (cap, sin_grade) = self.road.at(ego_s + kin.s_m);
            if kin.v_mps > lim.relaxed_cap_mps(cap, t) + TOLERANCE {
                return Summation::Infeasible;
            }
            acc.add(
                self.table,
                dt,
                kin.v_mps,
                kin.a_mps2,
                kin.jerk_mps3,
                sin_grade,
                cap,
            );
            (v_end, cap_end) = (kin.v_mps, cap);
            if k % 8 == 0 && bound_g.is_finite() {
                let (_, lb) = lower_bound(&acc, 0.0);
                if lb >= bound_g {
                    *pc = PartialCost {
                        next_k: k + 1,
                        acc,
                        v_end_mps: v_end,
                        cap_end_mps: cap_end,
                        lower_bound_g: lb.max(pc.lower_bound_g),
                    };
                    return Summation::Stopped;
                }
            }
            k += 1;
        }
        // Held at v_T from here.
        // The tight bound of the held rest, tried once, at the first stop test while held.
        let mut tail_tried = false;
        while k <= n {
            let t = sample_time_s(k, dt);
            // On a uniform stretch of road every remaining sample is the same, so add them at
            // once (exactly what the loop would add).
            let (s_m, _) = tr.position_speed(t);
            if let Some((cap, sin_grade)) = self.road.uniform_from(ego_s + s_m, uniform_end) {
                if v_t > cap + TOLERANCE {
                    return Summation::Infeasible;
                }
                acc.add_repeated(n - k + 1, self.table, dt, v_t, 0.0, 0.0, sin_grade, cap);
                (v_end, cap_end) = (v_t, cap);
                k = n + 1;
                break;
            }
            if !hold_ok {
                return Summation::Infeasible;
            }
            let (cap, sin_grade) = self.road.at(ego_s + s_m);
            if v_t > lim.relaxed_cap_mps(cap, t) + TOLERANCE {
                return Summation::Infeasible;
            }
            let rate = self
                .table
                .rate_in_cell_gps(hold_cell, equivalent_accel_mps2(0.0, sin_grade));
            acc.add_held(rate, dt, v_t, cap);
            (v_end, cap_end) = (v_t, cap);
            if k % 8 == 0 && bound_g.is_finite() {
                let (partial_g, mut lb) =
                    lower_bound(&acc, held_rest_lower_bound_g(held_lb_g, n - k));
                if lb < bound_g && !tail_tried {
                    tail_tried = true;
                    if let Some(tail_g) = self.held_tail_lower_bound_g(bounds, minorants, tr, k) {
                        lb = lb.max(partial_g + tail_g);
                    }
                }
                if lb >= bound_g {
                    *pc = PartialCost {
                        next_k: k + 1,
                        acc,
                        v_end_mps: v_end,
                        cap_end_mps: cap_end,
                        lower_bound_g: lb.max(pc.lower_bound_g),
                    };
                    return Summation::Stopped;
                }
            }
            k += 1;
        }
        pc.next_k = k;
        Summation::Done(acc.finish(&self.weights, self.table, v_end, cap_end))
    }

    /// [`held_tail_lower_bound_g`] of the samples after `k` (1…N) of `tr`, held there.
    #[cold]
    #[inline(never)]
    fn held_tail_lower_bound_g(
        &self,
        bounds: &BoundContext<'_>,
        minorants: &mut MinorantMemo,
        tr: &SpeedTrajectory,
        k: usize,
    ) -> Option<f64> {
        let (dt, n) = (self.params.horizon.sample_dt_s, self.samples);
        let ego_s = self.obs.ego.s_m;
        held_tail_lower_bound_g(
            bounds,
            minorants,
            tr.terminal_speed_mps(),
            ego_s + tr.position_speed(k as f64 * dt).0,
            ego_s + tr.position_speed(n as f64 * dt).0,
            n - k,
        )
    }

    /// Gap constraints only (for road-feasible velocity-keeping candidates): whether every
    /// sample keeps every gap. Sample `*violated_k` is tried first; when a sample violates a
    /// gap, `*violated_k` becomes that sample. The outcome is that of checking every sample.
    fn gaps_ok(
        &self,
        tr: &SpeedTrajectory,
        max_speed_mps: f64,
        gaps: &GapTable,
        violated_k: &mut usize,
    ) -> bool {
        if gaps.is_empty() || gaps.surely_satisfied(max_speed_mps) {
            return true;
        }
        let n = self.samples;
        let tried_k = *violated_k;
        if !self.gap_sample_ok(tr, gaps, tried_k) {
            return false;
        }
        // Every 8th sample from the end first, where a violation of a candidate faster than
        // its lead shows first, then every other sample (those already checked passed).
        let mut k = n;
        while k >= 1 {
            if !self.gap_sample_ok(tr, gaps, k) {
                *violated_k = k;
                return false;
            }
            k = k.saturating_sub(8);
        }
        let mut next_checked = (n - 1) % 8 + 1;
        for k in 1..n + 1 {
            if k == next_checked {
                next_checked += 8;
                continue;
            }
            if k != tried_k && !self.gap_sample_ok(tr, gaps, k) {
                *violated_k = k;
                return false;
            }
        }
        true
    }
}

/// A lower bound [g] of what the last `count` samples add to Γ when they are all held
/// (`held_sample_g` [g] a lower bound of one, [`CruiseContext::held_sample_lower_bound_g`]),
/// lowered by a margin far above the rounding of the sums it stands for (so that the summation
/// can stop as soon as the sums so far plus this reach the best Γ: bounds before integration
/// of the rest of the horizon).
fn held_rest_lower_bound_g(held_sample_g: f64, count: usize) -> f64 {
    (count as f64 * held_sample_g * (1.0 - 1e-12) - 1e-9).max(0.0)
}

/// The bound a lane prunes candidates against [g]: the best Γ found so far (`∞` before the
/// first), or the warm bound `warm_g` [g] if lower ([`CruiseContext::warm_bound_g`]). A NaN
/// best stays NaN (as without the warm bound).
fn pruning_bound_g(best_g: f64, warm_g: f64) -> f64 {
    if warm_g < best_g { warm_g } else { best_g }
}

/// The next double above finite `x`.
fn next_up(x: f64) -> f64 {
    if x == 0.0 {
        f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}

/// Samples on the polynomial part and held after it, as [`CruiseContext::lower_bound_g`]
/// counts them for one duration [-].
#[derive(Debug, Clone, Copy)]
struct WeakBoundCounts {
    polynomial: f64,
    held: f64,
}

/// O(1) necessary check of a velocity-keeping quartic's acceleration and jerk over `[0, T]`:
/// its jerk is linear in `t` (extremes at the ends) and its acceleration quadratic (extremes at
/// the ends or the vertex).
///
/// At `t = 0` the state's acceleration and jerk are `2c2 + 0·(…)` and `6c3 + 0·(…)`; they are
/// taken as `2c2` and `6c3` ([`quartic_start_accel_jerk`]), which gives the same outcome.
fn quartic_dynamics_ok(tr: &SpeedTrajectory, lim: &SampleLimits) -> bool {
    let t_end = tr.duration_s();
    let (a0, j0) = quartic_start_accel_jerk(tr);
    let k1 = tr.at(t_end);
    if !lim.dynamic_ok(a0, j0) || !lim.dynamic_ok(k1.a_mps2, k1.jerk_mps3) {
        return false;
    }
    // Vertex of a(t): where the (linear) jerk crosses zero.
    let j1 = k1.jerk_mps3;
    if j0 * j1 < 0.0 {
        let t_v = t_end * j0 / (j0 - j1);
        let kv = tr.at(t_v);
        return lim.dynamic_ok(kv.a_mps2, 0.0);
    }
    true
}

/// Acceleration [m/s²] and jerk [m/s³] of a quartic at `t = 0` for [`quartic_dynamics_ok`]:
/// `(2c2, 6c3)`. [`SpeedTrajectory::at`]`(0)` adds `0·(…)` to each: `±0` when the bracket is
/// finite, which changes no comparison (nor `|·|`); the bracket is infinite or NaN only if
/// `6c3`, `12c4` or `24c4` is, and then the check fails either way — `6c3` by the jerk here,
/// `12c4` or `24c4` (`24c4` is infinite whenever `12c4` is) by the jerk at `T`, `6c3 +
/// T·(24c4 + 0)`, which is then infinite or NaN.
fn quartic_start_accel_jerk(tr: &SpeedTrajectory) -> (f64, f64) {
    let c = &tr.polynomial().c;
    (2.0 * c[2], 6.0 * c[3])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observation::{SignalObservation, SignalState, VehicleObservation};
    use crate::testing::{curved_graded_preview, empty_road, kmh, synthetic_fuel_table};

    fn veh(gap_m: f64, v_mps: f64, a_mps2: f64) -> Option<VehicleObservation> {
        Some(VehicleObservation {
            gap_m,
            v_mps,
            a_mps2,
            length_m: 4.5,
        })
    }

    /// `quartic_dynamics_ok` as it was before the start state came from the coefficients: with
    /// the state [`SpeedTrajectory::at`] gives at `t = 0`.
    fn quartic_dynamics_ok_by_eval(tr: &SpeedTrajectory, lim: &SampleLimits) -> bool {
        let t_end = tr.duration_s();
        let (k0, k1) = (tr.at(0.0), tr.at(t_end));
        if !lim.dynamic_ok(k0.a_mps2, k0.jerk_mps3) || !lim.dynamic_ok(k1.a_mps2, k1.jerk_mps3) {
            return false;
        }
        let (j0, j1) = (k0.jerk_mps3, k1.jerk_mps3);
        if j0 * j1 < 0.0 {
            let t_v = t_end * j0 / (j0 - j1);
            return lim.dynamic_ok(tr.at(t_v).a_mps2, 0.0);
        }
        true
    }

    #[test]
    fn quartic_start_state_from_coefficients_gives_the_same_check() {
        let lim = SampleLimits::new(&PlannerParams::default().limits, 20.0);
        let mut rng = crate::testing::XorShift64::new(0x2545_f491_4f6c_dd1d);
        let mut uniform = |lo: f64, hi: f64| rng.uniform(lo, hi);
        let (mut passed, mut failed) = (0, 0);
        let extremes = [
            0.0,
            -0.0,
            1e-300,
            1e300,
            f64::MAX,
            -f64::MAX,
            f64::INFINITY,
            f64::NAN,
        ];
        for case in 0..20_000 {
            let (v0, a0, v1, t) = if case % 4 == 0 {
                // Values whose coefficients overflow, vanish or are not finite.
                let pick = |u: f64| extremes[(u * extremes.len() as f64) as usize];
                (
                    pick(uniform(0.0, 1.0)),
                    uniform(-3.0, 2.0),
                    pick(uniform(0.0, 1.0)),
                    [1e-300, 1e-160, 0.5, 1e160][(uniform(0.0, 4.0)) as usize],
                )
            } else {
                (
                    uniform(0.0, 40.0),
                    uniform(-4.0, 3.0),
                    uniform(0.0, 40.0),
                    uniform(0.5, 12.0),
                )
            };
            let tr = SpeedTrajectory::velocity_keeping(v0, a0, v1, t);
            let ok = quartic_dynamics_ok(&tr, &lim);
            assert_eq!(
                ok,
                quartic_dynamics_ok_by_eval(&tr, &lim),
                "{v0} {a0} {v1} {t}"
            );
            if ok {
                passed += 1;
            } else {
                failed += 1;
            }
        }
        // Both outcomes occur often enough for the comparison to mean something.
        assert!(
            passed > 2_000 && failed > 2_000,
            "{passed} passed, {failed} failed"
        );
    }

    /// Three lanes with a lead each on the bench's curved, graded road, the ego at `v0` [m/s]
    /// and `a0` [m/s²] in the middle lane; with `red`, a red stop line 160 m ahead.
    fn three_leads(v0: f64, a0: f64, red: bool) -> Observation {
        let mut o = empty_road(3, 1, v0, kmh(112.0));
        o.ego.a_mps2 = a0;
        o.current_lane.lead = veh(48.0, 26.0, -0.3);
        o.left_lane.as_mut().unwrap().lead = veh(70.0, 30.0, 0.2);
        o.right_lane.as_mut().unwrap().lead = veh(45.0, 24.0, 0.0);
        o.road_preview = curved_graded_preview(o.ego.s_m);
        if red {
            o.signals.push(SignalObservation {
                stop_line_s_m: o.ego.s_m + 160.0,
                state: SignalState::Red,
                time_to_change_s: 20.0,
            });
        }
        o
    }

    /// Every lane of a tick planned on one set (the memos of the earlier lanes in it) gives
    /// the plan of a fresh set, bit for bit: three lanes, then the corridors of two of them,
    /// with and without a red stop line (a lead of every lane), over a grid of ego states.
    #[test]
    fn lanes_planned_on_a_shared_set_are_those_of_a_fresh_set() {
        let (params, table) = (PlannerParams::default(), synthetic_fuel_table());
        let mut shared = VelocityKeepingSet::default();
        let mut planned = 0;
        for v0 in [8.0, 20.0, 26.0, 28.0, 31.0] {
            for a0 in [-1.5, 0.0, 0.8] {
                for red in [false, true] {
                    let o = three_leads(v0, a0, red);
                    let ctx = CruiseContext::new(&params, &table, &o);
                    ctx.velocity_keeping_into(&mut shared);
                    let (left, right) = (
                        o.left_lane.as_ref().unwrap(),
                        o.right_lane.as_ref().unwrap(),
                    );
                    let both = |a: &LaneObservation, b: &LaneObservation| {
                        let mut leads = ctx.lane_leads(a);
                        leads.extend(ctx.lane_leads(b));
                        leads
                    };
                    // A car cut in close ahead and pulling away: its gap binds early in
                    // the horizon only, after the current lane's candidates got far.
                    let mut cut_in = ctx.lane_leads(&o.current_lane);
                    cut_in.push(LeadPrediction {
                        gap0_m: 20.0,
                        v_mps: v0 - 2.0,
                        a_mps2: 2.5,
                        source: LeadSource::Vehicle,
                    });
                    for leads in [
                        ctx.lane_leads(right),
                        ctx.lane_leads(&o.current_lane),
                        ctx.lane_leads(left),
                        both(&o.current_lane, left),
                        both(&o.current_lane, right),
                        both(left, right),
                        cut_in.clone(),
                    ] {
                        let fresh = ctx.plan(&mut ctx.velocity_keeping(), &leads);
                        let on_shared = ctx.plan(&mut shared, &leads);
                        assert_eq!(
                            format!("{on_shared:?}"),
                            format!("{fresh:?}"),
                            "v0 {v0}, a0 {a0}, red {red}"
                        );
                        planned += usize::from(fresh.best.is_some());
                    }
                }
            }
        }
        // Most of these plans find a candidate (the comparison is not between
        // empty plans).
        assert!(
            planned >= 90,
            "{planned} of 210 plans with a best candidate"
        );
    }

    /// A warm start changes nothing: every lane planned from a hint — its own winner, another
    /// lane's, the winner of a tick with another ego state, an infeasible or absent member —
    /// gives the plan without one, bit for bit (`checked` included).
    #[test]
    fn warm_started_plans_are_those_without_a_hint() {
        let (params, table) = (PlannerParams::default(), synthetic_fuel_table());
        let mut winners: Vec<CandidateId> = vec![
            CandidateId::VelocityKeeping {
                duration_s: 4.0,
                terminal_speed_mps: 0.0,
            },
            CandidateId::VelocityKeeping {
                duration_s: 4.5,
                terminal_speed_mps: 20.0,
            },
            CandidateId::Following {
                lead_index: 5,
                lead: LeadSource::Vehicle,
                duration_index: 0,
                offset_index: 0,
            },
            CandidateId::Following {
                lead_index: 0,
                lead: LeadSource::StopLine,
                duration_index: 3,
                offset_index: 1,
            },
        ];
        let (mut planned, mut warm_finite) = (0, 0);
        for v0 in [8.0, 20.0, 26.0, 28.0, 31.0] {
            for a0 in [-1.5, 0.0, 0.8] {
                for red in [false, true] {
                    let o = three_leads(v0, a0, red);
                    let ctx = CruiseContext::new(&params, &table, &o);
                    let lanes = [
                        ctx.lane_leads(o.right_lane.as_ref().unwrap()),
                        ctx.lane_leads(&o.current_lane),
                        ctx.lane_leads(o.left_lane.as_ref().unwrap()),
                    ];
                    for leads in &lanes {
                        let cold = ctx.plan(&mut ctx.velocity_keeping(), leads);
                        if let Some(b) = cold.best {
                            winners.push(b.id);
                            planned += 1;
                        }
                        for &hint in &winners {
                            let mut vk = ctx.velocity_keeping();
                            vk.gaps.rebuild(
                                leads.iter().map(|&l| {
                                    GapConstraint::new(
                                        l,
                                        ctx.v0_mps,
                                        params.horizon.horizon_s,
                                        &params.following,
                                    )
                                }),
                                ctx.samples,
                                params.horizon.sample_dt_s,
                                &params.following,
                            );
                            warm_finite +=
                                usize::from(ctx.warm_bound_g(&mut vk, leads, hint).is_finite());
                            let warm =
                                ctx.plan_warm(&mut ctx.velocity_keeping(), leads, Some(hint));
                            assert_eq!(
                                format!("{warm:?}"),
                                format!("{cold:?}"),
                                "v0 {v0}, a0 {a0}, red {red}, hint {hint:?}"
                            );
                        }
                    }
                }
            }
        }
        // Most lanes have a winner, and many hints give a finite warm bound (the comparison
        // is not between plans that ignored their hints).
        println!("{planned} lanes with a winner, {warm_finite} finite warm bounds");
        assert!(planned >= 45, "{planned} of 90 lanes with a winner");
        assert!(warm_finite >= 500, "{warm_finite} finite warm bounds");
    }
}
