//! The lane-following baseline of the paper (Sec. V-C): the same Eco-Cruise, on the current lane
//! only; no discretionary lane changes; mandatory ones for navigation, with the same safety
//! rules. The comparison with [`crate::MultiCruise`] then isolates lane selection.

use crate::Planner;
use crate::decision::{Decision, Protocol};
use crate::fuel_table::FuelTable;
use crate::lane_change::LaneChangeMachine;
use crate::observation::Observation;
use crate::params::{ParamsError, PlannerParams};
use crate::pipeline::PlannerCore;

/// The lane-following protocol.
#[derive(Debug, Clone)]
pub struct LaneFollowing {
    core: PlannerCore,
}

impl LaneFollowing {
    /// A baseline planner for the vehicle described by `fuel_table`; fails on invalid parameters.
    pub fn new(params: PlannerParams, fuel_table: FuelTable) -> Result<Self, ParamsError> {
        Ok(Self {
            core: PlannerCore::new(Protocol::LaneFollowing, params, fuel_table)?,
        })
    }
}

impl Planner for LaneFollowing {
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
