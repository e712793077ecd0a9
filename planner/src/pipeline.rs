//! One planner tick, shared by MultiCruise and the lane-following baseline; they differ only in
//! which lanes are evaluated and whether discretionary changes are allowed.
//!
//! 1. advance the lane-change state machine to the observation's time;
//! 2. Eco-Cruise: the velocity-keeping family once, then per evaluated lane its leads
//!    (lead vehicle, red stop line) → Γ;
//! 3. during the first half of a change: re-run the space checker, abort if it fails;
//!    when idle: lane selection (Algorithm 1 or the mandatory branch), space checker, start;
//! 4. the command: the best candidate of the current lane, or — while the ego straddles two
//!    lanes (changing, aborting, or on the tick a change completes) — of the corridor made of
//!    both lanes' leads, the origin lane's only until the ego has cleared that lane
//!    (`lane_change.origin_clear_fraction`); the emergency fallback if nothing is feasible.

use crate::acc::{self, AccLead};
use crate::cost::free_cruise_g;
use crate::decision::{
    CandidateSummary, Decision, DecisionReason, Explanation, LaneEvaluation, LanePolicy, Protocol,
    SpeedControl,
};
use crate::eco_cruise::{CandidateId, CruiseContext, LanePlan, VelocityKeepingSet};
use crate::feasibility::{LeadPrediction, RoadTable};
use crate::fuel_table::FuelTable;
use crate::lane_change::{LaneChangeEvent, LaneChangeMachine, LaneChangeState};
use crate::lane_selection::{
    LaneIntent, LaneOption, discretionary_allowed, discretionary_on_road, keep_right_adjustment_g,
    select_discretionary, select_mandatory,
};
use crate::mandatory::{MandatoryYield, mandatory_yield, stop_point};
use crate::observation::{LaneRole, Observation};
use crate::params::{ParamsError, PlannerParams};
use crate::penalty::lane_change_penalty_g;
use crate::space_checker::{SpaceCheckFailure, check_space};

/// Parameters, fuel table and the only state a planner carries: the lane-change machine
/// (which also holds the time of the last change, for `t_Δ`). The road table and the
/// candidate set are buffers reused from tick to tick (their contents never carry over);
/// the winners of the last tick are hints that only save work
/// ([`CruiseContext::plan_warm`]: the decisions are the same bit for bit without them).
#[derive(Debug, Clone)]
pub(crate) struct PlannerCore {
    protocol: Protocol,
    params: PlannerParams,
    table: FuelTable,
    machine: LaneChangeMachine,
    road: RoadTable,
    vk: VelocityKeepingSet,
    /// The family member that won each plan of the last tick, by [`PlanSlot`].
    hints: [Option<CandidateId>; PlanSlot::COUNT],
}

/// The plans of a tick, each warm-started from the winner of the same plan in the last tick.
#[derive(Debug, Clone, Copy)]
enum PlanSlot {
    Right,
    Current,
    Left,
    /// The command's plan when it is not the current lane's (the corridor while straddling).
    Command,
}

impl PlanSlot {
    const COUNT: usize = 4;

    fn of(role: LaneRole) -> Self {
        match role {
            LaneRole::Right => Self::Right,
            LaneRole::Current => Self::Current,
            LaneRole::Left => Self::Left,
        }
    }
}

/// [`CruiseContext::plan_warm`] from the hint of `slot`, which then becomes this plan's winner.
fn plan_slot(
    ctx: &CruiseContext<'_>,
    vk: &mut VelocityKeepingSet,
    hints: &mut [Option<CandidateId>; PlanSlot::COUNT],
    slot: PlanSlot,
    leads: &[LeadPrediction],
) -> LanePlan {
    let plan = ctx.plan_warm(vk, leads, hints[slot as usize]);
    hints[slot as usize] = plan.best.map(|b| b.id);
    plan
}

impl PlannerCore {
    pub(crate) fn new(
        protocol: Protocol,
        params: PlannerParams,
        table: FuelTable,
    ) -> Result<Self, ParamsError> {
        params.validate()?;
        params.acc.validate()?;
        let machine = LaneChangeMachine::new(params.lane_change.clone());
        Ok(Self {
            protocol,
            params,
            table,
            machine,
            road: RoadTable::default(),
            vk: VelocityKeepingSet::default(),
            hints: [None; PlanSlot::COUNT],
        })
    }

    pub(crate) fn protocol(&self) -> Protocol {
        self.protocol
    }

    pub(crate) fn params(&self) -> &PlannerParams {
        &self.params
    }

    pub(crate) fn machine(&self) -> &LaneChangeMachine {
        &self.machine
    }

    pub(crate) fn tick(&mut self, obs: &Observation) -> Decision {
        if let Err(e) = obs.validate() {
            return self.invalid(obs, e.to_string());
        }
        let p = &self.params;
        let mut events: Vec<LaneChangeEvent> = Vec::with_capacity(2);
        let completed = self.machine.advance(obs.time_s);
        events.extend(completed);

        let ctx = CruiseContext::with_road(p, &self.table, obs, std::mem::take(&mut self.road));
        // Eco-Cruise per evaluated lane: for lane selection (MultiCruise) or the command
        // (Eco-Cruise); the lane-following ACC needs neither.
        let roles: &[LaneRole] = match (self.protocol.lane_policy(), self.protocol.speed_control())
        {
            (LanePolicy::MultiCruise, _) => &[LaneRole::Right, LaneRole::Current, LaneRole::Left],
            (LanePolicy::StayInLane, SpeedControl::EcoCruise) => &[LaneRole::Current],
            (LanePolicy::StayInLane, SpeedControl::Acc) => &[],
        };
        let vk = &mut self.vk;
        let hints = &mut self.hints;
        if !roles.is_empty() || self.protocol.speed_control() == SpeedControl::EcoCruise {
            // The planner's set is only ever filled with the planner's table.
            ctx.velocity_keeping_into_same_table(vk);
        }
        let since = self.machine.since_last_change_s(obs.time_s);
        let free_cruise_g = free_cruise_g(
            &ctx.weights(),
            &self.table,
            ctx.speed_limit_here_mps(),
            p.horizon.horizon_s,
        );
        let penalty = lane_change_penalty_g(
            p.lane_selection.penalty_scale_g_s2_per_m,
            obs.ego.v_mps,
            since,
        );

        // A blocked mandatory change constrains the current lane (stop point, yield lead).
        let yielding = match (self.machine.state(), completed) {
            (LaneChangeState::Idle, Some(LaneChangeEvent::Completed { .. })) => None,
            (LaneChangeState::Idle, _) => blocked_mandatory(p, obs, &ctx),
            _ => None,
        };
        let current_leads = || {
            let mut leads = ctx.lane_leads(&obs.current_lane);
            if let Some(y) = &yielding {
                leads.extend(y.leads());
            }
            leads
        };

        // The adjacent lanes only where lane selection compares lanes, and only enterable
        // ones (unless every lane is to be explained): no decision looks at the other plans.
        let beside_compared = p.lane_selection.explain_unused_lanes
            || compares_lanes(self.protocol, p, obs, self.machine.state(), completed);
        let mut evaluated: Vec<(LaneOption, LanePlan)> = Vec::with_capacity(3);
        for &role in roles {
            if role != LaneRole::Current && !beside_compared {
                continue;
            }
            let Some(lane) = obs.lane_index(role) else {
                continue;
            };
            let Some(lane_obs) = obs.lane(lane) else {
                continue;
            };
            let current = role == LaneRole::Current;
            // A lane that may not be entered is never chosen (its cost is `None`): its plan
            // would only be explained.
            if !current && !lane_obs.enterable && !p.lane_selection.explain_unused_lanes {
                continue;
            }
            let slot = PlanSlot::of(role);
            let plan = if current {
                plan_slot(&ctx, vk, hints, slot, &current_leads())
            } else {
                plan_slot(&ctx, vk, hints, slot, &ctx.lane_leads(lane_obs))
            };
            let option = LaneOption {
                lane,
                role,
                enterable: current || lane_obs.enterable,
                gamma_g: plan.best.map(|b| b.cost.total_g),
                penalty_g: if current { 0.0 } else { penalty },
                keep_right_g: keep_right_adjustment_g(role, &p.lane_selection, free_cruise_g),
            };
            evaluated.push((option, plan));
        }

        // Abort check, or lane selection.
        let reason = match self.machine.state() {
            LaneChangeState::Changing {
                origin,
                target,
                progress,
                ..
            } => {
                if self.machine.in_abort_window() {
                    match check_target(p, obs, &ctx, target) {
                        Ok(()) => DecisionReason::LaneChangeInProgress { target, progress },
                        Err(failure) => {
                            events.extend(self.machine.abort(obs.time_s, failure));
                            DecisionReason::Aborting { origin }
                        }
                    }
                } else {
                    DecisionReason::LaneChangeInProgress { target, progress }
                }
            }
            LaneChangeState::Aborting { origin, .. } => DecisionReason::Aborting { origin },
            LaneChangeState::Idle => match completed {
                Some(LaneChangeEvent::Completed { target, .. }) => {
                    DecisionReason::LaneChangeCompleted { lane: target }
                }
                _ => select(
                    self.protocol,
                    p,
                    &mut self.machine,
                    obs,
                    &ctx,
                    &evaluated,
                    yielding.as_ref(),
                    &mut events,
                ),
            },
        };

        // While the ego straddles two lanes: the stop point of a due mandatory change out of
        // the lane it may still end up in (the origin until the abort window closes or after
        // an abort, the target once the change is bound to complete), so that neither an
        // abort nor a change still short of the boundary carries the ego past it.
        let straddle_stop = match (self.machine.state(), completed) {
            (LaneChangeState::Changing { origin, .. }, _) if self.machine.in_abort_window() => {
                mandatory_stop(p, obs, origin)
            }
            (LaneChangeState::Changing { target, .. }, _) => mandatory_stop(p, obs, target),
            (LaneChangeState::Aborting { origin, .. }, _) => mandatory_stop(p, obs, origin),
            (_, Some(LaneChangeEvent::Completed { target, .. })) => mandatory_stop(p, obs, target),
            _ => None,
        };

        // The command.
        let straddled = match (self.machine.state(), completed) {
            (LaneChangeState::Changing { origin, target, .. }, _)
            | (LaneChangeState::Aborting { origin, target, .. }, _)
            | (_, Some(LaneChangeEvent::Completed { origin, target, .. })) => {
                Some((origin, target))
            }
            _ => None,
        };
        if self.protocol.speed_control() == SpeedControl::Acc {
            let lanes: &[usize] = match straddled {
                Some((a, b)) => &[a, b],
                None => &[obs.ego.lane],
            };
            // A blocked mandatory change: the ACC also follows the stop point and yield lead.
            let extra: Vec<AccLead> = match (&yielding, straddled) {
                (Some(y), None) => y
                    .leads()
                    .map(|l| AccLead {
                        gap_m: l.gap0_m,
                        v_mps: l.v_mps,
                        a_mps2: l.a_mps2,
                    })
                    .collect(),
                (_, Some(_)) => straddle_stop
                    .iter()
                    .map(|l| AccLead {
                        gap_m: l.gap0_m,
                        v_mps: l.v_mps,
                        a_mps2: l.a_mps2,
                    })
                    .collect(),
                _ => Vec::new(),
            };
            let acc_cmd = acc_command(&p.acc, obs, lanes, &extra, ctx.speed_limit_here_mps());
            let reason = match reason {
                DecisionReason::LaneFollowing => DecisionReason::LaneFollowingAcc {
                    mode: acc_cmd.mode,
                    set_speed_mps: acc_cmd.set_speed_mps,
                    gap_m: acc_cmd.lead_gap_m,
                    desired_gap_m: acc_cmd.desired_gap_m,
                },
                other => other,
            };
            let lanes = lane_evaluations(&evaluated);
            let chosen_lane = self.chosen_lane(obs, completed);
            let speed_limit_mps = ctx.speed_limit_here_mps();
            let speed_cap_mps = ctx.speed_cap_here_mps();
            self.road = ctx.into_road();
            return Decision {
                time_s: obs.time_s,
                accel_cmd_mps2: acc_cmd.accel_cmd_mps2,
                fallback: acc_cmd.emergency,
                lane_change: self.machine.state(),
                events,
                explanation: Explanation {
                    protocol: self.protocol,
                    lanes,
                    chosen_lane,
                    reason_text: reason.to_string(),
                    reason,
                    since_last_change_s: since,
                    speed_limit_mps,
                    speed_cap_mps,
                    command_candidate: None,
                    acc: Some(acc_cmd),
                },
            };
        }
        let origin_cleared = self.machine.origin_cleared(
            obs.time_s,
            matches!(completed, Some(LaneChangeEvent::Completed { .. })),
        );
        let (plan, leads): (LanePlan, Vec<LeadPrediction>) = match straddled {
            Some((a, b)) => {
                let mut leads: Vec<LeadPrediction> = Vec::with_capacity(3);
                let corridor: &[usize] = if origin_cleared { &[b] } else { &[a, b] };
                for &lane in corridor {
                    if let Some(l) = obs.lane(lane).and_then(|l| l.lead) {
                        leads.push(LeadPrediction {
                            gap0_m: l.gap_m,
                            v_mps: l.v_mps,
                            a_mps2: l.a_mps2,
                            source: crate::feasibility::LeadSource::Vehicle,
                        });
                    }
                }
                leads.extend(ctx.stop_line());
                leads.extend(straddle_stop);
                (plan_slot(&ctx, vk, hints, PlanSlot::Command, &leads), leads)
            }
            None => {
                let leads = current_leads();
                match evaluated.iter().find(|(o, _)| o.role == LaneRole::Current) {
                    Some((_, plan)) => (*plan, leads),
                    None => (plan_slot(&ctx, vk, hints, PlanSlot::Command, &leads), leads),
                }
            }
        };
        let (accel_cmd_mps2, fallback) = match &plan.best {
            Some(b) => (b.accel_cmd_mps2, false),
            None => (ctx.fallback_accel_mps2(&leads), true),
        };

        let chosen_lane = self.chosen_lane(obs, completed);
        let lanes = lane_evaluations(&evaluated);
        let speed_limit_mps = ctx.speed_limit_here_mps();
        let speed_cap_mps = ctx.speed_cap_here_mps();
        self.road = ctx.into_road();
        Decision {
            time_s: obs.time_s,
            accel_cmd_mps2,
            fallback,
            lane_change: self.machine.state(),
            events,
            explanation: Explanation {
                protocol: self.protocol,
                lanes,
                chosen_lane,
                reason_text: reason.to_string(),
                reason,
                since_last_change_s: since,
                speed_limit_mps,
                speed_cap_mps,
                command_candidate: plan.best.as_ref().map(CandidateSummary::from),
                acc: None,
            },
        }
    }

    /// Answer to an invalid observation: brake at `|a_min|` (or hold a standstill), flagged as
    /// fallback, lane-change state unchanged.
    fn invalid(&self, obs: &Observation, message: String) -> Decision {
        let reason = DecisionReason::InvalidObservation { message };
        let standstill = obs.ego.v_mps.is_finite() && obs.ego.v_mps <= 0.0;
        Decision {
            time_s: obs.time_s,
            accel_cmd_mps2: if standstill {
                0.0
            } else {
                self.params.limits.accel_min_mps2
            },
            fallback: true,
            lane_change: self.machine.state(),
            events: Vec::new(),
            explanation: Explanation {
                protocol: self.protocol,
                lanes: Vec::new(),
                chosen_lane: obs.ego.lane,
                reason_text: reason.to_string(),
                reason,
                since_last_change_s: None,
                speed_limit_mps: f64::NAN,
                speed_cap_mps: f64::NAN,
                command_candidate: None,
                acc: None,
            },
        }
    }

    /// The lane the ego keeps or is heading to after this tick.
    fn chosen_lane(&self, obs: &Observation, completed: Option<LaneChangeEvent>) -> usize {
        match self.machine.state() {
            LaneChangeState::Changing { target, .. } => target,
            LaneChangeState::Aborting { origin, .. } => origin,
            LaneChangeState::Idle => match completed {
                Some(LaneChangeEvent::Completed { target, .. }) => target,
                _ => obs.ego.lane,
            },
        }
    }
}

/// Whether this tick's lane selection compares the lanes' costs: only MultiCruise's
/// discretionary branch (Algorithm 1) does, while idle and not on the tick a change completes,
/// above `D_Thr` and on a road where discretionary changes are on. Elsewhere the decision
/// depends on the current lane's plan alone (the mandatory branch follows the route, the abort
/// check and the space checker look at the observation), so the adjacent lanes need no plan.
fn compares_lanes(
    protocol: Protocol,
    p: &PlannerParams,
    obs: &Observation,
    state: LaneChangeState,
    completed: Option<LaneChangeEvent>,
) -> bool {
    protocol.lane_policy() == LanePolicy::MultiCruise
        && matches!(state, LaneChangeState::Idle)
        && !matches!(completed, Some(LaneChangeEvent::Completed { .. }))
        && discretionary_allowed(obs.navigation.as_ref(), &p.lane_selection)
        && discretionary_on_road(obs.road_kind, &p.lane_selection)
}

/// The explanation's per-lane figures.
fn lane_evaluations(evaluated: &[(LaneOption, LanePlan)]) -> Vec<LaneEvaluation> {
    evaluated
        .iter()
        .map(|(o, plan)| LaneEvaluation {
            lane: o.lane,
            role: o.role,
            enterable: o.enterable,
            gamma: plan.best.map(|b| b.cost),
            penalty_g: o.penalty_g,
            keep_right_g: o.keep_right_g,
            cost_g: o.cost_g(),
            candidates: plan.candidates,
            checked_candidates: plan.checked,
            best: plan.best.as_ref().map(CandidateSummary::from),
        })
        .collect()
}

/// The ACC command behind the leads of `lanes` (the ego's lane, or both lanes it straddles)
/// and the virtual leads `extra` (a blocked mandatory change), with the set speed
/// `set_speed_mps` and the driver's stop line.
fn acc_command(
    p: &acc::AccParams,
    obs: &Observation,
    lanes: &[usize],
    extra: &[AccLead],
    set_speed_mps: f64,
) -> acc::AccCommand {
    let leads: Vec<AccLead> = lanes
        .iter()
        .filter_map(|&lane| obs.lane(lane).and_then(|l| l.lead))
        .map(|l| AccLead {
            gap_m: l.gap_m,
            v_mps: l.v_mps,
            a_mps2: l.a_mps2,
        })
        .chain(extra.iter().copied())
        .collect();
    let v = obs.ego.v_mps;
    let stop_line = acc::stop_line_distance_m(p, &obs.signals, obs.ego.s_m, v);
    acc::command(p, v, set_speed_mps, &leads, stop_line)
}

/// The space check of a target lane (a lane not beside the ego is not enterable).
fn check_target(
    p: &PlannerParams,
    obs: &Observation,
    ctx: &CruiseContext<'_>,
    target: usize,
) -> Result<(), SpaceCheckFailure> {
    match obs.lane(target) {
        Some(l) => check_space(
            &obs.ego,
            l,
            ctx.speed_limit_here_mps(),
            &p.following,
            &p.space_checker,
        ),
        None => Err(SpaceCheckFailure::NotEnterable),
    }
}

/// While idle: the constraints of a mandatory change the space checker refuses now (`None` if
/// no mandatory change is due, it may start, or [`crate::params::MandatoryParams`] is off).
fn blocked_mandatory(
    p: &PlannerParams,
    obs: &Observation,
    ctx: &CruiseContext<'_>,
) -> Option<MandatoryYield> {
    let nav = obs.navigation.as_ref()?;
    if !p.mandatory.enabled || discretionary_allowed(Some(nav), &p.lane_selection) {
        return None;
    }
    let LaneIntent::Change { target, .. } = select_mandatory(obs.ego.lane, nav) else {
        return None;
    };
    let failure = check_target(p, obs, ctx, target).err()?;
    mandatory_yield(
        &obs.ego,
        nav,
        target,
        obs.lane(target),
        failure,
        &p.following,
        &p.mandatory,
    )
}

/// The virtual stop point of a due mandatory change out of `lane` (`None` when the route's
/// lane is `lane`, no mandatory change is due, or [`crate::params::MandatoryParams`] is off).
fn mandatory_stop(p: &PlannerParams, obs: &Observation, lane: usize) -> Option<LeadPrediction> {
    let nav = obs.navigation.as_ref()?;
    if !p.mandatory.enabled || discretionary_allowed(Some(nav), &p.lane_selection) {
        return None;
    }
    match select_mandatory(lane, nav) {
        LaneIntent::Change { .. } => Some(stop_point(lane, nav, &p.mandatory)),
        LaneIntent::Stay(_) => None,
    }
}

/// Lane selection while idle: Algorithm 1 (MultiCruise) or nothing (baseline) above `D_Thr`,
/// the mandatory branch below; then the space checker and the start.
#[allow(clippy::too_many_arguments)]
fn select(
    protocol: Protocol,
    p: &PlannerParams,
    machine: &mut LaneChangeMachine,
    obs: &Observation,
    ctx: &CruiseContext<'_>,
    evaluated: &[(LaneOption, LanePlan)],
    yielding: Option<&MandatoryYield>,
    events: &mut Vec<LaneChangeEvent>,
) -> DecisionReason {
    let intent = match obs.navigation.as_ref() {
        Some(nav) if !discretionary_allowed(Some(nav), &p.lane_selection) => {
            select_mandatory(obs.ego.lane, nav)
        }
        _ => match protocol.lane_policy() {
            LanePolicy::StayInLane => LaneIntent::Stay(DecisionReason::LaneFollowing),
            LanePolicy::MultiCruise if !discretionary_on_road(obs.road_kind, &p.lane_selection) => {
                LaneIntent::Stay(DecisionReason::NotOnHighway {
                    road_kind: obs.road_kind,
                })
            }
            LanePolicy::MultiCruise => {
                let options: Vec<LaneOption> = evaluated.iter().map(|(o, _)| *o).collect();
                match options.iter().find(|o| o.role == LaneRole::Current) {
                    Some(current) => select_discretionary(current, &options, &p.lane_selection),
                    None => LaneIntent::Stay(DecisionReason::NoFeasibleLane),
                }
            }
        },
    };
    match intent {
        LaneIntent::Stay(reason) => reason,
        LaneIntent::Change {
            target,
            mandatory,
            reason,
        } => match check_target(p, obs, ctx, target) {
            Ok(()) => {
                events.extend(machine.start(obs.time_s, obs.ego.lane, target, mandatory));
                reason
            }
            Err(failure) if mandatory => match (yielding, obs.navigation.as_ref()) {
                (Some(y), Some(nav)) => DecisionReason::MandatoryYield {
                    target,
                    failure,
                    distance_m: nav.distance_m,
                    stop_gap_m: y.stop.gap0_m,
                    yield_to_mps: y.blocker_v_mps,
                },
                _ => DecisionReason::MandatoryBlocked { target, failure },
            },
            Err(failure) => DecisionReason::SpaceCheckFailed { target, failure },
        },
    }
}
