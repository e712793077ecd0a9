//! # multicruise-planner
//!
//! The MultiCruise eco-lane-selection planner (Aoki et al., "MultiCruise: Eco-Lane Selection
//! Strategy with Eco-Cruise Control for Connected and Automated Vehicles") over an Eco-Cruise
//! speed-trajectory generator, and the baselines: lane following with Eco-Cruise or with a
//! production adaptive cruise control. A protocol is a lane policy × a speed controller
//! ([`Protocol`]). Pure: an [`Observation`] in, a [`Decision`] out; no I/O, no clock (time
//! comes in the observation), no globals, no randomness. The only state a planner carries is
//! its lane-change state machine, including the time of the last change.
//!
//! Concepts → modules, in the order of the paper's Sec. IV and docs/design.md §5:
//! [`params`] (every tunable), [`fuel_table`] (F(v, a)), [`trajectory`] (Werling candidates),
//! [`feasibility`] (speed cap, limits, gaps, stop lines), [`cost`] (Γ), [`eco_cruise`]
//! (best candidate per lane), [`penalty`] (P), [`space_checker`], [`lane_selection`]
//! (Algorithm 1), [`mandatory`] (a blocked mandatory change: yield, stop before the deadline),
//! [`lane_change`] (the manoeuvre state machine), [`multicruise`] and [`baseline`] (the
//! protocols: lane policy × speed control, [`acc`] the production ACC), [`observation`] and
//! [`decision`] (the interface).

pub mod acc;
pub mod baseline;
pub mod cost;
pub mod decision;
pub mod eco_cruise;
pub mod feasibility;
pub mod following_memo;
pub mod fuel_table;
pub mod grid_index;
pub mod lane_change;
pub mod lane_selection;
pub mod lower_bound;
pub mod mandatory;
pub mod multicruise;
pub mod observation;
pub mod params;
pub mod penalty;
mod pipeline;
pub mod space_checker;
pub mod trajectory;
pub mod visit_order;

#[cfg(any(test, feature = "testing"))]
pub mod testing;

pub use acc::{AccCommand, AccMode, AccParams};
pub use baseline::{LaneFollowing, LaneFollowingAcc};
pub use decision::{Decision, DecisionReason, LanePolicy, Protocol, SpeedControl};
pub use fuel_table::{FuelTable, FuelTableError};
pub use lane_change::{LaneChangeEvent, LaneChangeMachine, LaneChangeState, LateralPosition};
pub use multicruise::MultiCruise;
pub use observation::Observation;
pub use params::{ParamsError, PlannerParams};

/// A planner: one call per tick.
pub trait Planner {
    /// Plans one tick. Never panics; an invalid observation yields a flagged fallback decision.
    fn plan(&mut self, obs: &Observation) -> Decision;

    /// Which protocol this is.
    fn protocol(&self) -> Protocol;

    /// The parameters in use.
    fn params(&self) -> &PlannerParams;

    /// The lane-change state machine, e.g. for [`LaneChangeMachine::lateral`] between ticks.
    fn lane_change(&self) -> &LaneChangeMachine;
}

/// Builds the planner of a protocol.
pub fn build_planner(
    protocol: Protocol,
    params: PlannerParams,
    fuel_table: FuelTable,
) -> Result<Box<dyn Planner + Send>, ParamsError> {
    Ok(match protocol {
        Protocol::MultiCruise => Box::new(MultiCruise::new(params, fuel_table)?),
        Protocol::LaneFollowing => Box::new(LaneFollowing::new(params, fuel_table)?),
        Protocol::LaneFollowingAcc => Box::new(LaneFollowingAcc::new(params, fuel_table)?),
    })
}
