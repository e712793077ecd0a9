//! Road queries: the road at a position, a preview ahead, signals ahead.

use serde::Serialize;

use super::{Map, Segment, SegmentKind, SignalState};

/// The road at one position.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RoadPoint {
    /// Position along the route \[m\].
    pub s_m: f64,
    /// Segment index.
    pub segment: usize,
    /// Segment kind.
    pub kind: SegmentKind,
    /// Number of lanes.
    pub lanes: u8,
    /// Speed limit [m/s].
    pub speed_limit_mps: f64,
    /// Grade \[rad\], positive uphill.
    pub grade_rad: f64,
    /// Curvature [1/m], positive turning left.
    pub curvature_1pm: f64,
}

impl RoadPoint {
    /// The point at `s` \[m\] on `seg` (index `segment`), with its profiles' values there.
    #[inline(always)]
    fn on(seg: &Segment, segment: usize, s: f64, grade_rad: f64, curvature_1pm: f64) -> Self {
        Self {
            s_m: s,
            segment,
            kind: seg.kind,
            lanes: seg.lanes,
            speed_limit_mps: seg.speed_limit_mps,
            grade_rad,
            curvature_1pm,
        }
    }
}

/// One sample of a road preview (same fields as [`RoadPoint`]).
pub type RoadSample = RoadPoint;

/// A signal ahead of a position, with its state at a given time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SignalAhead {
    /// Index into [`Map::signals`].
    pub id: usize,
    /// Name.
    pub name: String,
    /// Stop-line position \[m\].
    pub stop_line_m: f64,
    /// Distance from the query position to the stop line \[m\].
    pub distance_m: f64,
    /// State at the query time.
    pub state: SignalState,
    /// Time until the state changes \[s\].
    pub time_to_change_s: f64,
    /// Cycle, green, yellow, offset (for planning past the next change).
    pub plan: super::SignalPlan,
}

impl Map {
    /// The road at `s` (clamped to the route).
    pub fn road_at(&self, s: f64) -> RoadPoint {
        let segment = self.segment_index_at(s);
        let seg = &self.segments[segment];
        let local = s - seg.start_m;
        let (grade_rad, curvature_1pm) = (seg.grade_rad.at(local), seg.curvature_1pm.at(local));
        RoadPoint::on(seg, segment, s, grade_rad, curvature_1pm)
    }

    /// The road sampled every `step_m` over `[s, s + horizon_m]` (both ends included; the last
    /// sample is clamped to the route end). Returns at least one sample; a non-positive or
    /// non-finite step yields just the sample at `s`. Each sample equals `road_at` at its
    /// position; the positions never decrease, so a [`RoadWalk`] steps through the segments and
    /// profiles instead of searching them for every sample.
    pub fn preview(&self, s: f64, horizon_m: f64, step_m: f64) -> Vec<RoadSample> {
        let end = (s + horizon_m.max(0.0)).min(self.length_m()).max(s);
        let first = self.road_at(s);
        if !(step_m.is_finite() && step_m > 0.0) {
            return vec![first];
        }
        let n = ((end - s) / step_m).ceil() as usize;
        let mut out = Vec::with_capacity(n + 1);
        out.push(first);
        let mut walk = RoadWalk::from(first.segment);
        for k in 1..=n {
            out.push(walk.road_at(self, (s + k as f64 * step_m).min(end)));
        }
        out
    }

    /// Signals whose stop line lies in `(s, s + range_m]`, nearest first, with their state at
    /// time `t_s`.
    pub fn signals_ahead(&self, s: f64, range_m: f64, t_s: f64) -> Vec<SignalAhead> {
        let first = self.signals.partition_point(|g| g.stop_line_m <= s);
        self.signals[first..]
            .iter()
            .take_while(|g| g.stop_line_m <= s + range_m)
            .map(|g| {
                let (state, time_to_change_s) = g.plan.state_at(t_s);
                SignalAhead {
                    id: g.id,
                    name: g.name.clone(),
                    stop_line_m: g.stop_line_m,
                    distance_m: g.stop_line_m - s,
                    state,
                    time_to_change_s,
                    plan: g.plan,
                }
            })
            .collect()
    }
}

/// [`Map::road_at`] for positions that never decrease: the segment and the breakpoints of its
/// grade and curvature profiles found for the previous position, walked forward (the same
/// segment index as the binary search, the same profile values bit for bit).
struct RoadWalk {
    /// Segment index of the previous position.
    segment: usize,
    /// Grade profile breakpoint cursor (within `segment`).
    grade: usize,
    /// Curvature profile breakpoint cursor (within `segment`).
    curvature: usize,
}

impl RoadWalk {
    /// A walk starting at `segment` (the segment of a position at or before the first one).
    fn from(segment: usize) -> Self {
        Self {
            segment,
            grade: 0,
            curvature: 0,
        }
    }

    /// `map.road_at(s)`, with `s` at or past the previous call's position.
    fn road_at(&mut self, map: &Map, s: f64) -> RoadPoint {
        let last = map.segments.len() - 1;
        let mut segment = self.segment;
        // `segment_index_at`: the first segment whose end is past `s`, clamped to the last.
        while segment < last && map.segments[segment].end_m <= s {
            segment += 1;
        }
        if segment != self.segment {
            *self = Self::from(segment);
        }
        let seg = &map.segments[segment];
        let local = s - seg.start_m;
        let grade_rad = seg.grade_rad.at_walk(local, &mut self.grade);
        let curvature_1pm = seg.curvature_1pm.at_walk(local, &mut self.curvature);
        RoadPoint::on(seg, segment, s, grade_rad, curvature_1pm)
    }
}
