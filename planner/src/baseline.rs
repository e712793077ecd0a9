//! The baselines MultiCruise is compared with; a protocol is a lane policy × a speed
//! controller ([`crate::Protocol`]).
//!
//! - [`LaneFollowing`] — the paper's baseline (Sec. V-C): the same Eco-Cruise, on the current
//!   lane only; no discretionary lane changes; mandatory ones for navigation, with the same
//!   safety rules. The comparison with [`crate::MultiCruise`] then isolates lane selection.
//! - [`LaneFollowingAcc`] — what production cars ship: the same lane policy with a
//!   constant-time-gap adaptive cruise control ([`crate::acc`]) instead of Eco-Cruise. The
//!   comparison with [`LaneFollowing`] isolates the speed controller.
//!
//! The fourth cell, Eco-Lane Selection with ACC speed control, is not offered (see
//! [`Protocol::new`]); the shared tick would support it.

use crate::Planner;
use crate::decision::{Decision, Protocol};
use crate::fuel_table::FuelTable;
use crate::lane_change::LaneChangeMachine;
use crate::observation::Observation;
use crate::params::{ParamsError, PlannerParams};
use crate::pipeline::PlannerCore;

macro_rules! protocol_planner {
    ($(#[$doc:meta])* $name:ident, $protocol:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone)]
        pub struct $name {
            core: PlannerCore,
        }

        impl $name {
            /// A planner for the vehicle described by `fuel_table`; fails on invalid
            /// parameters.
            pub fn new(params: PlannerParams, fuel_table: FuelTable) -> Result<Self, ParamsError> {
                Ok(Self {
                    core: PlannerCore::new($protocol, params, fuel_table)?,
                })
            }
        }

        impl Planner for $name {
            fn plan(&mut self, obs: &Observation) -> Decision {
                self.core.tick(obs)
            }

            fn protocol(&self) -> Protocol {
                self.core.protocol()
            }

            fn params(&self) -> &PlannerParams {
                self.core.params()
            }

            fn lane_change(&self) -> &LaneChangeMachine {
                self.core.machine()
            }
        }
    };
}

protocol_planner!(
    /// The lane-following protocol (Eco-Cruise, current lane, mandatory changes only).
    LaneFollowing,
    Protocol::LaneFollowing
);

protocol_planner!(
    /// The lane-following ACC protocol (ACC, current lane, mandatory changes only). The
    /// fuel table is not used (kept for the common constructor).
    LaneFollowingAcc,
    Protocol::LaneFollowingAcc
);
