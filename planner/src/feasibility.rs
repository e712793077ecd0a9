//! Feasibility of a candidate trajectory (docs/design.md §5, Eco-Cruise):
//!
//! - speed `0 ≤ v ≤ v_cap(s) = min(speed limit, sqrt(a_lat,max / |κ|))` along the road preview;
//! - acceleration `a ∈ [a_min, a_max]`, jerk `|j| ≤ j_max`;
//! - gap to every predicted lead `≥ s0 + τ·v` all along the horizon; a red signal's stop line
//!   is a stopped lead.
//!
//! Two relaxations keep the planner from declaring everything infeasible because of the state
//! it is already in (they only ever apply to an initial violation and vanish over the horizon):
//! a speed above the cap at t = 0 (a limit just dropped) is tolerated along a descent at half
//! of `|a_min|`; a gap already shorter than `s0 + τ·v` at t = 0 (a cut-in) must be restored
//! linearly by the end of the horizon rather than at once.

use crate::grid_index::{IndexCap, floor_index};
use crate::observation::{PreviewPoint, SignalObservation, SignalState};
use crate::params::{FollowingParams, LimitParams};

/// Tolerance on constraint checks, absorbing rounding [same unit as the constraint].
pub const TOLERANCE: f64 = 1e-6;

/// Tolerance of the gap constraints [m]: one centimetre, so that an ego already standing at
/// exactly `s0` behind a stop line or a stopped car, with a residual speed of mm/s from the
/// integration, still has a feasible plan.
pub const GAP_TOLERANCE_M: f64 = 0.01;

/// How far below zero a candidate's speed may dip [m/s]. Near standstill a polynomial from a
/// small speed and a braking acceleration undershoots zero by millimetres per second before
/// settling; the vehicle itself just stays stopped, so such plans are accepted.
pub const STANDSTILL_SPEED_TOLERANCE_MPS: f64 = 0.05;

/// Curvature speed cap `sqrt(a_lat,max / |κ|)` [m/s] (infinite on a straight).
#[inline]
pub fn curvature_speed_cap_mps(curvature_per_m: f64, lateral_accel_max_mps2: f64) -> f64 {
    let k = curvature_per_m.abs();
    if k < 1e-9 {
        f64::INFINITY
    } else {
        (lateral_accel_max_mps2 / k).sqrt()
    }
}

/// Speed cap `v_cap = min(speed limit, sqrt(a_lat,max / |κ|))` [m/s].
///
/// Where the curve is clearly gentler than the limit (`a_lat,max ≥ v_lim²·|κ|` with a margin
/// of 1e-12 relative, far above the rounding of either side), the cap is the limit without
/// the division and the square root: the square root would be at least the limit, so the
/// minimum is the same, bit for bit.
#[inline]
pub fn speed_cap_mps(
    speed_limit_mps: f64,
    curvature_per_m: f64,
    lateral_accel_max_mps2: f64,
) -> f64 {
    let k = curvature_per_m.abs();
    if k >= 1e-9
        && lateral_accel_max_mps2
            >= speed_limit_mps * speed_limit_mps * k * (1.0 + CURVE_CAP_MARGIN)
    {
        return speed_limit_mps;
    }
    speed_limit_mps.min(curvature_speed_cap_mps(
        curvature_per_m,
        lateral_accel_max_mps2,
    ))
}

/// Relative margin of the shortcut in [`speed_cap_mps`] [-].
const CURVE_CAP_MARGIN: f64 = 1e-12;

/// Desired minimum gap `s0 + τ·v` [m] at speed `v` [m/s].
#[inline]
pub fn min_gap_m(speed_mps: f64, following: &FollowingParams) -> f64 {
    following.standstill_gap_m + following.time_headway_s * speed_mps.max(0.0)
}

/// The road at one position, as the constraints and costs need it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadSample {
    /// Speed cap `v_cap` [m/s].
    pub cap_mps: f64,
    /// Speed limit [m/s].
    pub speed_limit_mps: f64,
    /// `sin θ` of the grade [-].
    pub sin_grade: f64,
}

/// Reads the road preview at non-decreasing positions in amortised O(1) (a candidate's `s(t)`
/// never decreases on a feasible trajectory; a decrease just restarts the search).
#[derive(Debug, Clone)]
pub struct PreviewCursor<'a> {
    points: &'a [PreviewPoint],
    lateral_accel_max_mps2: f64,
    idx: usize,
}

impl<'a> PreviewCursor<'a> {
    /// A cursor at the start of `points` (non-empty, ascending in `s_m`).
    pub fn new(points: &'a [PreviewPoint], lateral_accel_max_mps2: f64) -> Self {
        Self {
            points,
            lateral_accel_max_mps2,
            idx: 0,
        }
    }

    /// The road at route position `s` [m].
    #[inline]
    pub fn at(&mut self, s_m: f64) -> RoadSample {
        let p = self.points;
        let n = p.len();
        if n == 1 || s_m <= p[0].s_m {
            return self.point(&p[0]);
        }
        if s_m >= p[n - 1].s_m {
            return self.point(&p[n - 1]);
        }
        if p[self.idx].s_m > s_m {
            self.idx = 0;
        }
        while self.idx + 2 < n && p[self.idx + 1].s_m <= s_m {
            self.idx += 1;
        }
        let segment = Segment::new(&p[self.idx], &p[self.idx + 1]);
        segment.at(s_m, self.lateral_accel_max_mps2)
    }

    /// `f(i, self.at(start + i·spacing))` for `i = 0, 1, …, count − 1` in order (`spacing > 0`
    /// [m], `start` [m] finite), by one walk over the preview's segments: the same samples, bit
    /// for bit, without `at`'s search and end checks per sample. The positions do not
    /// decrease, so `at` never restarts its search there; it interpolates over the last
    /// segment that starts at or before the position, which is the segment the walk is on.
    pub fn for_each_ahead(
        &mut self,
        start_s_m: f64,
        spacing_m: f64,
        count: usize,
        mut f: impl FnMut(usize, RoadSample),
    ) {
        let p = self.points;
        let n = p.len();
        // `i as f64` by a counter (exact: `i < count`, the length of a buffer, so below 2^53).
        let (mut i, mut i_f64) = (0, 0.0);
        let position = |i_f64: f64| start_s_m + i_f64 * spacing_m;
        // At or before the first point (every sample of a single point).
        let first = self.point(&p[0]);
        while i < count && (n == 1 || position(i_f64) <= p[0].s_m) {
            f(i, first);
            (i, i_f64) = (i + 1, i_f64 + 1.0);
        }
        if n == 1 {
            return;
        }
        // Within the preview: segment `j` holds the positions in `[s_j, s_{j+1})` (an empty one
        // when two points share a position, which `at` skips too).
        for j in 0..n - 1 {
            let segment = Segment::new(&p[j], &p[j + 1]);
            let end_s_m = p[j + 1].s_m;
            while i < count {
                let s_m = position(i_f64);
                if s_m >= end_s_m {
                    break;
                }
                f(i, segment.at(s_m, self.lateral_accel_max_mps2));
                (i, i_f64) = (i + 1, i_f64 + 1.0);
            }
        }
        // At or beyond the last point.
        let last = self.point(&p[n - 1]);
        while i < count {
            f(i, last);
            i += 1;
        }
    }

    fn point(&self, p: &PreviewPoint) -> RoadSample {
        RoadSample {
            cap_mps: speed_cap_mps(
                p.speed_limit_mps,
                p.curvature_per_m,
                self.lateral_accel_max_mps2,
            ),
            speed_limit_mps: p.speed_limit_mps,
            sin_grade: p.grade_rad.sin(),
        }
    }
}

/// The stretch between two consecutive preview points, interpolated linearly
/// ([`PreviewCursor`]); its differences and lower speed limit are worked out once.
#[derive(Debug, Clone, Copy)]
struct Segment {
    /// Start position [m], curvature [1/m] and grade [rad].
    s_m: f64,
    curvature_per_m: f64,
    grade_rad: f64,
    /// `s_b − s_a` [m], `κ_b − κ_a` [1/m], `θ_b − θ_a` [rad].
    len_m: f64,
    d_curvature_per_m: f64,
    d_grade_rad: f64,
    /// The lower of the two speed limits [m/s].
    limit_mps: f64,
}

impl Segment {
    #[inline(always)]
    fn new(a: &PreviewPoint, b: &PreviewPoint) -> Self {
        Self {
            s_m: a.s_m,
            curvature_per_m: a.curvature_per_m,
            grade_rad: a.grade_rad,
            len_m: b.s_m - a.s_m,
            d_curvature_per_m: b.curvature_per_m - a.curvature_per_m,
            d_grade_rad: b.grade_rad - a.grade_rad,
            // `a.min(b)` by one comparison: the same value for a validated preview's limits
            // (> 0: never NaN, never −0; of two equal ones either has the same bits).
            limit_mps: if b.speed_limit_mps < a.speed_limit_mps {
                b.speed_limit_mps
            } else {
                a.speed_limit_mps
            },
        }
    }

    /// The road at `s` [m] on the segment (`f = 1` when it has no length).
    #[inline(always)]
    fn at(&self, s_m: f64, lateral_accel_max_mps2: f64) -> RoadSample {
        let len = self.len_m;
        let f = if len > 0.0 {
            (s_m - self.s_m) / len
        } else {
            1.0
        };
        let kappa = self.curvature_per_m + self.d_curvature_per_m * f;
        let grade = self.grade_rad + self.d_grade_rad * f;
        RoadSample {
            cap_mps: speed_cap_mps(self.limit_mps, kappa, lateral_accel_max_mps2),
            speed_limit_mps: self.limit_mps,
            // Grades are small: sin θ ≈ θ − θ³/6 (error < 1e-7 for |θ| ≤ 0.1 rad).
            sin_grade: grade - grade * grade * grade / 6.0,
        }
    }
}

/// The road preview resampled for one tick at a fixed spacing, so that the hot loop reads it
/// with one multiply and one linear interpolation (no search, no square root, no division).
///
/// Its buffers are reused from tick to tick ([`RoadTable::rebuild`]): no allocation once they
/// have grown to the longest reach.
///
/// The cap of a sample is the **lowest cap from the start (the ego) up to it**: a higher cap
/// ahead (a speed-limit rise, the end of a curve) counts only once the ego has reached it.
/// Otherwise Γ, whose progress shortfall and terminal deficit are taken against the cap where
/// the candidate is, charges a candidate that crosses a rise more than one that stays short
/// of it, and a lead-bound ego slows down to a stop at every rise (issue 9).
#[derive(Debug, Clone, Default)]
pub struct RoadTable {
    start_s_m: f64,
    inv_spacing: f64,
    /// `(cap [m/s], sin θ)` at `start + i·spacing`; the cap is the running minimum.
    samples: Vec<(f64, f64)>,
    /// For each sample `i`, the last index `j ≥ i` with `samples[i..=j]` all equal.
    run_end: Vec<usize>,
    /// Lowest cap of all samples [m/s].
    min_cap_mps: f64,
    /// `∫ sin θ ds` [m] of the interpolated road from the start to sample `i`.
    sin_integral_m: Vec<f64>,
    /// Total variation of `sin θ` [-] from the start to sample `i`.
    sin_variation: Vec<f64>,
    /// Lowest and highest `sin θ` of all samples [-].
    sin_range: (f64, f64),
    spacing_m: f64,
    /// The last interval's index `n − 2` and the last sample's `n − 1` of the `n` samples
    /// (conversions [`RoadTable::at`] and the index lookups would otherwise make per call).
    last_interval: IndexCap,
    last_index: IndexCap,
    /// The cap at each preview point [m/s] ([`RoadTable::tabulate_point_caps`]).
    point_caps_mps: Vec<f64>,
}

impl RoadTable {
    /// Tabulates the cap at each of `points` [m/s], as [`PreviewCursor::at`] gives it there
    /// (see [`RoadTable::point_caps_mps`]); independent of [`RoadTable::rebuild`].
    pub fn tabulate_point_caps(&mut self, points: &[PreviewPoint], lateral_accel_max_mps2: f64) {
        let mut cursor = PreviewCursor::new(points, lateral_accel_max_mps2);
        self.point_caps_mps.clear();
        self.point_caps_mps
            .extend(points.iter().map(|pt| cursor.at(pt.s_m).cap_mps));
    }

    /// The caps at the preview points of the last [`RoadTable::tabulate_point_caps`] [m/s],
    /// one per point.
    pub fn point_caps_mps(&self) -> &[f64] {
        &self.point_caps_mps
    }

    /// Resamples `points` every `spacing_m` [m] over `[start_s_m, start_s_m + length_m]`.
    pub fn new(
        points: &[PreviewPoint],
        lateral_accel_max_mps2: f64,
        start_s_m: f64,
        length_m: f64,
        spacing_m: f64,
    ) -> Self {
        let mut t = Self::default();
        t.rebuild(
            points,
            lateral_accel_max_mps2,
            start_s_m,
            length_m,
            spacing_m,
        );
        t
    }

    /// [`RoadTable::new`] into this table's buffers.
    pub fn rebuild(
        &mut self,
        points: &[PreviewPoint],
        lateral_accel_max_mps2: f64,
        start_s_m: f64,
        length_m: f64,
        spacing_m: f64,
    ) {
        let n = (length_m / spacing_m).ceil().max(1.0) as usize + 1;
        let mut cursor = PreviewCursor::new(points, lateral_accel_max_mps2);
        self.samples.clear();
        self.sin_integral_m.clear();
        self.sin_variation.clear();
        // One pass: the caps as running minima, the grade's prefix integral and variation.
        let mut lowest_cap_mps = f64::INFINITY;
        let (mut integral, mut variation) = (0.0, 0.0);
        let mut range = (f64::INFINITY, f64::NEG_INFINITY);
        let mut sin_prev = 0.0;
        // The road at `start + i·spacing` (`PreviewCursor::at` there, in one walk).
        cursor.for_each_ahead(start_s_m, spacing_m, n, |i, r| {
            // A comparison rather than `min`: the same bits (a NaN is skipped by both; caps are
            // never −0, a validated preview's limits being > 0).
            if r.cap_mps < lowest_cap_mps {
                lowest_cap_mps = r.cap_mps;
            }
            let sin_i = r.sin_grade;
            self.samples.push((lowest_cap_mps, sin_i));
            if i > 0 {
                integral += 0.5 * (sin_prev + sin_i) * spacing_m;
                variation += (sin_i - sin_prev).abs();
            }
            // Comparisons rather than `min`/`max`: the same values (a NaN is skipped by both;
            // of −0 and 0 the first is kept — the range feeds the lower bounds only).
            if sin_i < range.0 {
                range.0 = sin_i;
            }
            if sin_i > range.1 {
                range.1 = sin_i;
            }
            self.sin_integral_m.push(integral);
            self.sin_variation.push(variation);
            sin_prev = sin_i;
        });
        self.sin_range = range;
        // The running minimum's last value is the lowest cap.
        self.min_cap_mps = lowest_cap_mps;
        // Backwards: a sample ends its run unless the next one equals it (`!=` is `!(==)`).
        self.run_end.clear();
        self.run_end.resize(n, n - 1);
        let mut end = n - 1;
        let pairs = self.samples.windows(2).zip(self.run_end.iter_mut());
        for (i, (pair, run_end)) in pairs.enumerate().rev() {
            if pair[1] != pair[0] {
                end = i;
            }
            *run_end = end;
        }
        self.start_s_m = start_s_m;
        self.inv_spacing = 1.0 / spacing_m;
        self.spacing_m = spacing_m;
        // n ≥ 2.
        self.last_interval = IndexCap::new(n - 2);
        self.last_index = IndexCap::new(n - 1);
    }

    /// Route position of the first sample [m].
    pub fn start_s_m(&self) -> f64 {
        self.start_s_m
    }

    /// The lowest cap over the resampled stretch [m/s].
    pub fn min_cap_mps(&self) -> f64 {
        self.min_cap_mps
    }

    /// Lowest and highest `sin θ` anywhere on the table [-] (the interpolation stays within).
    pub fn sin_range(&self) -> (f64, f64) {
        self.sin_range
    }

    /// `∫ sin θ ds` [m] of the interpolated road from the start of the table to `s` [m]
    /// (`s` ≥ start; beyond the end the last sample holds, as in [`RoadTable::at`]).
    #[inline(always)]
    pub fn sin_integral_to_m(&self, s_m: f64) -> f64 {
        let n = self.samples.len();
        let x = (s_m - self.start_s_m).max(0.0);
        let u = x * self.inv_spacing;
        if n < 2 || u >= (n - 1) as f64 {
            let end = (n - 1) as f64 * self.spacing_m;
            return self.sin_integral_m[n - 1] + (x - end).max(0.0) * self.samples[n - 1].1;
        }
        // u ∈ [0, n − 1) here: `⌊u⌋ ≤ n − 2`, by one conversion (`grid_index`).
        let i = floor_index(u, self.last_interval) as usize;
        let f = u - i as f64;
        let &[(_, a), (_, b)] = &self.samples[i..i + 2] else {
            unreachable!("a slice of two")
        };
        let sin_s = a + (b - a) * f;
        self.sin_integral_m[i] + 0.5 * (a + sin_s) * f * self.spacing_m
    }

    /// Total variation of `sin θ` [-] from the start of the table to `s` [m] (rounded up to
    /// the next sample).
    pub fn sin_variation_to(&self, s_m: f64) -> f64 {
        self.sin_variation[self.ceil_index(s_m)]
    }

    /// A bound of the total variation of `sin θ` [-] between `from` and `to` [m]
    /// (`from ≤ to`; widened to the samples around them, and against rounding).
    pub fn sin_variation_between(&self, from_s_m: f64, to_s_m: f64) -> f64 {
        let (lo, hi) = (
            self.sin_variation[self.floor_index(from_s_m)],
            self.sin_variation[self.ceil_index(to_s_m)],
        );
        (hi - lo).max(0.0) * (1.0 + 1e-12) + 1e-15 * hi.abs()
    }

    /// Index of the sample at or before `s` [m] (`⌊·⌋`), clamped into the table.
    #[inline(always)]
    fn floor_index(&self, s_m: f64) -> usize {
        // The clamp before the conversion: the same index as clamping `⌊u⌋` (NaN mapped to 0),
        // by one conversion (`grid_index`), as in [`RoadTable::at`].
        floor_index((s_m - self.start_s_m) * self.inv_spacing, self.last_index) as usize
    }

    /// Index of the sample at or after `s` [m] (`⌈·⌉`), clamped into the table.
    #[inline(always)]
    fn ceil_index(&self, s_m: f64) -> usize {
        let u_raw = (s_m - self.start_s_m) * self.inv_spacing;
        let u = u_raw.max(0.0).min(self.last_index.get());
        // `⌈u⌉` for u ∈ [0, last] without the library call: the truncation, plus one below a
        // fraction.
        let i = floor_index(u_raw, self.last_index);
        (i + u32::from(f64::from(i) < u)) as usize
    }

    /// `(cap, sin θ)` if the road is the same everywhere in `[s_a, s_b]` [m] (`s_a ≤ s_b`).
    #[inline]
    pub fn uniform_over(&self, s_a_m: f64, s_b_m: f64) -> Option<(f64, f64)> {
        self.uniform_from(s_a_m, self.uniform_end(s_b_m))
    }

    /// The end index for [`RoadTable::uniform_from`] of a stretch ending at `s_b` [m].
    #[inline]
    pub fn uniform_end(&self, s_b_m: f64) -> UniformEnd {
        UniformEnd(self.ceil_index(s_b_m))
    }

    /// [`RoadTable::uniform_over`] with the end index computed once: `(cap, sin θ)` if the road
    /// is the same everywhere from `s_a` [m] to the end.
    #[inline(always)]
    pub fn uniform_from(&self, s_a_m: f64, end: UniformEnd) -> Option<(f64, f64)> {
        let ia = self.floor_index(s_a_m);
        (self.run_end[ia] >= end.0).then_some(self.samples[ia])
    }

    /// `(cap [m/s], sin θ)` at route position `s` [m], interpolated; clamped at the ends.
    #[inline(always)]
    pub fn at(&self, s_m: f64) -> (f64, f64) {
        let n = self.samples.len();
        if n < 2 {
            return self.samples[0];
        }
        let u_raw = (s_m - self.start_s_m) * self.inv_spacing;
        let u = u_raw.max(0.0);
        // The clamp before the conversion: the same index as `min(⌊u⌋, n − 2)` (NaN mapped to
        // 0 by `max`), by one conversion (`grid_index`).
        let i = floor_index(u_raw, self.last_interval);
        // `f64::from` of the `u32`: the value of `i as f64`, by a cheaper conversion.
        let f = (u - f64::from(i)).min(1.0);
        let i = i as usize;
        // The cell's two samples by one bounds check (of the pair's slice).
        let &[a, b] = &self.samples[i..i + 2] else {
            unreachable!("a slice of two")
        };
        (a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f)
    }
}

/// End index of a stretch of a [`RoadTable`] (see [`RoadTable::uniform_from`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UniformEnd(usize);

/// What a predicted lead is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LeadSource {
    /// A vehicle ahead in the lane.
    Vehicle,
    /// A red (or stoppable yellow) signal's stop line, as a stopped lead.
    StopLine,
}

/// A lead predicted at constant acceleration, speed clamped at ≥ 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeadPrediction {
    /// Bumper-to-bumper gap from the ego's front at t = 0 [m].
    pub gap0_m: f64,
    /// Speed [m/s].
    pub v_mps: f64,
    /// Acceleration [m/s²].
    pub a_mps2: f64,
    /// Vehicle or stop line.
    pub source: LeadSource,
}

impl LeadPrediction {
    /// A stopped obstacle at `gap0_m` [m].
    pub fn stopped(gap0_m: f64, source: LeadSource) -> Self {
        Self {
            gap0_m,
            v_mps: 0.0,
            a_mps2: 0.0,
            source,
        }
    }

    /// Lead's rear position relative to the ego's front at t = 0 [m], and its speed [m/s], at
    /// time `t` [s].
    #[inline]
    pub fn at(&self, t_s: f64) -> (f64, f64) {
        let (v, a) = (self.v_mps, self.a_mps2);
        if a < 0.0 {
            let t_stop = v / -a;
            if t_s >= t_stop {
                return (self.gap0_m + 0.5 * v * t_stop, 0.0);
            }
        }
        (
            self.gap0_m + v * t_s + 0.5 * a * t_s * t_s,
            (v + a * t_s).max(0.0),
        )
    }
}

/// Required gap [m] to a lead at ego speed `v` [m/s]: `s0 + τ·v` behind a vehicle (constant
/// time headway, also when it stands: it may move off, and the gap invariant is then the same
/// everywhere), `s0 + v²/(2·b_stop)` before a stop line (the ego can always still stop at
/// `b_stop` before it; a time headway to a line that never moves would only let the ego creep
/// toward it asymptotically).
#[inline]
pub fn required_gap_m(lead: &LeadPrediction, v_mps: f64, following: &FollowingParams) -> f64 {
    let (lin, quad) = spacing_coefficients(lead, following);
    let v = v_mps.max(0.0);
    following.standstill_gap_m + lin * v + quad * v * v
}

/// `(linear [s], quadratic [s²/m])` coefficients of the spacing policy beyond `s0`.
#[inline]
fn spacing_coefficients(lead: &LeadPrediction, following: &FollowingParams) -> (f64, f64) {
    match lead.source {
        LeadSource::Vehicle => (following.time_headway_s, 0.0),
        LeadSource::StopLine => (0.0, 0.5 / following.stop_line_decel_mps2),
    }
}

/// The gap constraint `gap(t) ≥ required_gap(v_ego(t))` to one predicted lead, with the
/// initial-deficit relief described in the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GapConstraint {
    /// The predicted lead.
    pub lead: LeadPrediction,
    /// Gap deficit at t = 0 [m] (≥ 0), restored linearly over the horizon.
    relief_m: f64,
    inv_horizon: f64,
}

impl GapConstraint {
    /// Constraint for `lead`, given the ego speed now [m/s] and the horizon [s].
    pub fn new(
        lead: LeadPrediction,
        ego_v0_mps: f64,
        horizon_s: f64,
        following: &FollowingParams,
    ) -> Self {
        let relief_m = (required_gap_m(&lead, ego_v0_mps, following) - lead.gap0_m).max(0.0);
        Self {
            lead,
            relief_m,
            inv_horizon: 1.0 / horizon_s,
        }
    }

    /// The furthest the ego may be at time `t` [s] (in m travelled since t = 0) *minus* the
    /// speed-dependent part of the spacing: the constraint is
    /// `s_ego + (required_gap(v_ego) − s0) ≤ allowed_front_m(t)`.
    #[inline]
    pub fn allowed_front_m(&self, t_s: f64, following: &FollowingParams) -> f64 {
        let (lead_s, _) = self.lead.at(t_s);
        let relief = self.relief_m * (1.0 - t_s * self.inv_horizon).max(0.0);
        lead_s + relief - following.standstill_gap_m
    }

    /// Whether the ego at `ego_s_m` [m, travelled since t = 0] with speed `ego_v_mps` [m/s]
    /// keeps the gap at time `t` [s].
    #[inline]
    pub fn satisfied(
        &self,
        t_s: f64,
        ego_s_m: f64,
        ego_v_mps: f64,
        following: &FollowingParams,
    ) -> bool {
        let extra = required_gap_m(&self.lead, ego_v_mps, following) - following.standstill_gap_m;
        ego_s_m + extra <= self.allowed_front_m(t_s, following) + GAP_TOLERANCE_M
    }
}

/// All gap constraints of a lane tabulated at the horizon's samples `t_k = k·Δt`, `k = 1…N`.
/// Its buffers are reused from lane to lane and tick to tick ([`GapTable::rebuild`]).
#[derive(Debug, Clone, Default)]
pub struct GapTable {
    samples: usize,
    /// `allowed_front_m` per lead and sample, lead-major.
    allowed: Vec<f64>,
    /// Spacing coefficients per lead.
    coefficients: Vec<(f64, f64)>,
    /// Per lead, the lower convex hull of the points `(t_k, allowed_k)`, concatenated.
    hull: Vec<(f64, f64)>,
    /// End of each lead's hull in `hull`.
    hull_end: Vec<usize>,
    /// A speed up to which [`GapTable::surely_satisfied`] holds [m/s] (−∞: none found).
    sure_speed_mps: f64,
    /// Single-lead tables of the constraints tabulated since [`GapTable::forget_leads`], the
    /// first `rows_used` valid, with the bits of their inputs: a lead planned for in two lanes
    /// of a tick (the corridor while straddling) is tabulated once.
    rows: Vec<(RowKey, GapTable)>,
    rows_used: usize,
}

/// The inputs of one lead's rows of a [`GapTable`], by their bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct RowKey {
    constraint: [u64; 5],
    stop_line: bool,
    samples: usize,
    dt_bits: u64,
}

impl RowKey {
    fn of(c: &GapConstraint, samples: usize, dt_s: f64) -> Self {
        Self {
            constraint: [
                c.lead.gap0_m.to_bits(),
                c.lead.v_mps.to_bits(),
                c.lead.a_mps2.to_bits(),
                c.relief_m.to_bits(),
                c.inv_horizon.to_bits(),
            ],
            stop_line: c.lead.source == LeadSource::StopLine,
            samples,
            dt_bits: dt_s.to_bits(),
        }
    }
}

/// Margin of the sufficient gap test [m]: far above the rounding of the positions (≈1e-13 m)
/// and far below anything that matters.
const GAP_SUFFICIENT_MARGIN_M: f64 = 1e-6;

impl GapTable {
    /// Tabulates `constraints` at `N = samples` steps of `dt_s`.
    pub fn new(
        constraints: &[GapConstraint],
        samples: usize,
        dt_s: f64,
        following: &FollowingParams,
    ) -> Self {
        let mut t = Self::default();
        t.rebuild(constraints.iter().copied(), samples, dt_s, following);
        t
    }

    /// Forgets the single-lead tables remembered by [`GapTable::rebuild`] (the buffers are
    /// kept); needed whenever the [`FollowingParams`] change, done once per tick.
    pub fn forget_leads(&mut self) {
        self.rows_used = 0;
    }

    /// [`GapTable::new`] into this table's buffers. Each constraint's rows are tabulated once
    /// until [`GapTable::forget_leads`] (`following` must stay the same until then) and
    /// copied: a table is the concatenation of its single-lead tables, and the speed of the
    /// sufficient test the lowest of theirs (the test is monotone in the speed and holds
    /// for a table iff it holds for each of its leads, so the bisection of the whole table
    /// ends where the lowest of the single-lead bisections does).
    pub fn rebuild(
        &mut self,
        constraints: impl Iterator<Item = GapConstraint>,
        samples: usize,
        dt_s: f64,
        following: &FollowingParams,
    ) {
        self.samples = samples;
        self.allowed.clear();
        self.coefficients.clear();
        self.hull.clear();
        self.hull_end.clear();
        self.sure_speed_mps = f64::NEG_INFINITY;
        let mut sure_speed_mps = f64::INFINITY;
        for c in constraints {
            let key = RowKey::of(&c, samples, dt_s);
            let used = &self.rows[..self.rows_used];
            let i = match used.iter().position(|(k, _)| *k == key) {
                Some(i) => i,
                None => {
                    if self.rows_used == self.rows.len() {
                        self.rows.push((key, GapTable::default()));
                    }
                    let (k, row) = &mut self.rows[self.rows_used];
                    *k = key;
                    row.tabulate(std::iter::once(c), samples, dt_s, following);
                    self.rows_used += 1;
                    self.rows_used - 1
                }
            };
            let row = &self.rows[i].1;
            self.allowed.extend_from_slice(&row.allowed);
            self.coefficients.extend_from_slice(&row.coefficients);
            let start = self.hull.len();
            self.hull.extend_from_slice(&row.hull);
            self.hull_end
                .extend(row.hull_end.iter().map(|&e| start + e));
            sure_speed_mps = sure_speed_mps.min(row.sure_speed_mps);
        }
        if !self.coefficients.is_empty() {
            self.sure_speed_mps = sure_speed_mps;
        }
    }

    /// Tabulates `constraints` afresh (what [`GapTable::rebuild`] assembles from single-lead
    /// tables).
    fn tabulate(
        &mut self,
        constraints: impl Iterator<Item = GapConstraint>,
        samples: usize,
        dt_s: f64,
        following: &FollowingParams,
    ) {
        self.samples = samples;
        self.allowed.clear();
        self.coefficients.clear();
        self.hull.clear();
        self.hull_end.clear();
        for c in constraints {
            let first = self.allowed.len();
            // `k as f64` by counters (see `RoadTable::rebuild`: `k ≤ samples`, the length of
            // `allowed`, so `k < 2^53` and every count is exact).
            let mut k_f64 = 0.0;
            self.allowed.extend((1..samples + 1).map(|_| {
                k_f64 += 1.0;
                c.allowed_front_m(k_f64 * dt_s, following)
            }));
            self.coefficients
                .push(spacing_coefficients(&c.lead, following));
            // Lower hull (monotone chain; the times are ascending).
            let start = self.hull.len();
            let mut k_f64 = 0.0;
            for k in 1..samples + 1 {
                k_f64 += 1.0;
                let p = (k_f64 * dt_s, self.allowed[first + k - 1]);
                while self.hull.len() >= start + 2 {
                    let (a, b) = (
                        self.hull[self.hull.len() - 2],
                        self.hull[self.hull.len() - 1],
                    );
                    // Drop b if it lies on or above the segment a–p.
                    if (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0) <= 0.0 {
                        self.hull.pop();
                    } else {
                        break;
                    }
                }
                self.hull.push(p);
            }
            self.hull_end.push(self.hull.len());
        }
        // The test is monotone in the speed (the travel bound and the spacing both grow with
        // it): bisect once per table for the speed up to which it holds, with twice the
        // margin so that every lower speed passes with at least the margin.
        self.sure_speed_mps = f64::NEG_INFINITY;
        if !self.coefficients.is_empty() && self.surely_at(0.0, 2.0) {
            let (mut lo, mut hi) = (0.0, 100.0);
            if self.surely_at(hi, 2.0) {
                lo = hi;
            } else {
                // 100 m/s / 2¹²: to 2.4 cm/s (a lower sure speed only sends a few more
                // candidates to the sample checks).
                for _ in 0..12 {
                    let mid = 0.5 * (lo + hi);
                    if self.surely_at(mid, 2.0) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
            }
            self.sure_speed_mps = lo;
        }
    }

    /// `min_k (allowed_k − v·t_k)` of lead `i` [m], from its lower hull (within rounding).
    fn min_allowed_minus_travel_m(&self, i: usize, v_mps: f64) -> f64 {
        let start = if i == 0 { 0 } else { self.hull_end[i - 1] };
        let h = &self.hull[start..self.hull_end[i]];
        // The values along the hull are convex in the vertex index: find the first vertex whose
        // next edge rises at least as fast as `v` (slopes ascend along a lower hull).
        let (mut lo, mut hi) = (0usize, h.len() - 1);
        while lo < hi {
            let mid = (lo + hi) / 2;
            let (a, b) = (h[mid], h[mid + 1]);
            if b.1 - a.1 >= v_mps * (b.0 - a.0) {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        // Neighbours too, against rounding in the slope comparisons.
        let lo_i = lo.saturating_sub(1);
        let hi_i = (lo + 1).min(h.len() - 1);
        h[lo_i..=hi_i]
            .iter()
            .map(|&(t, a)| a - v_mps * t)
            .fold(f64::INFINITY, f64::min)
    }

    /// A sufficient O(leads · log N) test that a trajectory starting at the ego (`s(0) = 0`)
    /// with speed never above `v_max_mps` [m/s] keeps every gap at every sample: then
    /// `s_k ≤ v_max·t_k`, and the spacing grows with speed. `false` means "not shown", not
    /// "violated".
    #[inline]
    pub fn surely_satisfied(&self, v_max_mps: f64) -> bool {
        v_max_mps <= self.sure_speed_mps && v_max_mps >= 0.0
    }

    /// The test of [`GapTable::surely_satisfied`] at one speed, with `margin_factor` times the
    /// margin.
    fn surely_at(&self, v_max_mps: f64, margin_factor: f64) -> bool {
        if !(v_max_mps.is_finite() && v_max_mps >= 0.0) {
            return false;
        }
        let v = v_max_mps;
        self.coefficients
            .iter()
            .enumerate()
            .all(|(i, &(lin, quad))| {
                self.min_allowed_minus_travel_m(i, v)
                    >= lin * v + quad * v * v - GAP_TOLERANCE_M
                        + margin_factor * GAP_SUFFICIENT_MARGIN_M
            })
    }

    /// No constraints.
    pub fn is_empty(&self) -> bool {
        self.allowed.is_empty()
    }

    /// Whether the ego at `s` [m travelled] and `v` [m/s] keeps every gap at sample `k` (1…N).
    #[inline(always)]
    pub fn satisfied(&self, k: usize, ego_s_m: f64, ego_v_mps: f64) -> bool {
        let v = ego_v_mps.max(0.0);
        let mut idx = k - 1;
        for &(lin, quad) in &self.coefficients {
            let a = self.allowed[idx];
            // Written as a negation so that a NaN fails, as it does in `all(… <= a)`.
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if !(ego_s_m + lin * v + quad * v * v - GAP_TOLERANCE_M <= a) {
                return false;
            }
            idx += self.samples;
        }
        true
    }
}

/// Acceleration and jerk limits, `a ∈ [a_min, a_max]`, `|j| ≤ j_max`.
#[inline]
pub fn within_dynamic_limits(a_mps2: f64, jerk_mps3: f64, limits: &LimitParams) -> bool {
    SampleLimits::new(limits, 0.0).dynamic_ok(a_mps2, jerk_mps3)
}

/// Effective speed cap at time `t` [s]: `v_cap`, relaxed to a descent at `|a_min|/2` from an
/// initial speed already above it.
#[inline]
pub fn relaxed_cap_mps(cap_mps: f64, ego_v0_mps: f64, t_s: f64, limits: &LimitParams) -> f64 {
    SampleLimits::new(limits, ego_v0_mps).relaxed_cap_mps(cap_mps, t_s)
}

/// The per-sample road checks' thresholds ([`within_dynamic_limits`], [`relaxed_cap_mps`]),
/// worked out once for a loop over samples: the same expressions of the same operands, so
/// the same bits (`v0 + 0.5·a_min·t` is `v0 + (0.5·a_min)·t`, evaluated left to right).
#[derive(Debug, Clone, Copy)]
pub struct SampleLimits {
    /// `a_min − TOLERANCE` [m/s²].
    accel_lo_mps2: f64,
    /// `a_max + TOLERANCE` [m/s²].
    accel_hi_mps2: f64,
    /// `j_max + TOLERANCE` [m/s³].
    jerk_abs_hi_mps3: f64,
    /// `0.5·a_min` [m/s²].
    half_accel_min_mps2: f64,
    /// The ego's initial speed [m/s] (the start of the relaxed cap's descent).
    ego_v0_mps: f64,
}

impl SampleLimits {
    /// The thresholds of `limits` for an ego starting at `ego_v0_mps` [m/s].
    #[inline(always)]
    pub fn new(limits: &LimitParams, ego_v0_mps: f64) -> Self {
        Self {
            accel_lo_mps2: limits.accel_min_mps2 - TOLERANCE,
            accel_hi_mps2: limits.accel_max_mps2 + TOLERANCE,
            jerk_abs_hi_mps3: limits.jerk_max_mps3 + TOLERANCE,
            half_accel_min_mps2: 0.5 * limits.accel_min_mps2,
            ego_v0_mps,
        }
    }

    /// [`within_dynamic_limits`].
    #[inline(always)]
    pub fn dynamic_ok(&self, a_mps2: f64, jerk_mps3: f64) -> bool {
        a_mps2 >= self.accel_lo_mps2
            && a_mps2 <= self.accel_hi_mps2
            && jerk_mps3.abs() <= self.jerk_abs_hi_mps3
    }

    /// Whether an acceleration [m/s²] is not outside `[a_min − tol, a_max + tol]` (a NaN
    /// passes, as it does `a < a_min − tol || a > a_max + tol` negated).
    #[inline(always)]
    pub fn accel_ok(&self, a_mps2: f64) -> bool {
        !(a_mps2 < self.accel_lo_mps2 || a_mps2 > self.accel_hi_mps2)
    }

    /// [`relaxed_cap_mps`] at time `t_s` [s].
    #[inline(always)]
    pub fn relaxed_cap_mps(&self, cap_mps: f64, t_s: f64) -> f64 {
        let descent_mps = self.ego_v0_mps + self.half_accel_min_mps2 * t_s;
        // `cap.max(descent)` by one comparison (a NaN cap gives the descent, as `max` does; the
        // descent of a finite state is never NaN).
        if cap_mps >= descent_mps {
            cap_mps
        } else {
            descent_mps
        }
    }
}

/// A signal's stop line as a stopped lead, when the ego must stop for it.
///
/// Red: always (the ego must not pass a red stop line). Yellow: if the ego can stop at least
/// `s0` before the line at no more than `|a_min|`; otherwise it proceeds. Green: no constraint.
/// Stop lines behind the ego's front bumper are ignored (it has passed them).
pub fn stop_line_lead(
    signal: &SignalObservation,
    ego_front_s_m: f64,
    ego_v_mps: f64,
    limits: &LimitParams,
    following: &FollowingParams,
) -> Option<LeadPrediction> {
    let gap = signal.stop_line_s_m - ego_front_s_m;
    if gap < 0.0 {
        return None;
    }
    let must_stop = match signal.state {
        SignalState::Red => true,
        SignalState::Yellow => {
            let stopping = ego_v_mps * ego_v_mps / (2.0 * -limits.accel_min_mps2);
            stopping <= gap - following.standstill_gap_m
        }
        SignalState::Green => false,
    };
    must_stop.then(|| LeadPrediction::stopped(gap, LeadSource::StopLine))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(s: f64, lim: f64, k: f64, g: f64) -> PreviewPoint {
        PreviewPoint {
            s_m: s,
            speed_limit_mps: lim,
            curvature_per_m: k,
            grade_rad: g,
        }
    }

    #[test]
    fn cap_shortcut_gives_the_bits_of_the_square_root() {
        // Curvatures from straight to tight, limits from walking pace to a motorway, and the
        // boundary where the curve cap equals the limit.
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut rng = |lo: f64, hi: f64| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            lo + (hi - lo) * ((x >> 11) as f64 / (1u64 << 53) as f64)
        };
        for _ in 0..20_000 {
            let (limit, a_lat) = (rng(0.0, 45.0), rng(0.5, 4.0));
            let boundary = a_lat / (limit * limit);
            for k in [
                rng(-0.02, 0.02),
                boundary,
                boundary * (1.0 + 1e-15),
                boundary * (1.0 - 1e-15),
                -boundary,
            ] {
                let full = limit.min(curvature_speed_cap_mps(k, a_lat));
                assert_eq!(speed_cap_mps(limit, k, a_lat).to_bits(), full.to_bits());
            }
        }
    }

    #[test]
    fn cap_is_min_of_limit_and_curve() {
        assert_eq!(speed_cap_mps(30.0, 0.0, 2.0), 30.0);
        // R = 200 m, a_lat = 2 → 20 m/s.
        assert!((speed_cap_mps(30.0, 1.0 / 200.0, 2.0) - 20.0).abs() < 1e-12);
        assert!((speed_cap_mps(30.0, -1.0 / 200.0, 2.0) - 20.0).abs() < 1e-12);
    }

    /// The cursor's walk ahead gives, bit for bit, what `at` gives at each position: previews
    /// of one point, of points sharing a position, tables starting before, inside and after the
    /// preview, spacings that put samples exactly on points.
    #[test]
    fn walk_ahead_is_at_bit_for_bit() {
        let mut rng = crate::testing::XorShift64::new(0x9e37_79b9_7f4a_7c15);
        let mut uniform = |lo: f64, hi: f64| rng.uniform(lo, hi);
        let bits = |r: RoadSample| [r.cap_mps, r.speed_limit_mps, r.sin_grade].map(f64::to_bits);
        let mut on_points = 0;
        for case in 0..400 {
            let n = 1 + case % 7;
            let mut s = uniform(-50.0, 50.0).round();
            let pts: Vec<PreviewPoint> = (0..n)
                .map(|i| {
                    // Every third case has points 10 m apart (samples land on them), every
                    // fifth point repeats the position before it.
                    if i > 0 && i % 5 != 0 {
                        s += if case % 3 == 0 {
                            10.0
                        } else {
                            uniform(0.5, 80.0)
                        };
                    }
                    pt(
                        s,
                        uniform(5.0, 35.0),
                        uniform(-0.02, 0.02),
                        uniform(-0.08, 0.08),
                    )
                })
                .collect();
            let start = uniform(-120.0, s + 40.0).round();
            let spacing = [0.5, 1.0, 2.5, uniform(0.1, 7.0)][case % 4];
            let count = 1 + (uniform(0.0, 300.0) as usize);
            let mut expected = PreviewCursor::new(&pts, 2.0);
            let mut seen = 0;
            PreviewCursor::new(&pts, 2.0).for_each_ahead(start, spacing, count, |i, r| {
                assert_eq!(i, seen, "case {case}");
                let s_i = start + i as f64 * spacing;
                on_points += usize::from(pts.iter().any(|p| p.s_m == s_i));
                assert_eq!(bits(r), bits(expected.at(s_i)), "case {case}, sample {i}");
                seen += 1;
            });
            assert_eq!(seen, count, "case {case}");
        }
        // Samples exactly on points, where the walk changes segment, occur.
        assert!(on_points > 100, "{on_points}");
    }

    /// `at` and `sin_integral_to_m` read the two samples of the cell the position is in
    /// (`min(⌊u⌋, n − 2)` and the next, by the pair's slice): bit for bit what indexing the
    /// two samples of that cell apart gives, at and between the samples, before the start,
    /// beyond the end and for non-finite positions.
    #[test]
    fn cell_lookups_read_the_two_samples_of_the_cell() {
        let pts = [
            pt(0.0, 30.0, 0.0, 0.0),
            pt(35.0, 28.0, 0.004, 0.02),
            pt(70.0, 30.0, 0.012, -0.03),
            pt(130.0, 22.0, 0.0, 0.05),
            pt(190.0, 25.0, 0.002, -0.01),
        ];
        let t = RoadTable::new(&pts, 2.0, 3.0, 180.0, 1.5);
        let n = t.samples.len();
        let cell = |u: f64| ((u.max(0.0).floor() as usize).min(n - 2), u.max(0.0));
        let mut positions: Vec<f64> = (-40..=1600).map(|i| 3.0 + 0.1375 * f64::from(i)).collect();
        positions.extend((0..n).map(|i| 3.0 + 1.5 * i as f64));
        positions.extend([f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.0, 1e300]);
        for &s in &positions {
            let (i, u) = cell((s - t.start_s_m) * t.inv_spacing);
            let f = (u - i as f64).min(1.0);
            let (a, b) = (t.samples[i], t.samples[i + 1]);
            let expected = (a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f);
            let got = t.at(s);
            assert_eq!(got.0.to_bits(), expected.0.to_bits(), "cap at {s}");
            assert_eq!(got.1.to_bits(), expected.1.to_bits(), "sin θ at {s}");
            let u = (s - t.start_s_m).max(0.0) * t.inv_spacing;
            if u < (n - 1) as f64 {
                let (i, _) = cell(u);
                let f = u - i as f64;
                let (a, b) = (t.samples[i].1, t.samples[i + 1].1);
                let expected =
                    t.sin_integral_m[i] + 0.5 * (a + (a + (b - a) * f)) * f * t.spacing_m;
                assert_eq!(
                    t.sin_integral_to_m(s).to_bits(),
                    expected.to_bits(),
                    "∫ to {s}"
                );
            }
        }
        // The table varies, so a lookup of another cell's samples would show.
        assert!(t.samples.windows(2).filter(|w| w[0] != w[1]).count() > n / 2);
    }

    /// `uniform_over` is `Some` exactly when every sample from the one at or before `s_a` to
    /// the one at or after `s_b` is the same (the runs the table keeps).
    #[test]
    fn uniform_stretches_are_those_of_equal_samples() {
        // Flat stretches and a curve between them, a limit drop, a grade at the end.
        let pts = [
            pt(0.0, 30.0, 0.0, 0.0),
            pt(40.0, 30.0, 0.0, 0.0),
            pt(60.0, 30.0, 0.01, 0.0),
            pt(80.0, 30.0, 0.0, 0.0),
            pt(120.0, 20.0, 0.0, 0.0),
            pt(160.0, 20.0, 0.0, 0.03),
        ];
        let t = RoadTable::new(&pts, 2.0, 0.0, 200.0, 1.0);
        let n = t.samples.len();
        let (mut some, mut none) = (0, 0);
        for a in 0..n {
            for b in a..n {
                let expected = t.samples[a..=b].iter().all(|x| *x == t.samples[a]);
                let got = t.uniform_over(a as f64, b as f64);
                assert_eq!(got.is_some(), expected, "{a}..={b}");
                if expected {
                    some += 1;
                } else {
                    none += 1;
                }
            }
        }
        assert!(some > 1000 && none > 1000, "{some} {none}");
    }

    #[test]
    fn cursor_interpolates_and_takes_lower_limit() {
        let pts = [
            pt(0.0, 30.0, 0.0, 0.0),
            pt(100.0, 20.0, 0.01, 0.02),
            pt(200.0, 20.0, 0.0, 0.0),
        ];
        let mut c = PreviewCursor::new(&pts, 2.0);
        let r = c.at(50.0);
        assert_eq!(r.speed_limit_mps, 20.0);
        assert!((r.cap_mps - (2.0f64 / 0.005).sqrt().min(20.0)).abs() < 1e-12);
        assert!((r.sin_grade - 0.01f64.sin()).abs() < 1e-9);
        assert_eq!(c.at(-10.0).speed_limit_mps, 30.0);
        assert_eq!(c.at(500.0).speed_limit_mps, 20.0);
        // Going backwards restarts the search.
        assert!((c.at(150.0).sin_grade - 0.01f64.sin()).abs() < 1e-9);
        assert!((c.at(10.0).sin_grade - 0.002f64.sin()).abs() < 1e-9);
    }

    #[test]
    fn braking_lead_stops_and_stays() {
        let l = LeadPrediction {
            gap0_m: 10.0,
            v_mps: 30.0,
            a_mps2: -3.0,
            source: LeadSource::Vehicle,
        };
        assert_eq!(l.at(10.0), (10.0 + 150.0, 0.0));
        assert_eq!(l.at(20.0), (160.0, 0.0));
        let (s, v) = l.at(5.0);
        assert!((s - (10.0 + 150.0 - 37.5)).abs() < 1e-12 && (v - 15.0).abs() < 1e-12);
    }

    #[test]
    fn gap_deficit_is_relieved_then_restored() {
        let f = FollowingParams::default();
        let lead = LeadPrediction {
            gap0_m: 20.0,
            v_mps: 20.0,
            a_mps2: 0.0,
            source: LeadSource::Vehicle,
        };
        // Needs 32 m at 20 m/s: 12 m short now.
        let c = GapConstraint::new(lead, 20.0, 10.0, &f);
        assert!(c.satisfied(0.0, 0.0, 20.0, &f));
        assert!(!c.satisfied(10.0, 200.0, 20.0, &f));
        assert!(c.satisfied(10.0, 188.0, 20.0, &f));
    }

    #[test]
    fn red_and_stoppable_yellow_are_stop_lines() {
        let (l, f) = (LimitParams::default(), FollowingParams::default());
        let sig = |state| SignalObservation {
            stop_line_s_m: 100.0,
            state,
            time_to_change_s: 3.0,
        };
        assert!(stop_line_lead(&sig(SignalState::Red), 0.0, 30.0, &l, &f).is_some());
        assert!(stop_line_lead(&sig(SignalState::Green), 0.0, 10.0, &l, &f).is_none());
        // 10 m/s: stops in 16.7 m → stop. 30 m/s: needs 150 m → go.
        assert!(stop_line_lead(&sig(SignalState::Yellow), 0.0, 10.0, &l, &f).is_some());
        assert!(stop_line_lead(&sig(SignalState::Yellow), 0.0, 30.0, &l, &f).is_none());
        assert!(stop_line_lead(&sig(SignalState::Red), 101.0, 30.0, &l, &f).is_none());
    }

    #[test]
    fn sure_gap_test_implies_every_sample_passes() {
        use crate::trajectory::SpeedTrajectory;
        let f = FollowingParams::default();
        let mut x: u64 = 0x1234_5678_9abc_def1;
        let mut rng = |lo: f64, hi: f64| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            lo + (hi - lo) * ((x >> 11) as f64 / (1u64 << 53) as f64)
        };
        let (mut sure, mut total) = (0, 0);
        for case in 0..2000 {
            let v0 = rng(0.0, 33.0);
            let leads = [
                LeadPrediction {
                    gap0_m: rng(-2.0, 120.0),
                    v_mps: rng(0.0, 34.0),
                    a_mps2: rng(-3.0, 1.5),
                    source: LeadSource::Vehicle,
                },
                LeadPrediction::stopped(rng(5.0, 300.0), LeadSource::StopLine),
            ];
            let constraints: Vec<GapConstraint> = leads[..1 + case % 2]
                .iter()
                .map(|&l| GapConstraint::new(l, v0, 10.0, &f))
                .collect();
            let table = GapTable::new(&constraints, 100, 0.1, &f);
            let tr = SpeedTrajectory::velocity_keeping(
                v0,
                rng(-2.0, 1.5),
                (v0 + rng(-10.0, 6.0)).max(0.0),
                4.0 + (case % 7) as f64,
            );
            let v_max = tr.max_speed_until_end_mps() + 1e-6;
            let exact = (1..=100).all(|k| {
                let (s, v) = tr.position_speed(k as f64 * 0.1);
                table.satisfied(k, s, v)
            });
            if table.surely_satisfied(v_max) {
                assert!(exact, "case {case}: sure but a sample fails");
                sure += 1;
            }
            total += usize::from(exact);
        }
        // The test is not vacuous: it is sure for a good share of the feasible cases.
        assert!(sure * 4 > total, "sure {sure} of {total} feasible");
    }

    #[test]
    fn tables_assembled_from_remembered_leads_have_the_bits_of_fresh_ones() {
        let f = FollowingParams::default();
        let mut x: u64 = 0x0fed_cba9_8765_4321;
        let mut rng = |lo: f64, hi: f64| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            lo + (hi - lo) * ((x >> 11) as f64 / (1u64 << 53) as f64)
        };
        let bits = |t: &GapTable| {
            let mut b: Vec<u64> = t.allowed.iter().map(|a| a.to_bits()).collect();
            b.extend(
                t.coefficients
                    .iter()
                    .flat_map(|c| [c.0.to_bits(), c.1.to_bits()]),
            );
            b.extend(t.hull.iter().flat_map(|h| [h.0.to_bits(), h.1.to_bits()]));
            b.extend(t.hull_end.iter().map(|&e| e as u64));
            b.push(t.sure_speed_mps.to_bits());
            b
        };
        // One table reused as a tick reuses it: the leads of two lanes, then both together.
        let mut reused = GapTable::default();
        let mut multi_lead_finite = 0;
        for case in 0..500 {
            let v0 = rng(0.0, 33.0);
            let lead = |gap0_m: f64, v_mps: f64, a_mps2: f64| LeadPrediction {
                gap0_m,
                v_mps,
                a_mps2,
                source: LeadSource::Vehicle,
            };
            let a = GapConstraint::new(
                lead(rng(-2.0, 120.0), rng(0.0, 34.0), rng(-3.0, 1.5)),
                v0,
                10.0,
                &f,
            );
            let b = GapConstraint::new(
                lead(rng(-2.0, 120.0), rng(0.0, 34.0), rng(-3.0, 1.5)),
                v0,
                10.0,
                &f,
            );
            let stop = GapConstraint::new(
                LeadPrediction::stopped(rng(5.0, 300.0), LeadSource::StopLine),
                v0,
                10.0,
                &f,
            );
            reused.forget_leads();
            for lane in [vec![a, stop], vec![b, stop], vec![a, stop, b], vec![b, a]] {
                reused.rebuild(lane.iter().copied(), 100, 0.1, &f);
                let mut fresh = GapTable::default();
                fresh.tabulate(lane.iter().copied(), 100, 0.1, &f);
                assert_eq!(
                    bits(&reused),
                    bits(&fresh),
                    "case {case}, {} leads",
                    lane.len()
                );
                multi_lead_finite += usize::from(fresh.sure_speed_mps.is_finite());
            }
        }
        // The sufficient test's speed is found (not −∞) in a good share of the tables.
        assert!(multi_lead_finite > 200, "{multi_lead_finite} of 2000");
    }
}
