//! Lane topology along the route: where each lane exists, how it ends, and the navigation
//! deadline (D_NAV) that follows from it.

use serde::Serialize;

use super::{Map, Segment};

/// How a lane's stretch of route ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LaneEnd {
    /// The route ends here (the ego's destination); traffic leaves.
    RouteEnd,
    /// The route turns off (onto a ramp or another road) and this lane carries on elsewhere:
    /// traffic in it leaves the route; the ego must not be in it.
    Diverge,
    /// The lane ends (same kind of road with fewer lanes): traffic must merge right.
    Drop,
}

/// A stretch `[start_m, end_m)` of the route on which `lane` exists.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LaneInterval {
    /// Lane index (0 = rightmost).
    pub lane: u8,
    /// Start \[m\].
    pub start_m: f64,
    /// End \[m\].
    pub end_m: f64,
    /// How it ends.
    pub end: LaneEnd,
}

/// The next navigation deadline ahead: the point where the route's lane count drops, so that a
/// vehicle following the route must by then be in one of `allowed_lanes` (0..n).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NavDeadline {
    /// Distance from the query position to the deadline \[m\] (D_NAV).
    pub distance_m: f64,
    /// Position of the deadline along the route \[m\].
    pub at_m: f64,
    /// Lanes `0..allowed_lanes` continue on the route past the deadline.
    pub allowed_lanes: u8,
    /// `Diverge` for the exit the route takes (a change of road kind), `Drop` for a lane drop.
    pub kind: LaneEnd,
}

/// Builds the per-lane intervals from contiguous segments.
pub(crate) fn build_intervals(segments: &[Segment]) -> Vec<Vec<LaneInterval>> {
    let max_lanes = segments.iter().map(|s| s.lanes).max().unwrap_or(0);
    let mut out: Vec<Vec<LaneInterval>> = vec![Vec::new(); max_lanes as usize];
    for lane in 0..max_lanes {
        let mut open: Option<f64> = None;
        for (k, seg) in segments.iter().enumerate() {
            let has = lane < seg.lanes;
            if has && open.is_none() {
                open = Some(seg.start_m);
            }
            if let Some(start) = open {
                let next = segments.get(k + 1);
                let ends = match next {
                    None => Some(LaneEnd::RouteEnd),
                    Some(n) if lane >= n.lanes => Some(boundary_kind(seg, n)),
                    Some(_) => None,
                };
                if let Some(end) = ends {
                    out[lane as usize].push(LaneInterval {
                        lane,
                        start_m: start,
                        end_m: seg.end_m,
                        end,
                    });
                    open = None;
                }
            }
        }
    }
    out
}

/// A change of road kind is a diverge (the route turns off, the lanes carry on elsewhere);
/// fewer lanes on the same kind of road is a lane drop.
fn boundary_kind(from: &Segment, to: &Segment) -> LaneEnd {
    if from.kind == to.kind {
        LaneEnd::Drop
    } else {
        LaneEnd::Diverge
    }
}

impl Map {
    /// The stretches of route on which `lane` exists (empty for a lane the route never has).
    pub fn lane_intervals(&self, lane: u8) -> &[LaneInterval] {
        self.lane_intervals
            .get(lane as usize)
            .map_or(&[], Vec::as_slice)
    }

    /// The stretch of `lane` containing `s`, if the lane exists there.
    pub fn lane_interval_at(&self, lane: u8, s: f64) -> Option<&LaneInterval> {
        let iv = self.lane_intervals(lane);
        let i = iv.partition_point(|x| x.end_m <= s);
        iv.get(i).filter(|x| x.start_m <= s)
    }

    /// Whether `lane` exists at `s`.
    pub fn lane_exists(&self, lane: u8, s: f64) -> bool {
        self.lane_interval_at(lane, s).is_some()
    }

    /// The next navigation deadline strictly ahead of `s` (D_NAV and the lanes allowed past it),
    /// or `None` if the lane count never drops again before the destination.
    pub fn nav_deadline(&self, s: f64) -> Option<NavDeadline> {
        let first = self.segment_index_at(s);
        for k in first..self.segments.len().saturating_sub(1) {
            let (cur, next) = (&self.segments[k], &self.segments[k + 1]);
            if next.lanes < cur.lanes && cur.end_m > s {
                return Some(NavDeadline {
                    distance_m: cur.end_m - s,
                    at_m: cur.end_m,
                    allowed_lanes: next.lanes,
                    kind: boundary_kind(cur, next),
                });
            }
        }
        None
    }

    /// The lanes a route-following vehicle at `s` should be in: all lanes that continue past the
    /// next deadline (`0..n`), or all lanes at `s` if there is none.
    pub fn required_lanes(&self, s: f64) -> std::ops::Range<u8> {
        match self.nav_deadline(s) {
            Some(d) => 0..d.allowed_lanes,
            None => 0..self.segment_at(s).lanes,
        }
    }
}
