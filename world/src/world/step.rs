//! One fixed step of the traffic: accelerations, lane-change decisions, integration, lane
//! bookkeeping, outflow and inflow.

use super::interval_sweep::IntervalSweep;
use super::model::Lead;
use super::prune::OldFollowerBound;
use super::route_index::RouteHint;
use super::{World, WorldError};
use crate::Ego;
use crate::map::{LaneEnd, LaneInterval};
use crate::traffic::mobil::{self, Direction, LaneChangeAccels};
use crate::traffic::{LaneChange, Vehicle, idm};

/// Largest step accepted \[s\].
pub const MAX_STEP_S: f64 = 1.0;

/// A neighbour found by a lane search: a traffic vehicle (index) or the ego.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Agent {
    Traffic(usize),
    Ego,
}

impl World {
    /// Advances the world by `dt_s` \[s\] (0.1 s by default), with the ego (if any) as an
    /// obstacle that traffic follows and yields to. Deterministic: the same map, preset, seed
    /// and sequence of calls give bit-identical states.
    pub fn step(&mut self, dt_s: f64, ego: Option<&Ego>) -> Result<(), WorldError> {
        if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= MAX_STEP_S) {
            return Err(WorldError::BadStep { dt_s });
        }
        if let Some(e) = ego {
            self.check_ego(e)?;
        }
        self.ego = ego.copied();
        self.follow_ego(dt_s);
        self.update_scripts(dt_s);
        self.compute_accelerations();
        self.decide_lane_changes();
        self.integrate(dt_s);
        self.sort_lanes();
        self.advance_lane_changes(dt_s);
        self.apply_sinks();
        self.apply_sources();
        self.step_ramps(dt_s);
        self.apply_window();
        self.t_s += dt_s;
        self.stats.steps += 1;
        Ok(())
    }

    fn check_ego(&self, e: &Ego) -> Result<(), WorldError> {
        let bad = |problem: String, allowed: &str| WorldError::BadEgo {
            problem,
            allowed: allowed.into(),
        };
        for (name, x) in [("s_m", e.s_m), ("v_mps", e.v_mps), ("a_mps2", e.a_mps2)] {
            if !x.is_finite() {
                return Err(bad(format!("{name} = {x}"), "finite values"));
            }
        }
        if !(1.0..=25.0).contains(&e.length_m) || !(1.0..=3.0).contains(&e.width_m) {
            return Err(bad(
                format!("length {} m, width {} m", e.length_m, e.width_m),
                "length 1–25 m, width 1–3 m",
            ));
        }
        let n = self.lanes.len() as u8;
        if e.lane >= n
            || e.target_lane
                .is_some_and(|t| t >= n || t.abs_diff(e.lane) != 1)
        {
            return Err(bad(
                format!("lane {} / target lane {:?}", e.lane, e.target_lane),
                &format!(
                    "lane 0 to {} and a target lane next to it",
                    n.saturating_sub(1)
                ),
            ));
        }
        Ok(())
    }

    /// Per-vehicle acceleration: for each lane it occupies, IDM (or scripted) behind its leader
    /// there, the lane end and signals; the minimum over its lanes.
    // Out of line, as the step's other once-per-step passes: apart, their loops compile to
    // fewer instructions (callgrind, `benches/step.rs`).
    #[inline(never)]
    fn compute_accelerations(&mut self) {
        self.compute_desired_speeds();
        let mut acc = std::mem::take(&mut self.acc);
        acc.clear();
        acc.resize(self.vehicles.len(), f64::INFINITY);
        // The per-vehicle slices cut to one length: one bounds check serves all of them.
        let n = self.vehicles.len();
        let (vehicles, v0s, signals) = (&self.vehicles[..n], &self.v0[..n], &self.signal_lead[..n]);
        let acc_n = &mut acc[..n];
        for (lane, list) in self.lanes.iter().enumerate() {
            let ego = self.ego.filter(|e| e.occupies(lane as u8));
            let ego_rank = ego.map_or(usize::MAX, |e| {
                list.partition_point(|&j| self.vehicles[j as usize].s_m < e.s_m)
            });
            let mut stretches = IntervalSweep::new(self.map.lane_intervals(lane as u8));
            for (k, &i) in list.iter().enumerate() {
                let v = &vehicles[i as usize];
                let here = stretches.at(v.s_m);
                let lead = match ego {
                    Some(e) if k + 1 == ego_rank => Some(Lead {
                        gap_m: e.rear_m() - v.s_m,
                        v_mps: e.v_mps,
                    }),
                    _ => match list.get(k + 1) {
                        Some(&j) => {
                            let l = &vehicles[j as usize];
                            Some(Lead {
                                gap_m: l.rear_m() - v.s_m,
                                v_mps: l.v_mps,
                            })
                        }
                        // The frontmost vehicle (the ego is not ahead of it: that is the
                        // arm above); with a traffic window it follows the traffic beyond.
                        None => self.phantom_lead(v),
                    },
                };
                let v0 = v0s[i as usize];
                let signal = signals[i as usize];
                let a = self.accel_in_lane_with_signal(v, v0, lane as u8, here, lead, signal);
                let slot = &mut acc_n[i as usize];
                if a < *slot {
                    *slot = a;
                }
            }
        }
        self.acc = acc;
    }

    /// Every vehicle's desired speed at its current position, in id order. Positions and speeds
    /// do not change until [`Self::integrate`], so one evaluation per vehicle serves the whole
    /// step (a vehicle changing lanes is listed twice, and MOBIL asks again for followers).
    /// Also every vehicle's signal obstacle (lane-independent, read by every lane's
    /// acceleration of the step).
    // Out of line (see `Self::compute_accelerations`).
    #[inline(never)]
    fn compute_desired_speeds(&mut self) {
        // Each vehicle's segment and next signal looked up first where they were in the last
        // step (`RouteIndex::segment_index_near`: the same answers from any hint; a vehicle
        // new since then has none).
        let mut hints = std::mem::take(&mut self.route_hints);
        hints.resize(self.vehicles.len(), RouteHint::NONE);
        let mut v0 = std::mem::take(&mut self.v0);
        v0.clear();
        v0.extend(self.vehicles.iter().zip(hints.iter_mut()).map(|(v, h)| {
            let k = self.route.segment_index_near(v.s_m, &mut h.segment);
            self.desired_speed_in(v, v.s_m, k)
        }));
        self.v0 = v0;
        let mut states = std::mem::take(&mut self.signal_states);
        super::model::signal_states(&self.map, self.t_s, &mut states);
        let mut signal = std::mem::take(&mut self.signal_lead);
        signal.clear();
        signal.extend(self.vehicles.iter().zip(hints.iter_mut()).map(|(v, h)| {
            let next = self.route.next_signal_near(v.s_m, &mut h.signal);
            self.signal_obstacle_of(v, next, Some(&states))
        }));
        self.signal_lead = signal;
        self.signal_states = states;
        self.route_hints = hints;
    }

    /// Leader (first at or ahead of `s`) and follower (last behind `s`) in `lane`, skipping
    /// vehicle `skip`, the ego included if it occupies the lane. Reads the position mirror
    /// `lane_s`, so only while lane changes are decided.
    /// `hint` is a guess of the split index (any value gives the same answer). A vehicle is
    /// listed at most once in a lane, so `skip` is looked for among the two entries next to the
    /// split only ([`first_other`]). Always inlined (into each direction of a decision;
    /// fewer instructions than the call, callgrind).
    #[inline(always)]
    pub(crate) fn neighbours(
        &self,
        lane: u8,
        s: f64,
        skip: usize,
        hint: u32,
    ) -> (Option<Agent>, Option<Agent>) {
        let list = &self.lanes[lane as usize];
        debug_assert_eq!(self.lane_s[lane as usize].len(), list.len());
        let p = partition_point_from(&self.lane_s[lane as usize], s, hint as usize);
        let mut leader = first_other(&list[p..], skip).map(Agent::Traffic);
        let mut follower = first_other_rev(&list[..p], skip).map(Agent::Traffic);
        if let Some(e) = self.ego.filter(|e| e.occupies(lane)) {
            if e.s_m >= s {
                if leader.is_none_or(|l| e.s_m < self.agent_s(l)) {
                    leader = Some(Agent::Ego);
                }
            } else if follower.is_none_or(|f| e.s_m > self.agent_s(f)) {
                follower = Some(Agent::Ego);
            }
        }
        (leader, follower)
    }

    /// The leader half of [`Self::neighbours`] alone (the same answer: the first entry at or
    /// ahead of `s` other than `skip`, or the ego if it occupies the lane at or ahead of `s`
    /// and behind that entry). Always inlined (into each direction of a decision).
    /// Also returns the split of `s` in the lane (`partition_point`), for
    /// [`Self::follower_at_split`].
    #[inline(always)]
    pub(super) fn leader(
        &self,
        lane: u8,
        s: f64,
        skip: usize,
        hint: u32,
    ) -> (Option<Agent>, usize) {
        let list = &self.lanes[lane as usize];
        let p = partition_point_from(&self.lane_s[lane as usize], s, hint as usize);
        let leader = first_other(&list[p..], skip).map(Agent::Traffic);
        let leader = match self.ego.filter(|e| e.occupies(lane)) {
            Some(e) if e.s_m >= s && leader.is_none_or(|l| e.s_m < self.agent_s(l)) => {
                Some(Agent::Ego)
            }
            _ => leader,
        };
        (leader, p)
    }

    /// The follower half of [`Self::neighbours`] alone (the same answer: the last entry
    /// behind `s` other than `skip`, or the ego if it occupies the lane behind `s` and
    /// ahead of that entry).
    pub(super) fn follower(&self, lane: u8, s: f64, skip: usize, hint: u32) -> Option<Agent> {
        let p = partition_point_from(&self.lane_s[lane as usize], s, hint as usize);
        self.follower_at_split(lane, s, skip, p)
    }

    /// [`Self::follower`] with `p` the split of `s` in the lane (`partition_point(x < s)` of
    /// its positions, as [`Self::leader`] returns it) instead of a hint.
    #[inline(always)]
    fn follower_at_split(&self, lane: u8, s: f64, skip: usize, p: usize) -> Option<Agent> {
        let list = &self.lanes[lane as usize];
        let follower = first_other_rev(&list[..p], skip).map(Agent::Traffic);
        match self.ego.filter(|e| e.occupies(lane)) {
            // As in `neighbours`: the ego at or ahead of `s` is no follower.
            Some(e) if e.s_m >= s => follower,
            Some(e) if follower.is_none_or(|f| e.s_m > self.agent_s(f)) => Some(Agent::Ego),
            _ => follower,
        }
    }

    /// The agent's front position \[m\]. The agent helpers are always inlined: fewer
    /// instructions in the decisions than the calls (callgrind, `benches/step.rs`).
    #[inline(always)]
    pub(crate) fn agent_s(&self, a: Agent) -> f64 {
        match a {
            Agent::Traffic(i) => self.vehicles[i].s_m,
            Agent::Ego => self.ego.map_or(0.0, |e| e.s_m),
        }
    }

    /// The agent's rear position \[m\] and speed [m/s].
    #[inline(always)]
    fn agent_rear_v(&self, a: Agent) -> (f64, f64) {
        match a {
            Agent::Traffic(i) => (self.vehicles[i].rear_m(), self.vehicles[i].v_mps),
            Agent::Ego => self.ego.map_or((0.0, 0.0), |e| (e.rear_m(), e.v_mps)),
        }
    }

    /// The agent's acceleration this step (traffic: as computed; ego: as given).
    #[inline(always)]
    pub(super) fn agent_acc_now(&self, a: Agent) -> f64 {
        match a {
            Agent::Traffic(i) => self.acc[i],
            Agent::Ego => self.ego.map_or(0.0, |e| e.a_mps2),
        }
    }

    /// The acceleration `follower` would have behind `lead` (car-following only; the ego is
    /// modelled as a default IDM car at the speed limit).
    fn agent_acc_behind(&self, follower: Agent, lane: u8, lead: Option<Lead>) -> f64 {
        match follower {
            Agent::Traffic(i) => {
                let v = &self.vehicles[i];
                let v0 = if self.map.lane_slowdowns.is_empty() {
                    self.v0[i]
                } else {
                    self.lane_desired_speed(v, self.v0[i], lane)
                };
                self.follow_accel(v, v0, lead)
            }
            Agent::Ego => {
                let Some(e) = self.ego else { return 0.0 };
                let v0 = self.map.segment_at(e.s_m).speed_limit_mps;
                idm::acceleration(
                    &self.params.car_idm,
                    e.v_mps,
                    v0,
                    lead.map(|l| (l.gap_m, e.v_mps - l.v_mps)),
                )
            }
        }
    }

    /// `lead` as seen from an agent whose front is at `s_front`.
    #[inline(always)]
    pub(super) fn lead_for(&self, lead: Option<Agent>, s_front: f64) -> Option<Lead> {
        lead.map(|l| {
            let (rear, v) = self.agent_rear_v(l);
            Lead {
                gap_m: rear - s_front,
                v_mps: v,
            }
        })
    }

    /// MOBIL for every vehicle that may change now, in id order; a change begun is visible to
    /// the decisions after it.
    fn decide_lane_changes(&mut self) {
        if self.lanes.len() < 2 {
            return;
        }
        self.mirror_lane_positions();
        for i in 0..self.vehicles.len() {
            let v = &self.vehicles[i];
            if v.scripted.is_some() || v.lane_change.is_some() || v.cooldown_s > 0.0 {
                continue;
            }
            if let Some(target) = self.choose_lane_change(i) {
                self.begin_lane_change(i, target);
            }
        }
    }

    /// Fills `lane_s` from `lanes` (positions do not change while lane changes are decided;
    /// [`Self::begin_lane_change`] keeps both in step).
    /// Also fills `lane_hint` by one merge sweep per pair of neighbouring lanes.
    // Out of line (see `Self::compute_accelerations`).
    #[inline(never)]
    fn mirror_lane_positions(&mut self) {
        let vs = &self.vehicles;
        self.lane_s.resize_with(self.lanes.len(), Vec::new);
        self.lane_hint.clear();
        self.lane_hint.resize(vs.len(), [0; 3]);
        // Both cut to one length: one bounds check serves both.
        let (vs, hints) = (&vs[..], &mut self.lane_hint[..vs.len()]);
        for (keys, list) in self.lane_s.iter_mut().zip(&self.lanes) {
            keys.clear();
            keys.extend(list.iter().map(|&j| vs[j as usize].s_m));
            // Own lane: the entry's index (its split but for equal keys before it).
            for (k, &j) in list.iter().enumerate() {
                hints[j as usize][1] = k as u32;
            }
        }
        // Each pair of neighbouring lanes: one merge sweep gives both lanes' hints.
        for lane in 1..self.lanes.len() {
            merge_hints(
                &mut self.lane_hint,
                (&self.lanes[lane - 1], &self.lane_s[lane - 1]),
                (&self.lanes[lane], &self.lane_s[lane]),
            );
        }
    }

    /// The best lane change for vehicle `i` now, if any is safe and worthwhile (or mandatory).
    fn choose_lane_change(&self, i: usize) -> Option<u8> {
        self.choose_lane_change_with::<true>(i)
    }

    /// [`Self::choose_lane_change`]; `SHORTCUTS` false: the full computation, every direction
    /// evaluated to the end without the early rejections of `prune.rs` (the reference the
    /// shortcuts are tested against: they must give the same answer).
    fn choose_lane_change_with<const SHORTCUTS: bool>(&self, i: usize) -> Option<u8> {
        let v = &self.vehicles[i];
        let lane = v.lane;
        // The own lane's stretch is looked up (a binary search) only once a direction is
        // taken (below): it is there only to end the decision when the lane does not exist at
        // the vehicle, and a stretch making the change mandatory is found without a search.
        let drop_here = self.route.drop_stretch_within(
            lane,
            v.s_m,
            self.params.mandatory_lane_change_distance_m,
        );
        let mandatory = drop_here.is_some();
        let v0 = self.v0[i];
        let hint = self.lane_hint[i];
        let d = Decision {
            drop_here,
            mandatory,
            v0,
            own_now: self.acc[i],
            hint,
            bias: self.keep_right_bias_mps2(v),
        };
        // Right, then left; written out (not a loop) so that each direction is compiled with
        // its own constant, which cost fewer instructions than the loop (callgrind).
        let right = self.scored_direction::<SHORTCUTS>(i, &d, Direction::Right);
        let left = self.scored_direction::<SHORTCUTS>(i, &d, Direction::Left);
        // No stretch of the own lane at the vehicle: no change (the directions' answers do not
        // depend on the stretch but through `mandatory`, false then: no stretch contains `s`).
        if (right.is_some() || left.is_some())
            && !mandatory
            && self.map.lane_interval_at(lane, v.s_m).is_none()
        {
            return None;
        }
        match (right, left) {
            (Some((_, sr)), Some((t, sl))) if sl > sr => Some(t),
            (Some((t, _)), _) => Some(t),
            (None, left) => left.map(|(t, _)| t),
        }
    }

    /// The target lane and score of vehicle `i`'s change in `dir`, if it is taken
    /// ([`Self::lane_change_candidate`], then [`Self::lane_change_score`]).
    #[inline(always)]
    fn scored_direction<const SHORTCUTS: bool>(
        &self,
        i: usize,
        d: &Decision<'_>,
        dir: Direction,
    ) -> Option<(u8, f64)> {
        let c = self.lane_change_candidate::<SHORTCUTS>(i, d, dir)?;
        let sc = self.lane_change_score::<SHORTCUTS>(i, d, dir, &c)?;
        Some((c.target, sc))
    }

    /// The change of vehicle `i` in `dir` up to the own acceleration behind the target lane's
    /// leader, or `None` when it is surely not taken: no room, (`SHORTCUTS`) an early
    /// rejection of `prune.rs`, or no lane there (tested last: the lookup costs most) — nearly every direction ends here (Map A heavy: about
    /// 1 in 10 goes on to [`Self::lane_change_score`]).
    #[inline(always)]
    fn lane_change_candidate<const SHORTCUTS: bool>(
        &self,
        i: usize,
        d: &Decision<'_>,
        dir: Direction,
    ) -> Option<Candidate<'_>> {
        let v = &self.vehicles[i];
        let lane = v.lane;
        let target = match dir {
            Direction::Right if lane > 0 => lane - 1,
            Direction::Left if (lane as usize) + 1 < self.lanes.len() => lane + 1,
            _ => return None,
        };
        // Work skipped, decisions unchanged: see `prune.rs`. To the left only: to the right
        // the keep-right bias lifts the bound above zero (Map A heavy: it rejected none of
        // 813 632 directions to the right in 1600 steps, and rejects only, so dropping it
        // there changes no decision).
        if SHORTCUTS
            && dir == Direction::Left
            && !d.mandatory
            && self.surely_no_incentive(
                i,
                dir,
                self.free_accel_bound(v, d.v0),
                OldFollowerBound::Absent,
                d.bias,
            )
        {
            return None;
        }
        let slot = if target < lane { 0 } else { 2 };
        let (new_leader, target_split) = self.leader(target, v.s_m, i, d.hint[slot]);
        let lead_after = self.lead_for(new_leader, v.s_m);
        if lead_after.is_some_and(|l| l.gap_m <= 0.0) {
            return None;
        }
        // `accel_in_lane_with_signal` in its two halves: behind the leader, then the lane's
        // end and the signal.
        let (v0_target, own_behind_leader) = self.accel_behind_leader(v, d.v0, target, lead_after);
        // Unsafe for the vehicle itself (the first test of `surely_rejected_after`, repeated
        // there): rejected before the own lane's follower is searched.
        if SHORTCUTS && own_behind_leader < -self.params.mobil.safe_decel_mps2 {
            return None;
        }
        // The own lane's follower weighs only in a change to the right (the old follower; its
        // leader there, only once such a change gets to `lane_change_score`).
        let (old_follower, old_bound) = match dir {
            Direction::Right => {
                let o = self.follower(v.lane, v.s_m, i, d.hint[1]);
                let bound = if d.mandatory {
                    OldFollowerBound::Unbounded // not read: no discretionary change
                } else {
                    self.old_follower_bound(o)
                };
                (o, bound)
            }
            Direction::Left => (None, OldFollowerBound::Absent),
        };
        // Work skipped, decisions unchanged (`prune.rs`, `surely_rejected_after`): unsafe for
        // the vehicle itself, or no incentive whatever the followers do, with the leader alone
        // (an upper bound of the own acceleration).
        if SHORTCUTS
            && self.surely_rejected_after(
                &d.accels(own_behind_leader),
                dir,
                old_bound,
                d.bias,
                d.mandatory,
            )
        {
            return None;
        }
        // The target lane's stretch (a binary search) only for the few directions left: each
        // test above and this one only rejects, so their order never changes the answer.
        let tiv = self.open_target_stretch(v, target, d.drop_here)?;
        Some(Candidate {
            target,
            tiv,
            target_split,
            v0_target,
            own_behind_leader,
            old_follower,
            old_bound,
        })
    }

    /// MOBIL's score of candidate `c` (the change of vehicle `i` in `dir`): the own
    /// acceleration with the target lane's end and the signal, the followers' accelerations,
    /// safety and incentive; `None` if the change is not taken. Always inlined: with the two
    /// directions written out it costs fewer instructions than the call (callgrind; out of
    /// line it was cheaper while the directions were a loop).
    #[inline(always)]
    fn lane_change_score<const SHORTCUTS: bool>(
        &self,
        i: usize,
        d: &Decision<'_>,
        dir: Direction,
        c: &Candidate<'_>,
    ) -> Option<f64> {
        let v = &self.vehicles[i];
        let p = &self.params;
        let mut acc = d.accels(self.with_obstacles(
            v,
            c.v0_target,
            Some(c.tiv),
            self.signal_lead[i],
            c.own_behind_leader,
        ));
        // Work skipped, decisions unchanged (`prune.rs`, `surely_rejected_after`), now with
        // the obstacles.
        if SHORTCUTS && self.surely_rejected_after(&acc, dir, c.old_bound, d.bias, d.mandatory) {
            return None;
        }
        if let Some(f) = self.follower_at_split(c.target, v.s_m, i, c.target_split) {
            let gap = v.rear_m() - self.agent_s(f);
            if gap <= 0.0 {
                return None;
            }
            acc.new_follower_now = self.agent_acc_now(f);
            acc.new_follower_after = acc.new_follower_now.min(self.agent_acc_behind(
                f,
                c.target,
                Some(Lead {
                    gap_m: gap,
                    v_mps: v.v_mps,
                }),
            ));
        }
        // Only a change to the right weighs the old follower (`mobil::incentive`).
        if let Some(o) = c.old_follower.filter(|_| dir == Direction::Right) {
            acc.old_follower_now = self.agent_acc_now(o);
            let old_leader = self.neighbours(v.lane, v.s_m, i, d.hint[1]).0;
            acc.old_follower_after =
                self.agent_acc_behind(o, v.lane, self.lead_for(old_leader, self.agent_s(o)));
        }
        if d.mandatory {
            mobil::is_safe(&p.mobil, &acc)
                .then_some(1.0e3 + mobil::incentive(&p.mobil, &acc, dir, 0.0))
        } else {
            let inc = mobil::incentive(&p.mobil, &acc, dir, d.bias);
            (mobil::is_safe(&p.mobil, &acc) && inc > 0.0).then_some(inc)
        }
    }

    /// The keep-right bias \[m/s²\] of `v`'s driver (trucks have their own).
    pub(super) fn keep_right_bias_mps2(&self, v: &Vehicle) -> f64 {
        let p = &self.params;
        if v.kind == crate::map::VehicleKind::Truck {
            p.truck_keep_right_bias_mps2
        } else {
            p.mobil.keep_right_bias_mps2
        }
    }

    /// The stretch of `target` into which `v` may change now, if any: trucks keep to their
    /// lanes (unless the change is mandatory: `drop_here`, the own lane's stretch that drops
    /// soon, is some); the target lane must exist alongside the whole vehicle and not drop
    /// soon; a mandatory change must lead to a lane that goes on beyond `drop_here`.
    #[inline(always)]
    pub(super) fn open_target_stretch(
        &self,
        v: &Vehicle,
        target: u8,
        drop_here: Option<&LaneInterval>,
    ) -> Option<&LaneInterval> {
        let p = &self.params;
        let mandatory = drop_here.is_some();
        if !mandatory && v.kind == crate::map::VehicleKind::Truck && target > p.truck_max_lane {
            return None;
        }
        let tiv = self.map.lane_interval_at(target, v.s_m)?;
        if tiv.start_m > v.rear_m()
            || (tiv.end == LaneEnd::Drop && tiv.end_m - v.s_m < p.mandatory_lane_change_distance_m)
        {
            return None;
        }
        if drop_here.is_some_and(|here| tiv.end_m <= here.end_m) {
            return None;
        }
        Some(tiv)
    }

    fn begin_lane_change(&mut self, i: usize, target: u8) {
        let s = self.vehicles[i].s_m;
        let v = &mut self.vehicles[i];
        v.lane_change = Some(LaneChange {
            from: v.lane,
            to: target,
            elapsed_s: 0.0,
        });
        v.lane = target;
        let keys = &mut self.lane_s[target as usize];
        let pos = keys.partition_point(|&x| x <= s);
        keys.insert(pos, s);
        self.lanes[target as usize].insert(pos, i as u32);
        self.stats.lane_changes += 1;
    }

    /// Ballistic update with the step's acceleration; speed never negative.
    // Out of line (see `Self::compute_accelerations`).
    #[inline(never)]
    fn integrate(&mut self, dt: f64) {
        if let Some(noise) = self.preset.driver_noise {
            self.integrate_noisy(dt, &noise);
            return;
        }
        for (v, &a) in self.vehicles.iter_mut().zip(&self.acc) {
            let a = if a.is_finite() { a } else { 0.0 };
            integrate_one(v, a, dt);
            v.cooldown_s -= dt;
        }
        self.stats.vehicle_updates += self.vehicles.len() as u64;
    }

    /// As [`Self::integrate`], with each background driver's noise perturbation advanced and
    /// added to its acceleration (`crate::traffic::noise`), in id order.
    fn integrate_noisy(&mut self, dt: f64, noise: &crate::traffic::DriverNoiseParams) {
        let max_decel = self.params.max_decel_mps2;
        for (v, &a) in self.vehicles.iter_mut().zip(&self.acc) {
            let mut a = if a.is_finite() { a } else { 0.0 };
            if v.scripted.is_none() {
                let xi = self.noise_rng.standard_normal();
                v.noise_mps2 = crate::traffic::noise::ou_step(noise, v.noise_mps2, dt, xi);
                a = (a + v.noise_mps2).max(-max_decel);
            }
            integrate_one(v, a, dt);
            v.cooldown_s -= dt;
        }
        self.stats.vehicle_updates += self.vehicles.len() as u64;
    }

    /// Restores the per-lane order after integration (insertion sort: O(n) when nearly sorted).
    // Out of line (see `Self::compute_accelerations`).
    #[inline(never)]
    fn sort_lanes(&mut self) {
        let vs = &self.vehicles;
        for list in &mut self.lanes {
            // `prev`: the position of `list[a - 1]`, so that an entry already in order (nearly
            // all) costs one position read.
            let mut prev = list.first().map_or(0.0, |&j| vs[j as usize].s_m);
            for a in 1..list.len() {
                let s = vs[list[a] as usize].s_m;
                let out_of_order = prev > s; // as the swap test below (false with a NaN)
                if !out_of_order {
                    prev = s;
                    continue;
                }
                let mut b = a;
                while b > 0 && vs[list[b - 1] as usize].s_m > vs[list[b] as usize].s_m {
                    list.swap(b - 1, b);
                    b -= 1;
                }
                prev = vs[list[a] as usize].s_m;
            }
        }
    }

    /// Lane changes progress; a finished one leaves the origin lane's list.
    fn advance_lane_changes(&mut self, dt: f64) {
        let duration = self.params.lane_change_duration_s;
        let cooldown = self.params.lane_change_cooldown_s;
        for i in 0..self.vehicles.len() {
            let Some(lc) = self.vehicles[i].lane_change.as_mut() else {
                continue;
            };
            lc.elapsed_s += dt;
            if lc.elapsed_s >= duration {
                let from = lc.from;
                self.vehicles[i].lane_change = None;
                self.vehicles[i].cooldown_s = cooldown;
                let list = &mut self.lanes[from as usize];
                if let Some(pos) = list.iter().position(|&j| j as usize == i) {
                    list.remove(pos);
                }
            }
        }
    }
}

/// What the directions of one lane-change decision share (vehicle `i` of
/// `World::choose_lane_change_with`).
struct Decision<'m> {
    /// The own lane's stretch at the vehicle if it drops soon (the mandatory lane-change
    /// distance, `RouteIndex::drop_stretch_within`), else `None`.
    drop_here: Option<&'m LaneInterval>,
    /// `drop_here` is some: the change is mandatory.
    mandatory: bool,
    /// Desired speed [m/s].
    v0: f64,
    /// Acceleration now [m/s²].
    own_now: f64,
    /// Search hints (`World::lane_hint`).
    hint: [u32; 3],
    /// Keep-right bias [m/s²].
    bias: f64,
}

impl Decision<'_> {
    /// The accelerations of a change with the own one after it `own_after_mps2`, the followers'
    /// not yet known.
    fn accels(&self, own_after_mps2: f64) -> LaneChangeAccels {
        LaneChangeAccels {
            own_now: self.own_now,
            own_after: own_after_mps2,
            ..Default::default()
        }
    }
}

/// A direction of a decision that survives the tests before the obstacles and followers.
struct Candidate<'m> {
    /// The target lane.
    target: u8,
    /// Its stretch at the vehicle.
    tiv: &'m LaneInterval,
    /// Where the vehicle's position splits the target lane (`World::leader`): its follower
    /// (the new follower) is found only in `World::lane_change_score`.
    target_split: usize,
    /// Desired speed in the target lane [m/s].
    v0_target: f64,
    /// Own acceleration behind the target lane's leader alone [m/s²].
    own_behind_leader: f64,
    /// The own lane's follower (the old follower; searched only for a change to the right).
    old_follower: Option<Agent>,
    /// The old follower's bound for the early rejections (`Absent` to the left).
    old_bound: OldFollowerBound,
}

/// For two neighbouring lanes (`lower` = lane l, `upper` = lane l + 1; each its entries and
/// their ascending positions), by one merge sweep of both: `hints[j][2]` for each entry `j` of
/// the lower lane = where its position falls in the upper lane's, `hints[j][0]` for each entry
/// of the upper lane = where its position falls in the lower lane's (`partition_point(x < s)`;
/// on equal positions the upper lane's entry is taken first, so its hint is exact and the
/// lower lane's entry at the same position, in practice the same vehicle changing lanes, which
/// reads no hint this step, gets one past it). Only starting guesses: any value gives the same
/// answers (`partition_point_from`).
fn merge_hints(hints: &mut [[u32; 3]], lower: (&[u32], &[f64]), upper: (&[u32], &[f64])) {
    let ((la, a), (lb, b)) = (lower, upper);
    let (na, nb) = (a.len().min(la.len()), b.len().min(lb.len()));
    let (mut i, mut q) = (0, 0);
    while i < na && q < nb {
        if b[q] <= a[i] {
            hints[lb[q] as usize][0] = i as u32;
            q += 1;
        } else {
            hints[la[i] as usize][2] = q as u32;
            i += 1;
        }
    }
    for &j in &la[i..na] {
        hints[j as usize][2] = nb as u32;
    }
    for &j in &lb[q..nb] {
        hints[j as usize][0] = na as u32;
    }
}

/// One ballistic step for a vehicle with acceleration `a` over `dt`; stops at v = 0.
pub(super) fn integrate_one(v: &mut Vehicle, a: f64, dt: f64) {
    v.prev_s_m = v.s_m;
    let v_new = v.v_mps + a * dt;
    if v_new < 0.0 {
        // Comes to rest within the step.
        v.s_m += if a < 0.0 {
            -v.v_mps * v.v_mps / (2.0 * a)
        } else {
            0.0
        };
        v.a_mps2 = -v.v_mps / dt;
        v.v_mps = 0.0;
    } else {
        v.s_m += v.v_mps * dt + 0.5 * a * dt * dt;
        v.v_mps = v_new;
        v.a_mps2 = a;
    }
}

/// The first entry of `list` other than `skip` (a vehicle is listed at most once in a lane, so
/// the first or the second entry): `list.iter().find(|&&j| j != skip)`.
fn first_other(list: &[u32], skip: usize) -> Option<usize> {
    match list {
        [j, ..] if *j as usize != skip => Some(*j as usize),
        [_, j, ..] => Some(*j as usize),
        _ => None,
    }
}

/// The last entry of `list` other than `skip` (the last or the one before it, as in
/// [`first_other`]): `list.iter().rev().find(|&&j| j != skip)`.
fn first_other_rev(list: &[u32], skip: usize) -> Option<usize> {
    match list {
        [.., j] if *j as usize != skip => Some(*j as usize),
        [.., j, _] => Some(*j as usize),
        _ => None,
    }
}

/// `keys.partition_point(|&x| x < s)` for sorted `keys`, tried first at `hint` and the few
/// indices after it (lane changes begun earlier in the step only move the split up), then by
/// binary search: the split of a sorted slice is unique, so the answer never depends on `hint`.
/// Always inlined (the hint's test in line, fewer instructions than the call, callgrind).
#[inline(always)]
pub(crate) fn partition_point_from(keys: &[f64], s: f64, hint: usize) -> usize {
    let n = keys.len();
    let mut h = hint.min(n);
    if h == 0 || keys[h - 1] < s {
        for _ in 0..4 {
            if h == n || keys[h] >= s {
                return h;
            }
            h += 1;
        }
    }
    keys.partition_point(|&x| x < s)
}

#[cfg(test)]
mod tests {
    use super::{first_other, first_other_rev, merge_hints, partition_point_from};
    use crate::{Ego, Map, TrafficPresets, World};
    use std::path::{Path, PathBuf};

    /// `merge_hints` gives each entry its split in the neighbouring lane, exactly but for a
    /// vehicle listed in both lanes (changing lanes; it reads no hint) in the lower one.
    #[test]
    fn merge_hints_are_the_splits() {
        let (a, b) = ([1.0, 3.0, 5.0, 9.0], [0.5, 2.0, 5.0, 6.0, 7.0, 11.0]);
        // Vehicle 2 is in both lanes at 5.0.
        let (la, lb) = ([0u32, 1, 2, 3], [4u32, 5, 2, 6, 7, 8]);
        let mut hints = vec![[99u32; 3]; 9];
        merge_hints(&mut hints, (&la, &a), (&lb, &b));
        for (k, &j) in lb.iter().enumerate() {
            let split = a.partition_point(|&x| x < b[k]);
            assert_eq!(hints[j as usize][0] as usize, split, "upper entry {k}");
        }
        for (k, &j) in la.iter().enumerate().filter(|&(_, &j)| j != 2) {
            let split = b.partition_point(|&x| x < a[k]);
            assert_eq!(hints[j as usize][2] as usize, split, "lower entry {k}");
        }
        assert_eq!(
            hints[2][2], 3,
            "the vehicle in both lanes: one past its split"
        );
    }

    /// The shipped maps of `dir` (`*.toml` but `traffic.toml`), sorted.
    fn maps_in(dir: &Path) -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .filter(|p| p.file_name().is_some_and(|n| n != "traffic.toml"))
            .collect();
        v.sort();
        v
    }

    /// `RouteIndex::drop_stretch_within` (the mandatory test of a decision without the own
    /// lane's search) gives the stretch that `Map::lane_interval_at` and the drop test give,
    /// on every shipped map, for every lane (and one past the last), at every stretch's ends,
    /// at the mandatory distance before each end, one ulp either side of each, on a 3.7 m grid
    /// and at NaN and ±∞.
    #[test]
    fn drop_stretch_equals_the_searched_stretch() {
        use crate::map::LaneEnd;
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps");
        let d = crate::TrafficParams::default().mandatory_lane_change_distance_m;
        let mut mandatory = 0;
        // No shipped map drops a lane: one that drops lanes after long and short stretches.
        let mut seg = String::new();
        for (length_m, lanes) in [(500.0, 3), (400.0, 2), (230.7, 3), (1250.0, 1), (80.0, 3)] {
            seg += &format!(
                "[[segment]]\nkind = \"highway\"\nlength_m = {length_m}\nlanes = {lanes}\n\
                 speed_limit_kmh = 100\n"
            );
        }
        let drops = format!("name = \"drops\"\n[ego]\nstart_s_m = 0\n{seg}");
        let drops = Map::from_toml_str(&drops, "drops.toml").unwrap();
        let shipped = maps_in(&root)
            .into_iter()
            .chain(maps_in(&root.join("disturbed")));
        let maps = shipped.map(|p| (p.display().to_string(), Map::load(&p).unwrap()));
        for (path, map) in maps.chain([("drops.toml".to_string(), drops)]) {
            let route = super::super::route_index::RouteIndex::new(&map);
            let lanes = map.lane_intervals.len() as u8;
            let end = map.segments.last().unwrap().end_m;
            let mut probes = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
            probes.extend((0..=(end / 3.7) as usize + 2).map(|k| k as f64 * 3.7 - 3.7));
            for iv in map.lane_intervals.iter().flatten() {
                for x in [iv.start_m, iv.end_m, iv.end_m - d] {
                    probes.extend([x, x.next_down(), x.next_up()]);
                }
            }
            for lane in 0..=lanes {
                for &s in &probes {
                    let want = map
                        .lane_interval_at(lane, s)
                        .filter(|iv| iv.end == LaneEnd::Drop && iv.end_m - s < d);
                    let got = route.drop_stretch_within(lane, s, d);
                    assert_eq!(got, want, "{path} lane {lane} s {s}");
                    mandatory += usize::from(got.is_some());
                }
            }
        }
        assert!(
            mandatory > 100,
            "too few positions in a mandatory zone: {mandatory}"
        );
    }

    /// `World::decide_lane_changes` of the step about to be taken, on a copy of `w`, with each
    /// decision made both with the early rejections (`prune.rs`) and by the full computation:
    /// they must agree. Returns (decisions, changes chosen).
    fn check_decisions(w: &World, ego: Option<&Ego>, dt_s: f64) -> (usize, usize) {
        let mut w = w.clone();
        w.ego = ego.copied();
        w.follow_ego(dt_s);
        w.update_scripts(dt_s);
        w.compute_accelerations();
        if w.lanes.len() < 2 {
            return (0, 0);
        }
        w.mirror_lane_positions();
        let (mut decisions, mut changes) = (0, 0);
        for i in 0..w.vehicles.len() {
            let v = &w.vehicles[i];
            if v.scripted.is_some() || v.lane_change.is_some() || v.cooldown_s > 0.0 {
                continue;
            }
            let (lane, s) = (v.lane, v.s_m);
            let hint = w.lane_hint[i][1];
            assert_eq!(
                w.follower(lane, s, i, hint),
                w.neighbours(lane, s, i, hint).1
            );
            let fast = w.choose_lane_change_with::<true>(i);
            let full = w.choose_lane_change_with::<false>(i);
            assert_eq!(fast, full, "vehicle {i} at t = {} s", w.t_s);
            decisions += 1;
            if let Some(target) = full {
                changes += 1;
                w.begin_lane_change(i, target);
            }
        }
        (decisions, changes)
    }

    /// The early rejections of a lane change (`prune.rs`: the bounds before the target lane is
    /// searched, the own acceleration behind the target lane's leader alone, then with the
    /// obstacles) give the full computation's decision for every vehicle, every 5th step of
    /// 400 on every shipped and disturbed map × dense presets (noise, trucks, ramps, lane
    /// slowdowns, scripted disturbances), with a synthetic ego among the traffic.
    #[test]
    fn shortcuts_give_the_full_decision() {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../maps");
        let presets = TrafficPresets::load(root.join("traffic.toml")).unwrap();
        let mut maps = maps_in(&root);
        maps.extend(maps_in(&root.join("disturbed")));
        let (mut decisions, mut changes) = (0, 0);
        for path in &maps {
            let map = Map::load(path).unwrap();
            for preset in ["heavy", "heavy_disturbed", "stop_and_go"] {
                let preset = presets.get(preset).unwrap();
                let mut w = World::new(&map, &preset, 3);
                let mut ego = Ego {
                    s_m: map.ego_start.s_m,
                    v_mps: map.ego_start.speed_mps,
                    a_mps2: 0.0,
                    lane: map.ego_start.lane,
                    target_lane: None,
                    length_m: 4.9,
                    width_m: 1.84,
                };
                for k in 0..400 {
                    if k % 5 == 0 {
                        let (d, c) = check_decisions(&w, Some(&ego), 0.1);
                        decisions += d;
                        changes += c;
                    }
                    w.step(0.1, Some(&ego)).unwrap();
                    ego.v_mps = 0.8 * map.road_at(ego.s_m).speed_limit_mps;
                    ego.s_m = (ego.s_m + ego.v_mps * 0.1).min(map.length_m() - 0.01);
                    if !map.lane_exists(ego.lane, ego.s_m) {
                        ego.lane = 0;
                    }
                }
            }
        }
        // Not vacuous: many decisions, and changes both taken and not.
        assert!(decisions > 10_000, "{decisions} decisions");
        assert!(
            changes > 100 && changes < decisions,
            "{changes} of {decisions}"
        );
    }

    /// On lists without repeated entries (a vehicle is listed at most once in a lane), the
    /// two-entry lookups give the answers of the iterator searches, for every `skip`.
    #[test]
    fn first_other_equals_the_search_on_lists_without_repeats() {
        for len in 0..6u32 {
            let list: Vec<u32> = (0..len).map(|k| (k * 7 + 3) % 11).collect();
            for skip in 0..12usize {
                let want = list.iter().map(|&j| j as usize).find(|&j| j != skip);
                let want_rev = list.iter().rev().map(|&j| j as usize).find(|&j| j != skip);
                assert_eq!(first_other(&list, skip), want, "{list:?} {skip}");
                assert_eq!(first_other_rev(&list, skip), want_rev, "{list:?} {skip}");
            }
        }
    }

    #[test]
    fn partition_from_any_hint_equals_the_binary_search() {
        // Sorted keys with ties (positions on a 0.5 m grid), every split value and every hint.
        let mut x = 0x2545_f491_4f6c_dd1d_u64;
        for len in 0..40 {
            let mut keys: Vec<f64> = (0..len)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    (x % 30) as f64 * 0.5
                })
                .collect();
            keys.sort_by(f64::total_cmp);
            for s2 in -1..32 {
                let s = s2 as f64 * 0.5;
                let want = keys.partition_point(|&k| k < s);
                for hint in 0..len + 3 {
                    assert_eq!(
                        partition_point_from(&keys, s, hint),
                        want,
                        "{keys:?} {s} {hint}"
                    );
                }
            }
        }
    }
}
