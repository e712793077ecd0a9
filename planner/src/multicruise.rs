//! The MultiCruise planner (Sec. IV of the paper): Eco-Cruise on the left, current and right
//! lanes, Eco-Lane Selection by Algorithm 1 with the lane-change penalty and the space checker,
//! mandatory changes for navigation below `D_Thr`.

use crate::Planner;
use crate::decision::{Decision, Protocol};
use crate::fuel_table::FuelTable;
use crate::lane_change::LaneChangeMachine;
use crate::observation::Observation;
use crate::params::{ParamsError, PlannerParams};
use crate::pipeline::PlannerCore;

/// MultiCruise: eco-lane selection over Eco-Cruise.
#[derive(Debug, Clone)]
pub struct MultiCruise {
    core: PlannerCore,
}

impl MultiCruise {
    /// A planner for the vehicle described by `fuel_table`; fails on invalid parameters.
    pub fn new(params: PlannerParams, fuel_table: FuelTable) -> Result<Self, ParamsError> {
        Ok(Self {
            core: PlannerCore::new(Protocol::MultiCruise, params, fuel_table)?,
        })
    }
}

impl Planner for MultiCruise {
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
