//! How far the road part of each following candidate's Γ got, shared by the lanes of one tick.
//!
//! A following candidate is a function of its lead prediction, duration and offset alone, and
//! everything in its Γ — the road checks (speed cap, acceleration, jerk) and the summed
//! samples — is the same in every lane; only the gap constraints are the lane's. The same lead
//! is planned for more than once per tick: while the ego straddles two lanes the corridor
//! holds the leads of both, which were planned for in their own lanes already, and a stop line
//! is a lead of every lane. Eco-Cruise keeps here, per candidate, how far its summation got
//! (and its sums, and a lower bound of its Γ), that it is infeasible against the road, or its
//! finished Γ; a later lane resumes from there, after checking its own gaps over the samples
//! already summed. The samples are added in the same order either way, so a Γ that is
//! completed has the same bits as one summed in a single pass.

use crate::cost::{CostAccumulator, CostBreakdown};
use crate::feasibility::{LeadPrediction, LeadSource};

/// How far the road part of a following candidate's Γ has been summed.
#[derive(Debug, Clone, Copy)]
pub enum FollowingCost {
    /// Samples `1 … next_k − 1` summed (and road-feasible); `next_k = 1`: not started.
    Partial {
        /// The next sample to sum [-].
        next_k: usize,
        /// The sums so far.
        acc: CostAccumulator,
        /// Speed [m/s] and cap [m/s] at the last sample summed.
        v_end_mps: f64,
        /// Cap at the last sample summed [m/s].
        cap_end_mps: f64,
        /// A lower bound of Γ [g] (`−∞`: none yet): the tight bound
        /// ([`crate::lower_bound::candidate_lower_bound_g`]) or where the summation stopped.
        lower_bound_g: f64,
        /// Whether the tight bound is in `lower_bound_g` (computed once per tick).
        bounded: bool,
    },
    /// A sample violates the road constraints: infeasible in every lane.
    RoadInfeasible,
    /// Summed to the end: Γ without the lane's lead-aware terminal cost.
    Done(CostBreakdown),
}

/// The following candidates of one tick, by lead; per lead, one [`FollowingCost`] per
/// duration and offset (duration-major, in the order of the candidate grid).
#[derive(Debug, Clone, Default)]
pub struct FollowingMemo {
    /// The leads seen so far this tick, with the start of their block in `costs`.
    leads: Vec<(LeadKey, usize)>,
    costs: Vec<FollowingCost>,
}

/// A lead prediction by the bits of its fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct LeadKey {
    gap0_bits: u64,
    v_bits: u64,
    a_bits: u64,
    stop_line: bool,
}

impl LeadKey {
    fn of(lead: &LeadPrediction) -> Self {
        Self {
            gap0_bits: lead.gap0_m.to_bits(),
            v_bits: lead.v_mps.to_bits(),
            a_bits: lead.a_mps2.to_bits(),
            stop_line: lead.source == LeadSource::StopLine,
        }
    }
}

impl FollowingMemo {
    /// Forgets every candidate (the buffers are kept).
    pub fn clear(&mut self) {
        self.leads.clear();
        self.costs.clear();
    }

    /// The block of `candidates` [-] states of `lead`'s candidates, new ones not started.
    pub fn block(&mut self, lead: &LeadPrediction, candidates: usize) -> &mut [FollowingCost] {
        let key = LeadKey::of(lead);
        let start = match self.leads.iter().find(|(k, _)| *k == key) {
            Some(&(_, start)) => start,
            None => {
                let start = self.costs.len();
                self.leads.push((key, start));
                self.costs
                    .resize(start + candidates, FollowingCost::not_started());
                start
            }
        };
        &mut self.costs[start..start + candidates]
    }
}

impl FollowingCost {
    /// Nothing summed yet.
    pub fn not_started() -> Self {
        Self::Partial {
            next_k: 1,
            acc: CostAccumulator::default(),
            v_end_mps: f64::NAN,
            cap_end_mps: f64::NAN,
            lower_bound_g: f64::NEG_INFINITY,
            bounded: false,
        }
    }
}
