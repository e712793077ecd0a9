//! What the planner returns every tick: the acceleration command, the lane-change state the
//! harness moves the ego by, and an explanation for logging (`/ego/plan`).

use crate::acc::{AccCommand, AccMode};
use crate::cost::CostBreakdown;
use crate::eco_cruise::{Candidate, CandidateKind};
use crate::lane_change::{LaneChangeEvent, LaneChangeState};
use crate::observation::{LaneRole, RoadKind};
use crate::space_checker::SpaceCheckFailure;
use serde::{Deserialize, Serialize};
use std::fmt;

/// How a protocol chooses lanes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LanePolicy {
    /// Eco-Lane Selection (Algorithm 1 of the paper) on the Eco-Cruise costs of the left,
    /// current and right lanes, mandatory changes for navigation.
    MultiCruise,
    /// The current lane only: mandatory changes for navigation, no discretionary ones.
    StayInLane,
}

/// How a protocol controls speed in its lane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpeedControl {
    /// Eco-Cruise: the fuel-optimal speed trajectory over the horizon, with road preview.
    EcoCruise,
    /// Production adaptive cruise control: constant time gap, 150 m radar, no preview, no
    /// fuel term ([`crate::acc`]).
    Acc,
}

/// Which planner produced a decision: a lane policy × a speed controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Protocol {
    /// Eco-Lane Selection over Eco-Cruise.
    #[serde(rename = "multicruise")]
    MultiCruise,
    /// The baseline: Eco-Cruise in the current lane, mandatory changes only.
    #[serde(rename = "lane-following")]
    LaneFollowing,
    /// Production ACC in the current lane, mandatory changes only.
    #[serde(rename = "lane-following-acc")]
    LaneFollowingAcc,
}

impl Protocol {
    /// Every protocol, in the order suites and reports list them.
    pub const ALL: [Protocol; 3] = [
        Protocol::MultiCruise,
        Protocol::LaneFollowing,
        Protocol::LaneFollowingAcc,
    ];

    /// The protocols a default suite runs: MultiCruise and its two baselines (Eco-Cruise and
    /// ACC in the lane).
    pub const DEFAULT_SUITE: [Protocol; 3] = [
        Protocol::MultiCruise,
        Protocol::LaneFollowing,
        Protocol::LaneFollowingAcc,
    ];

    /// The protocol of a lane policy and a speed controller, `None` for MultiCruise × ACC:
    /// that cell is not offered — the ACC keeps its speed while a mandatory change back to the
    /// exit lane is blocked (it does not seek a gap), so after overtaking it missed the exit on
    /// five of the six paper maps (A, C, D, E, F; measured with a trial wiring, not shipped).
    pub const fn new(lanes: LanePolicy, speed: SpeedControl) -> Option<Self> {
        match (lanes, speed) {
            (LanePolicy::MultiCruise, SpeedControl::EcoCruise) => Some(Protocol::MultiCruise),
            (LanePolicy::StayInLane, SpeedControl::EcoCruise) => Some(Protocol::LaneFollowing),
            (LanePolicy::StayInLane, SpeedControl::Acc) => Some(Protocol::LaneFollowingAcc),
            (LanePolicy::MultiCruise, SpeedControl::Acc) => None,
        }
    }

    /// Its lane policy.
    pub const fn lane_policy(self) -> LanePolicy {
        match self {
            Protocol::MultiCruise => LanePolicy::MultiCruise,
            Protocol::LaneFollowing | Protocol::LaneFollowingAcc => LanePolicy::StayInLane,
        }
    }

    /// Its speed controller.
    pub const fn speed_control(self) -> SpeedControl {
        match self {
            Protocol::MultiCruise | Protocol::LaneFollowing => SpeedControl::EcoCruise,
            Protocol::LaneFollowingAcc => SpeedControl::Acc,
        }
    }

    /// The name used on the command line, in file names, `summary.json` and `results.json`
    /// (the same as its serde name).
    pub const fn as_str(self) -> &'static str {
        match self {
            Protocol::MultiCruise => "multicruise",
            Protocol::LaneFollowing => "lane-following",
            Protocol::LaneFollowingAcc => "lane-following-acc",
        }
    }
}

impl fmt::Display for Protocol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Protocol {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|p| p.as_str() == s)
            .ok_or_else(|| {
                let names: Vec<_> = Self::ALL.iter().map(|p| p.as_str()).collect();
                format!(
                    "unknown protocol '{s}': expected one of {}",
                    names.join(", ")
                )
            })
    }
}

/// One tick's output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// Time of the observation this answers [s].
    pub time_s: f64,
    /// Longitudinal acceleration command, held until the next tick [m/s²]. Eco-Cruise: within
    /// `[a_min, a_max]` unless `fallback`, then within `[−fallback.max_decel, a_max]`. ACC:
    /// within `[−acc.decel_max, acc.accel_max]` unless `fallback` (an emergency), then within
    /// `[−acc.emergency_decel, acc.accel_max]`.
    pub accel_cmd_mps2: f64,
    /// True when no candidate was feasible and the emergency fallback (IDM braking) commanded,
    /// or, under ACC, when more than its normal deceleration was needed (emergency braking).
    pub fallback: bool,
    /// Lane-change state after this tick (the harness positions the ego laterally from it).
    pub lane_change: LaneChangeState,
    /// Lane-change events of this tick, in order (at most a completion and a start).
    pub events: Vec<LaneChangeEvent>,
    /// Why.
    pub explanation: Explanation,
}

/// The reasoning behind a decision.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Explanation {
    /// Planner.
    pub protocol: Protocol,
    /// Per evaluated lane (right, current, left, where they exist and were evaluated).
    pub lanes: Vec<LaneEvaluation>,
    /// The lane the ego keeps or is heading to.
    pub chosen_lane: usize,
    /// The decision reason.
    pub reason: DecisionReason,
    /// The reason in words.
    pub reason_text: String,
    /// `t_Δ`: time since the last lane change finished [s], `None` before the first.
    pub since_last_change_s: Option<f64>,
    /// Speed limit at the ego [m/s].
    pub speed_limit_mps: f64,
    /// Speed cap at the ego [m/s].
    pub speed_cap_mps: f64,
    /// The candidate the command comes from (`None` under the fallback and under ACC).
    pub command_candidate: Option<CandidateSummary>,
    /// The ACC command and what it was computed from (ACC protocols only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acc: Option<AccCommand>,
}

/// Eco-Cruise and lane-selection figures of one lane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaneEvaluation {
    /// Lane index.
    pub lane: usize,
    /// Where it lies.
    pub role: LaneRole,
    /// May be entered.
    pub enterable: bool,
    /// Γ of the lane's best candidate, `None` if nothing is feasible there.
    pub gamma: Option<CostBreakdown>,
    /// Lane-change penalty `P` [g] (0 for the current lane).
    pub penalty_g: f64,
    /// Keep-right adjustment [g]: −preference for the right lane, +preference for the left.
    pub keep_right_g: f64,
    /// The lane's cost `C = Γ + P + keep-right` [g], `None` if infeasible.
    pub cost_g: Option<f64>,
    /// Candidates generated [-].
    pub candidates: u32,
    /// Candidates checked against this lane's constraints before its best was certain [-]
    /// (every following one, velocity keeping until its lower bound passed the best Γ).
    pub checked_candidates: u32,
    /// The best candidate.
    pub best: Option<CandidateSummary>,
}

/// A candidate in brief.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CandidateSummary {
    /// Family.
    pub kind: CandidateKind,
    /// Manoeuvre duration `T` [s].
    pub duration_s: f64,
    /// Terminal speed [m/s].
    pub terminal_speed_mps: f64,
    /// Acceleration at the next tick [m/s²].
    pub accel_cmd_mps2: f64,
    /// Γ [g].
    pub gamma_g: f64,
}

impl From<&Candidate> for CandidateSummary {
    fn from(c: &Candidate) -> Self {
        Self {
            kind: c.kind,
            duration_s: c.trajectory.duration_s(),
            terminal_speed_mps: c.trajectory.terminal_speed_mps(),
            accel_cmd_mps2: c.accel_cmd_mps2,
            gamma_g: c.cost.total_g,
        }
    }
}

/// Why the planner keeps or changes lanes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "reason")]
pub enum DecisionReason {
    /// The current lane is the cheapest.
    CurrentLaneCheapest,
    /// Not on a highway, and `lane_selection.discretionary_on_arterials` is off: no
    /// discretionary change considered.
    NotOnHighway {
        /// The kind of road the ego is on.
        road_kind: RoadKind,
    },
    /// `C_CF ≤ C_Thr`: staying is cheap enough not to consider changing.
    BelowCostThreshold {
        /// `C_CF` [g].
        current_cost_g: f64,
        /// `C_Thr` [g].
        threshold_g: f64,
    },
    /// Another lane is cheaper, but by no more than the hysteresis margin.
    WithinHysteresis {
        /// The cheaper lane.
        target: usize,
        /// `C_CF − C_θ` [g].
        gain_g: f64,
        /// Margin [g].
        margin_g: f64,
    },
    /// Another lane would be chosen but for the lane-change penalty.
    PenaltyBlocks {
        /// The lane.
        target: usize,
        /// `P` [g].
        penalty_g: f64,
    },
    /// Discretionary change started.
    DiscretionaryChange {
        /// Target lane.
        target: usize,
        /// `C_CF − C_θ` [g], `None` when the current lane is infeasible.
        gain_g: Option<f64>,
    },
    /// A discretionary target was chosen but the space checker refused it.
    SpaceCheckFailed {
        /// Target lane.
        target: usize,
        /// What it found.
        failure: SpaceCheckFailure,
    },
    /// `D_NAV ≤ D_Thr` and the ego is in the route's lane: no changes.
    NavigationHold {
        /// `D_NAV` [m].
        distance_m: f64,
    },
    /// Mandatory change toward the route's lane started.
    MandatoryChange {
        /// Target lane.
        target: usize,
        /// `D_NAV` [m].
        distance_m: f64,
    },
    /// Mandatory change needed but not possible now.
    MandatoryBlocked {
        /// Target lane.
        target: usize,
        /// What the space checker found.
        failure: SpaceCheckFailure,
    },
    /// Mandatory change needed but refused by the space checker: the current lane is
    /// constrained so that the ego slows to open a gap (see [`crate::mandatory`]).
    MandatoryYield {
        /// Target lane.
        target: usize,
        /// What the space checker found.
        failure: SpaceCheckFailure,
        /// `D_NAV` [m].
        distance_m: f64,
        /// Gap to the virtual stop point before the deadline [m].
        stop_gap_m: f64,
        /// Speed of the target-lane vehicle the ego drops behind [m/s], `None` if none.
        yield_to_mps: Option<f64>,
    },
    /// A lane change is under way.
    LaneChangeInProgress {
        /// Target lane.
        target: usize,
        /// Progress [-].
        progress: f64,
    },
    /// A change finished this tick; selection resumes next tick.
    LaneChangeCompleted {
        /// The new lane.
        lane: usize,
    },
    /// Returning to the origin after an abort.
    Aborting {
        /// Origin lane.
        origin: usize,
    },
    /// The lane-following baseline keeps its lane (no discretionary changes).
    LaneFollowing,
    /// The lane-following ACC baseline keeps its lane; the ACC's mode, set speed and gap.
    LaneFollowingAcc {
        /// Which ACC term set the command.
        mode: AccMode,
        /// Set speed [m/s].
        set_speed_mps: f64,
        /// Gap to the lead in radar range [m], if any.
        gap_m: Option<f64>,
        /// Desired gap `s0 + τ·v` [m].
        desired_gap_m: f64,
    },
    /// No lane has a feasible candidate.
    NoFeasibleLane,
    /// The observation failed validation; the fallback commands.
    InvalidObservation {
        /// The validation error.
        message: String,
    },
}

impl fmt::Display for DecisionReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use DecisionReason::*;
        match self {
            CurrentLaneCheapest => write!(f, "current lane is the cheapest"),
            NotOnHighway { road_kind } => write!(
                f,
                "on a road of kind {}: discretionary changes only on highways",
                road_kind.as_str()
            ),
            BelowCostThreshold {
                current_cost_g,
                threshold_g,
            } => write!(
                f,
                "C_CF = {current_cost_g:.2} g ≤ C_Thr = {threshold_g:.2} g: no change considered"
            ),
            WithinHysteresis {
                target,
                gain_g,
                margin_g,
            } => write!(
                f,
                "lane {target} cheaper by {gain_g:.2} g, within the {margin_g:.2} g hysteresis"
            ),
            PenaltyBlocks { target, penalty_g } => {
                write!(
                    f,
                    "lane {target} would be cheaper but for the lane-change penalty P = {penalty_g:.2} g"
                )
            }
            DiscretionaryChange { target, gain_g } => match gain_g {
                Some(g) => write!(f, "changing to lane {target}, cheaper by {g:.2} g"),
                None => write!(
                    f,
                    "changing to lane {target}: the current lane has no feasible plan"
                ),
            },
            SpaceCheckFailed { target, failure } => {
                write!(
                    f,
                    "lane {target} chosen but the space checker refused: {failure:?}"
                )
            }
            NavigationHold { distance_m } => {
                write!(
                    f,
                    "D_NAV = {distance_m:.0} m ≤ D_Thr and in the route's lane: holding"
                )
            }
            MandatoryChange { target, distance_m } => {
                write!(
                    f,
                    "mandatory change to lane {target}, D_NAV = {distance_m:.0} m"
                )
            }
            MandatoryBlocked { target, failure } => {
                write!(f, "mandatory change to lane {target} waiting: {failure:?}")
            }
            MandatoryYield {
                target,
                failure,
                distance_m,
                stop_gap_m,
                yield_to_mps,
            } => {
                write!(
                    f,
                    "mandatory change to lane {target} blocked ({failure:?}), D_NAV = {distance_m:.0} m: "
                )?;
                if let Some(v) = yield_to_mps {
                    write!(f, "dropping behind the target-lane vehicle at {v:.1} m/s, ")?;
                }
                write!(f, "stopping {stop_gap_m:.0} m ahead at the latest")
            }
            LaneChangeInProgress { target, progress } => {
                write!(
                    f,
                    "changing to lane {target}, {:.0} % done",
                    100.0 * progress
                )
            }
            LaneChangeCompleted { lane } => write!(f, "lane change to lane {lane} completed"),
            Aborting { origin } => write!(f, "aborting, returning to lane {origin}"),
            LaneFollowing => write!(f, "lane following: no discretionary changes"),
            LaneFollowingAcc {
                mode,
                set_speed_mps,
                gap_m,
                desired_gap_m,
            } => {
                let mode = match mode {
                    AccMode::SpeedControl => "speed control",
                    AccMode::GapControl => "gap control",
                    AccMode::DriverStop => "driver stopping for a signal",
                };
                write!(
                    f,
                    "lane following, ACC {mode}: set speed {:.1} km/h",
                    3.6 * set_speed_mps
                )?;
                match gap_m {
                    Some(g) => write!(f, ", gap {g:.1} m (desired {desired_gap_m:.1} m)"),
                    None => write!(f, ", no lead in radar range"),
                }
            }
            NoFeasibleLane => write!(f, "no lane has a feasible plan"),
            InvalidObservation { message } => write!(f, "{message}"),
        }
    }
}
