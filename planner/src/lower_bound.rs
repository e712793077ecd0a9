//! A tight lower bound of a candidate's Γ, in O(1) per candidate, so that Eco-Cruise never
//! sums the samples of a candidate that cannot beat a lane's best (bounds before integration):
//! velocity-keeping quartics and following quintics, held at `v_T` after `T`. It only ever
//! skips work: a candidate is skipped when its bound is at least the best Γ found, which a
//! candidate with a lower Γ can never be; what is summed is summed exactly as before, so the
//! decisions are bit for bit those of costing everything.
//!
//! Each term of Γ (see [`crate::cost`]) is bounded from below:
//!
//! - **fuel** `Σ F(v_k, a_k + g·sin θ_k)·Δt`, over pieces of samples — the polynomial part in
//!   one piece (velocity keeping) or [`FOLLOWING_PIECES`] of equal sample counts (following,
//!   whose speed changes more), and the held part — each with its own box of speeds and
//!   equivalent accelerations: `F ≥ p0 + p1·v + p2·a + p3·v·a` over the box
//!   ([`FuelTable::bilinear_minorant`]); summed, that needs `Σv`, `Σa`, `Σv·a` (closed forms of
//!   the polynomial over the piece's samples, from power sums of the sample times) and the grade
//!   part `g·Σ (p2 + p3·v_k)·sin θ_k·Δt = g·Σ w_k·x_k`, `w_k = p2/v_k + p3`, `x_k =
//!   v_k·sin θ_k·Δt`: at least `g·(w̄·X − ½·(w_max − w_min)·Σ|x_k|)`, where `X = Σ x_k` is
//!   `∫ sin θ ds` over the piece's distance (a prefix integral of the road) within a
//!   Riemann-sum error of `(v_max·Δt)·TV(sin θ) + max|sin θ|·Δt·TV(v)` (exact in the speed
//!   while held); at speeds near 0 the two grade terms are bounded apart;
//! - **progress** `Σ (v_cap,k − v_k)⁺·Δt ≥ v_cap,min·N·Δt − Σ v_k·Δt`;
//! - **comfort** `Σ j_k²·Δt` in closed form (the jerk is linear or quadratic in t);
//! - **terminal cost**: exact.
//!
//! Speed ranges: a quartic's at the ends and where `a = 0` (a quadratic); a quintic's at
//! evenly spaced times widened by `J·h²/8` (at an interior extreme `a = 0`).
//! [`held_tail_lower_bound_g`] bounds what the held samples after a given one add, for the
//! summation's stop test. The closed forms are sums in a different order than the samples',
//! so the bounds keep a margin of `1e-6 g + 1e-9` of the magnitudes involved against rounding.

use crate::cost::CostWeights;
use crate::feasibility::RoadTable;
use crate::fuel_table::{FuelTable, MinorantCells};
use crate::params::{GRAVITY_MPS2, sample_count_f64, sample_time_s};
use crate::trajectory::{Polynomial5, SpeedTrajectory};

/// Powers of t summed: `v·a` of a quintic is of degree 4 + 3.
const POWERS: usize = 8;

/// `S_p(K) = Σ_{k=1..K} t_k^p`, `t_k = k·Δt`, for `K = 0 … N`, `p = 0 … 7`.
#[derive(Debug, Clone, Default)]
pub struct PowerSums {
    samples: usize,
    dt_bits: u64,
    sums: Vec<[f64; POWERS]>,
    /// `(T bits, polynomial_samples(T))` of the candidates' durations, for these samples.
    durations: Vec<(u64, usize)>,
}

impl PowerSums {
    /// Makes the table hold the sums for `samples` steps of `dt_s` [s] (recomputed only when
    /// these change).
    pub fn prepare(&mut self, samples: usize, dt_s: f64) {
        if self.samples == samples && self.dt_bits == dt_s.to_bits() && !self.sums.is_empty() {
            return;
        }
        self.samples = samples;
        self.dt_bits = dt_s.to_bits();
        self.durations.clear();
        self.sums.clear();
        let mut acc = [0.0; POWERS];
        self.sums.push(acc);
        for k in 1..=samples {
            let t = k as f64 * dt_s;
            let mut tp = 1.0;
            for s in acc.iter_mut() {
                *s += tp;
                tp *= t;
            }
            self.sums.push(acc);
        }
    }

    fn get(&self, k: usize) -> &[f64; POWERS] {
        &self.sums[k]
    }

    /// Makes the table also hold [`polynomial_samples`] of each of the candidates' durations
    /// `durations_s` [s] (after [`PowerSums::prepare`]; recomputed only when they change):
    /// they depend on the parameters alone, and the bounds ask for them per candidate.
    pub fn prepare_durations(&mut self, durations_s: &[f64]) {
        let same = self.durations.len() == durations_s.len()
            && self
                .durations
                .iter()
                .zip(durations_s)
                .all(|(&(bits, _), t)| bits == t.to_bits());
        if same {
            return;
        }
        let dt_s = f64::from_bits(self.dt_bits);
        self.durations.clear();
        self.durations.extend(
            durations_s
                .iter()
                .map(|&t| (t.to_bits(), polynomial_samples(t, dt_s, self.samples))),
        );
    }

    /// [`polynomial_samples`]`(t_end_s, dt_s, n)`, from the table when it holds it.
    fn polynomial_samples(&self, t_end_s: f64, dt_s: f64, n: usize) -> usize {
        if self.samples == n && self.dt_bits == dt_s.to_bits() {
            let bits = t_end_s.to_bits();
            if let Some(&(_, k)) = self.durations.iter().find(|(b, _)| *b == bits) {
                return k;
            }
        }
        polynomial_samples(t_end_s, dt_s, n)
    }
}

/// Samples `k = 1 … N` (of `dt_s` [s]) on the polynomial part of a candidate lasting `t_end_s`
/// [s] (`t_k ≤ T`, as the summation decides it); the rest are held.
fn polynomial_samples(t_end_s: f64, dt_s: f64, n: usize) -> usize {
    let mut k_poly = (t_end_s / dt_s).max(0.0) as usize;
    k_poly = k_poly.min(n);
    while k_poly < n && (k_poly + 1) as f64 * dt_s <= t_end_s {
        k_poly += 1;
    }
    while k_poly > 0 && k_poly as f64 * dt_s > t_end_s {
        k_poly -= 1;
    }
    k_poly
}

/// The fuel-table minorants by the grid cells they cover ([`FuelTable::minorant_cells`]):
/// candidates reach the same few boxes of cells, tick after tick, and a minorant costs a pass
/// over every corner of its box. A minorant is a function of the table and its cells alone, so
/// a remembered one has the bits of one computed afresh; the memo is only valid for the one
/// table it was filled from (the owner clears it when the table may differ). A direct-mapped
/// cache: each box has one slot (by a hash of its cells), which holds the last box that used
/// it, so its memory is fixed and a lookup is one comparison.
#[derive(Debug, Clone, Default)]
pub struct MinorantMemo {
    slots: Vec<Option<(MinorantCells, Option<[f64; 4]>)>>,
}

/// Slots of a [`MinorantMemo`] [-] (a power of two; a tick reaches a few dozen boxes).
const MINORANT_SLOTS_LOG2: u32 = 10;

impl MinorantMemo {
    /// Forgets every minorant (the buffer is kept).
    pub fn clear(&mut self) {
        self.slots.iter_mut().for_each(|s| *s = None);
    }

    /// The minorant of `table` over `cells`, computed unless its slot holds it.
    fn get(&mut self, table: &FuelTable, cells: MinorantCells) -> Option<[f64; 4]> {
        if self.slots.is_empty() {
            self.slots.resize(1 << MINORANT_SLOTS_LOG2, None);
        }
        let slot = &mut self.slots[cells.slot(MINORANT_SLOTS_LOG2)];
        if let Some((c, m)) = slot
            && *c == cells
        {
            return *m;
        }
        let m = table.minorant_of_cells(cells);
        *slot = Some((cells, m));
        m
    }
}

/// `Σ_p c_p·S_p` for a polynomial `Σ c_p t^p`.
fn poly_sum(c: &[f64], s: &[f64; POWERS]) -> f64 {
    c.iter().zip(s).map(|(c, s)| c * s).sum()
}

/// `min(x·lo, x·hi)`: the lower bound of `x·y` for `y ∈ [lo, hi]` (`x` finite, `lo ≤ hi`),
/// by one product: rounding is monotone, so `x·lo ≤ x·hi` for `x ≥ 0` and `≥` below — the
/// same value as the minimum of both.
fn scaled_lower(x: f64, lo: f64, hi: f64) -> f64 {
    if x >= 0.0 { x * lo } else { x * hi }
}

/// Inputs shared by every candidate of a tick.
pub struct BoundContext<'a> {
    /// Fuel table.
    pub table: &'a FuelTable,
    /// The tick's road table (starting at the ego).
    pub road: &'a RoadTable,
    /// Cost weights.
    pub weights: &'a CostWeights,
    /// Power sums of the sample times.
    pub sums: &'a PowerSums,
    /// Samples `N` [-], below `2^32` (every count and index of the bounds converts to f64
    /// through a `u32`, [`crate::params::sample_time_s`]; Eco-Cruise caps `N` there).
    pub samples: usize,
    /// `Δt` [s].
    pub dt_s: f64,
    /// The ego's route position [m].
    pub ego_s_m: f64,
}

/// Polynomial pieces a following candidate's fuel is bounded over (its speed changes more over
/// `T` than a velocity-keeping one's, and a minorant over a narrower box is closer).
pub const FOLLOWING_PIECES: usize = 4;

/// The lower bound of the Γ of candidate `tr` [g] (a velocity-keeping quartic or a following
/// quintic, held after `T`), given its exact terminal cost `terminal_g` [g] and its position
/// after `N` samples `s_end_m` [m]; `None` when the candidate leaves the region where the bound
/// is derived (speeds below zero, accelerations off the fuel grid). The fuel is bounded over
/// `pieces` stretches of the polynomial part of equal sample counts and over the held part,
/// each with the minorant of its own box. `minorants` remembers the fuel-table minorants.
pub fn candidate_lower_bound_g(
    b: &BoundContext<'_>,
    minorants: &mut MinorantMemo,
    tr: &SpeedTrajectory,
    terminal_g: f64,
    s_end_m: f64,
    pieces: usize,
) -> Option<f64> {
    let prune_at_g = f64::INFINITY;
    candidate_lower_bound_until_g(b, minorants, tr, terminal_g, s_end_m, pieces, prune_at_g)
        .map(|bound| bound.lower_bound_g)
}

/// A lower bound of a candidate's Γ from [`candidate_lower_bound_until_g`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CandidateBound {
    /// The lower bound [g].
    pub lower_bound_g: f64,
    /// Whether it is the tight bound of [`candidate_lower_bound_g`] (else a looser one that
    /// already reached the bound it was asked to reach).
    pub complete: bool,
}

/// [`candidate_lower_bound_g`], stopping early with a looser bound once that reaches
/// `prune_at_g` [g] (a candidate that cannot come out below a lane's best Γ is skipped
/// whichever bound shows it): after the polynomial part, the held part's fuel is first counted
/// at the table's lowest rate, and its minorant looked up only if that does not reach
/// `prune_at_g`. A `prune_at_g` of `∞` always gives the tight bound.
#[allow(clippy::too_many_arguments)]
pub fn candidate_lower_bound_until_g(
    b: &BoundContext<'_>,
    minorants: &mut MinorantMemo,
    tr: &SpeedTrajectory,
    terminal_g: f64,
    s_end_m: f64,
    pieces: usize,
    prune_at_g: f64,
) -> Option<CandidateBound> {
    let c = &tr.polynomial().c;
    if c[0] != 0.0 || pieces == 0 {
        return None;
    }
    // A quartic's closed forms without the terms of `c5 = 0`, which add exact zeros.
    if c[5] == 0.0 {
        polynomial_lower_bound_g::<4>(b, minorants, tr, terminal_g, s_end_m, pieces, prune_at_g)
    } else {
        polynomial_lower_bound_g::<5>(b, minorants, tr, terminal_g, s_end_m, pieces, prune_at_g)
    }
}

/// [`candidate_lower_bound_g`] for a polynomial whose speed has `NV` coefficients (4: a
/// quartic, 5: a quintic): the closed forms sum the `NV` terms of `v`, the `NV − 1` of `a`,
/// the `2·NV − 2` of `v·a` and the `2·NV − 5` of `j²`. The terms a quartic leaves out are the
/// products with `c5 = 0`: exact zeros, whose addition changes no sum but the sign of a zero.
fn polynomial_lower_bound_g<const NV: usize>(
    b: &BoundContext<'_>,
    minorants: &mut MinorantMemo,
    tr: &SpeedTrajectory,
    terminal_g: f64,
    s_end_m: f64,
    pieces: usize,
    prune_at_g: f64,
) -> Option<CandidateBound> {
    let (n, dt) = (b.samples, b.dt_s);
    let poly = tr.polynomial();
    let c = &poly.c;
    let t_end = tr.duration_s();
    // Samples on the polynomial (t_k ≤ T, as the summation decides it), the rest held.
    let k_poly = b.sums.polynomial_samples(t_end, dt, n);
    let k_hold = sample_count_f64(n - k_poly);
    let v_t = tr.terminal_speed_mps();
    // v, a, j of the polynomial, and v·a (`c5 = 0` for a quartic).
    let v = [c[1], 2.0 * c[2], 3.0 * c[3], 4.0 * c[4], 5.0 * c[5]];
    let a = [2.0 * c[2], 6.0 * c[3], 12.0 * c[4], 20.0 * c[5]];
    let j = [6.0 * c[3], 24.0 * c[4], 60.0 * c[5]];
    let (v, a) = (&v[..NV], &a[..NV - 1]);
    let mut va = [0.0; POWERS];
    for (p, vp) in v.iter().enumerate() {
        for (q, aq) in a.iter().enumerate() {
            va[p + q] += vp * aq;
        }
    }
    let va = &va[..2 * NV - 2];
    let s_poly = b.sums.get(k_poly);
    let j2 = [
        j[0] * j[0],
        2.0 * j[0] * j[1],
        j[1] * j[1] + 2.0 * j[0] * j[2],
        2.0 * j[1] * j[2],
        j[2] * j[2],
    ];
    let sum_j2 = dt * poly_sum(&j2[..2 * NV - 5], s_poly);
    let sum_v_poly = dt * poly_sum(v, s_poly);
    let sum_v_all = sum_v_poly + k_hold * dt * v_t;
    let j_max = jerk_abs_max(c, t_end);
    let mut fuel_gs = 0.0;
    let mut fuel_magnitude = 0.0;
    // The polynomial part, piece by piece.
    let (mut v_hi_all, mut a_abs_all) = (v_t, 0.0f64);
    let pieces = pieces.min(k_poly.max(1));
    let mut k_a = 0;
    // Route position and `∫ sin θ ds` from the table's start at the start of the piece.
    let mut from_s_m = b.ego_s_m;
    let mut from_integral_m = if from_s_m == b.road.start_s_m() {
        0.0
    } else {
        b.road.sin_integral_to_m(from_s_m)
    };
    // The bound of Γ [g] from the fuel bound `fuel_gs` [g] of the pieces and the magnitude of
    // their terms `fuel_magnitude` [g], with every other term, minus the rounding margin.
    let horizon_s = sample_time_s(n, dt);
    let shortfall_m = (b.road.min_cap_mps() * horizon_s - sum_v_all).max(0.0);
    let w = b.weights;
    let total_g = |fuel_gs: f64, fuel_magnitude: f64| {
        let terms = [
            terminal_g,
            w.fuel_per_g * fuel_gs,
            w.progress_g_per_m * shortfall_m,
            w.comfort * sum_j2.max(0.0),
        ];
        let magnitude: f64 = terms.iter().map(|x| x.abs()).sum::<f64>()
            + w.fuel_per_g * fuel_magnitude
            + w.progress_g_per_m * (b.road.min_cap_mps() * horizon_s).abs();
        terms.iter().sum::<f64>() - 1e-6 - 1e-9 * magnitude
    };
    for i in 1..=pieces {
        let k_b = k_poly * i / pieces;
        if k_b == k_a {
            continue;
        }
        let (t_a, t_b) = (sample_time_s(k_a, dt), sample_time_s(k_b, dt));
        let (a_lo, a_hi) = accel_range_on(poly, t_a, t_b);
        let (v_lo, v_hi) = speed_range_on(poly, t_a, t_b, j_max, (a_lo, a_hi));
        let (v_lo, v_hi) = (v_lo - 1e-6, v_hi + 1e-6);
        let (a_lo, a_hi) = (a_lo - 1e-9, a_hi + 1e-9);
        if v_lo < 0.0 {
            return None;
        }
        v_hi_all = v_hi_all.max(v_hi);
        let a_abs = a_lo.abs().max(a_hi.abs());
        a_abs_all = a_abs_all.max(a_abs);
        // From the first sample the sums at `k_a = 0` are zeros: `x − 0 = x`, bit for bit.
        let s_b = b.sums.get(k_b);
        let mut sd = *s_b;
        if k_a > 0 {
            for (d, y) in sd.iter_mut().zip(b.sums.get(k_a)) {
                *d -= y;
            }
        }
        let to_s_m = b.ego_s_m + tr.position_speed(t_b).0;
        let to_integral_m = b.road.sin_integral_to_m(to_s_m);
        let piece = Piece {
            span_s: sample_time_s(k_b - k_a, dt),
            // One piece over the whole polynomial: the sum already taken for `sum_v_all`.
            sum_v: if k_a == 0 && k_b == k_poly {
                sum_v_poly
            } else {
                dt * poly_sum(v, &sd)
            },
            sum_a: dt * poly_sum(a, &sd),
            sum_va: dt * poly_sum(va, &sd),
            v_lo,
            v_hi,
            a_lo,
            a_hi,
            from_s_m,
            to_s_m,
            integral_m: to_integral_m - from_integral_m,
            v_variation_mps: (t_b - t_a) * a_abs,
        };
        let (f, m) = piece_fuel_lower_bound_gs(b, minorants, &piece)?;
        fuel_gs += f;
        fuel_magnitude += m;
        (k_a, from_s_m, from_integral_m) = (k_b, to_s_m, to_integral_m);
        // The pieces still to come at the lowest rate of the table (every rate is at least
        // that): enough when that already reaches `prune_at_g`.
        if i < pieces && prune_at_g.is_finite() {
            let lowest_gs = sample_time_s(n - k_b, dt) * b.table.min_rate_gps();
            let total = total_g(fuel_gs + lowest_gs, fuel_magnitude + lowest_gs.abs());
            if let Some(bound) = looser_bound(total, prune_at_g) {
                return Some(bound);
            }
        }
    }
    // The held part: v = v_T, a = 0 at every sample. Its sum of `v·sin θ·Δt` is that of the
    // grid cells `(t_{k−1}, t_k]`, the first of which may begin on the polynomial.
    if k_poly < n {
        // First at the lowest rate of the table, as above.
        let lowest_gs = k_hold * dt * b.table.min_rate_gps();
        let total = total_g(fuel_gs + lowest_gs, fuel_magnitude + lowest_gs.abs());
        if let Some(bound) = looser_bound(total, prune_at_g) {
            return Some(bound);
        }
        let t_a = sample_time_s(k_poly, dt);
        let piece = Piece {
            span_s: k_hold * dt,
            sum_v: k_hold * dt * v_t,
            sum_a: 0.0,
            sum_va: 0.0,
            v_lo: v_t - 1e-6,
            v_hi: v_t + 1e-6,
            a_lo: -1e-9,
            a_hi: 1e-9,
            from_s_m,
            to_s_m: b.ego_s_m + s_end_m,
            integral_m: b.road.sin_integral_to_m(b.ego_s_m + s_end_m) - from_integral_m,
            v_variation_mps: (t_end - t_a).max(0.0) * a_abs_all,
        };
        if piece.v_lo < 0.0 {
            return None;
        }
        let piece = Piece {
            v_hi: piece.v_hi.max(v_hi_all),
            ..piece
        };
        let (f, m) = piece_fuel_lower_bound_gs(b, minorants, &piece)?;
        fuel_gs += f;
        fuel_magnitude += m;
    }
    let total = total_g(fuel_gs, fuel_magnitude);
    total.is_finite().then_some(CandidateBound {
        lower_bound_g: total,
        complete: true,
    })
}

/// `total_g` [g] as a looser bound, if it reaches `prune_at_g` [g].
fn looser_bound(total_g: f64, prune_at_g: f64) -> Option<CandidateBound> {
    (total_g.is_finite() && total_g >= prune_at_g).then_some(CandidateBound {
        lower_bound_g: total_g,
        complete: false,
    })
}

/// A lower bound [g] of what `count` samples held at `v_T` [m/s] add to Γ, from route position
/// `from_s_m` (the sample before the first, itself held) to `to_s_m` [m] (the last): fuel with
/// the minorant of the box of `v_T` and the road's grades (the grade part within the
/// Riemann-sum error of `∫ sin θ ds`, exact in the speed), and the shortfall against the lowest
/// cap; `None` outside the fuel grid. For the summation's stop test once a candidate is held
/// (bounds before integration of the rest of the horizon).
pub fn held_tail_lower_bound_g(
    b: &BoundContext<'_>,
    minorants: &mut MinorantMemo,
    v_t_mps: f64,
    from_s_m: f64,
    to_s_m: f64,
    count: usize,
) -> Option<f64> {
    if count == 0 || v_t_mps <= 0.0 {
        return None;
    }
    let span_s = sample_time_s(count, b.dt_s);
    let piece = Piece {
        span_s,
        sum_v: span_s * v_t_mps,
        sum_a: 0.0,
        sum_va: 0.0,
        v_lo: v_t_mps - 1e-6,
        v_hi: v_t_mps + 1e-6,
        a_lo: -1e-9,
        a_hi: 1e-9,
        from_s_m,
        to_s_m,
        integral_m: b.road.sin_integral_to_m(to_s_m) - b.road.sin_integral_to_m(from_s_m),
        v_variation_mps: 0.0,
    };
    let (fuel_gs, fuel_magnitude) = piece_fuel_lower_bound_gs(b, minorants, &piece)?;
    let w = b.weights;
    let shortfall_g = w.progress_g_per_m * span_s * (b.road.min_cap_mps() - v_t_mps).max(0.0);
    let magnitude = w.fuel_per_g * fuel_magnitude + shortfall_g.abs();
    let total = w.fuel_per_g * fuel_gs + shortfall_g - 1e-9 - 1e-9 * magnitude;
    total.is_finite().then_some(total)
}

/// Samples `k_a < k ≤ k_b` of a candidate, for a lower bound of their fuel.
struct Piece {
    /// `(k_b − k_a)·Δt` [s].
    span_s: f64,
    /// `Σ v_k·Δt` [m], `Σ a_k·Δt` [m/s], `Σ v_k·a_k·Δt` [m²/s²].
    sum_v: f64,
    sum_a: f64,
    sum_va: f64,
    /// Speeds [m/s] and accelerations [m/s²] the samples stay within.
    v_lo: f64,
    v_hi: f64,
    a_lo: f64,
    a_hi: f64,
    /// Route positions [m] at `t_{k_a}` and `t_{k_b}`, and `∫ sin θ ds` [m] between them.
    from_s_m: f64,
    to_s_m: f64,
    integral_m: f64,
    /// A bound of the total variation of the speed over `[t_{k_a}, t_{k_b}]` [m/s]; `v_hi`
    /// bounds the speed there too.
    v_variation_mps: f64,
}

/// A lower bound of `Σ F(v_k, a_k + g·sin θ_k)·Δt` [g] over a piece, and the magnitude of its
/// terms (for the rounding margin): with the minorant `p0 + p1·v + p2·a + p3·v·a` of the
/// piece's box, the grade part `g·Σ (p2 + p3·v_k)·sin θ_k·Δt = g·Σ w_k·x_k` (`x_k =
/// v_k·sin θ_k·Δt`, `w_k = p2/v_k + p3`) is at least `g·(w̄·X − ½(w_max − w_min)·Σ|x_k|)`, `X
/// = Σ x_k` within `∫ sin θ ds ± E` (the Riemann-sum error of [`crate::lower_bound`]); or, for
/// speeds near 0, the two terms bounded apart.
fn piece_fuel_lower_bound_gs(
    b: &BoundContext<'_>,
    minorants: &mut MinorantMemo,
    piece: &Piece,
) -> Option<(f64, f64)> {
    let dt = b.dt_s;
    let g = GRAVITY_MPS2;
    let (sin_lo, sin_hi) = b.road.sin_range();
    let cells = b.table.minorant_cells(
        piece.v_lo,
        piece.v_hi,
        piece.a_lo + g * sin_lo,
        piece.a_hi + g * sin_hi,
    )?;
    let [p0, p1, p2, p3] = minorants.get(b.table, cells)?;
    let integral = piece.integral_m;
    let sin_abs = sin_lo.abs().max(sin_hi.abs());
    let variation = b.road.sin_variation_between(piece.from_s_m, piece.to_s_m);
    let err = piece.v_hi * dt * variation + sin_abs * dt * piece.v_variation_mps;
    let err = err * (1.0 + 1e-9) + 1e-9 * integral.abs();
    let (x_lo, x_hi) = (integral - err, integral + err);
    let apart = scaled_lower(p2 * g, piece.span_s * sin_lo, piece.span_s * sin_hi)
        + scaled_lower(p3 * g, x_lo, x_hi);
    let grade = if piece.v_lo > 0.5 {
        let (w1, w2) = (p2 / piece.v_hi + p3, p2 / piece.v_lo + p3);
        // `0.5 < v_lo ≤ v_hi` and rounding is monotone: `w1 ≤ w2` iff `p2 ≥ 0` (the same
        // values as `min`/`max` of the two).
        let (w_min, w_max) = if p2 >= 0.0 { (w1, w2) } else { (w2, w1) };
        let w_mid = 0.5 * (w_min + w_max);
        let together =
            g * (scaled_lower(w_mid, x_lo, x_hi) - 0.5 * (w_max - w_min) * sin_abs * piece.sum_v);
        together.max(apart)
    } else {
        apart
    };
    let terms = [
        p0 * piece.span_s,
        p1 * piece.sum_v,
        p2 * piece.sum_a,
        p3 * piece.sum_va,
        grade,
    ];
    let magnitude = terms.iter().map(|x| x.abs()).sum::<f64>()
        + g * (p2.abs() * piece.span_s + p3.abs() * (integral.abs() + err)) * sin_abs.max(1.0);
    let bound = terms
        .iter()
        .sum::<f64>()
        .max(piece.span_s * b.table.min_rate_gps());
    Some((bound, magnitude))
}

/// A bound of `|j|` over `[0, T]` [m/s³]: `j` is linear (quartic) or quadratic (quintic) in
/// t, extreme at the ends or its vertex.
fn jerk_abs_max(c: &[f64; 6], t_end: f64) -> f64 {
    let jerk = |t: f64| 6.0 * c[3] + t * (24.0 * c[4] + t * 60.0 * c[5]);
    let mut j_max = jerk(0.0).abs().max(jerk(t_end).abs());
    if c[5] != 0.0 {
        let t_v = -c[4] / (5.0 * c[5]);
        if t_v > 0.0 && t_v < t_end {
            j_max = j_max.max(jerk(t_v).abs());
        }
    }
    j_max * (1.0 + 1e-9) + 1e-12
}

/// Lowest and highest speed [m/s] over `[t_a, t_b]` of a quartic (at the ends and where
/// `a = 0`) or a quintic (at 5 evenly spaced times, widened by `J·h²/8`, `J` = `j_max_mps3`:
/// at an interior extreme `a = 0`, so the nearest of those times, at most `h/2` away, is
/// within `½·J·(h/2)²` of it).
/// `accel_range` is [`accel_range_on`] of the interval.
fn speed_range_on(
    p: &Polynomial5,
    t_a: f64,
    t_b: f64,
    j_max_mps3: f64,
    accel_range: (f64, f64),
) -> (f64, f64) {
    let c = &p.c;
    let (va, vb) = (p.eval(t_a)[1], p.eval(t_b)[1]);
    let (mut lo, mut hi) = (va.min(vb), va.max(vb));
    if c[5] == 0.0 {
        let mut consider = |t: f64| {
            if t > t_a && t < t_b {
                let v = p.eval(t)[1];
                lo = lo.min(v);
                hi = hi.max(v);
            }
        };
        // a(t) = 2c2 + 6c3 t + 12c4 t² = 0, roots in the numerically stable form.
        let (qa, qb, qc) = (12.0 * c[4], 6.0 * c[3], 2.0 * c[2]);
        if qa != 0.0 {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc >= 0.0 {
                let q = -0.5 * (qb + qb.signum() * disc.sqrt());
                if q != 0.0 {
                    consider(q / qa);
                    consider(qc / q);
                } else {
                    consider(0.0);
                }
            }
        } else if qb != 0.0 {
            consider(-qc / qb);
        }
        // Near-degenerate roots: also bound by the slopes (|a| ≤ max over the interval).
        let (a_lo, a_hi) = accel_range;
        let slack = 1e-9 * (1.0 + (t_b - t_a) * a_lo.abs().max(a_hi.abs()));
        return (lo - slack, hi + slack);
    }
    const STEPS: usize = 4;
    for i in 1..STEPS {
        let v = p.eval(t_a + (t_b - t_a) * i as f64 / STEPS as f64)[1];
        lo = lo.min(v);
        hi = hi.max(v);
    }
    let h = (t_b - t_a) / STEPS as f64;
    let widen = j_max_mps3 * h * h / 8.0 * (1.0 + 1e-6) + 1e-9 * (1.0 + hi.abs().max(lo.abs()));
    (lo - widen, hi + widen)
}

/// Lowest and highest acceleration [m/s²] over `[t_a, t_b]` of a quartic or quintic: at the
/// ends and where the jerk (linear or quadratic in t) vanishes.
fn accel_range_on(p: &Polynomial5, t_a: f64, t_b: f64) -> (f64, f64) {
    let c = &p.c;
    let (a0, a1) = (p.eval(t_a)[2], p.eval(t_b)[2]);
    let (mut lo, mut hi) = (a0.min(a1), a0.max(a1));
    let mut consider = |t: f64| {
        if t > t_a && t < t_b {
            let av = p.eval(t)[2];
            lo = lo.min(av);
            hi = hi.max(av);
        }
    };
    if c[5] == 0.0 {
        if c[4] != 0.0 {
            consider(-c[3] / (4.0 * c[4]));
        }
    } else {
        // j(t) = 6c3 + 24c4 t + 60c5 t² = 0, roots in the numerically stable form.
        let (qa, qb, qc) = (60.0 * c[5], 24.0 * c[4], 6.0 * c[3]);
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            let q = -0.5 * (qb + qb.signum() * disc.sqrt());
            consider(q / qa);
            if q != 0.0 {
                consider(qc / q);
            }
        }
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cost::CostAccumulator;
    use crate::observation::PreviewPoint;
    use crate::params::CostParams;
    use crate::testing::synthetic_fuel_table;

    /// The tabulated counts of samples on the polynomial are those worked out per call, for
    /// the durations tabulated, others, other sample sets, and after the durations change.
    #[test]
    fn tabulated_polynomial_samples_are_those_worked_out() {
        let durations = [4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 0.35, 12.5];
        for (n, dt) in [(100, 0.1), (60, 0.25), (7, 0.3)] {
            let mut sums = PowerSums::default();
            sums.prepare(n, dt);
            sums.prepare_durations(&durations);
            for t in durations.iter().copied().chain([0.0, 0.1, 3.3, 4.05, 99.0]) {
                assert_eq!(
                    sums.polynomial_samples(t, dt, n),
                    polynomial_samples(t, dt, n)
                );
                // A table asked for other samples than its own works them out.
                assert_eq!(
                    sums.polynomial_samples(t, dt, n + 3),
                    polynomial_samples(t, dt, n + 3)
                );
            }
            sums.prepare_durations(&[4.3]);
            assert_eq!(
                sums.polynomial_samples(4.3, dt, n),
                polynomial_samples(4.3, dt, n)
            );
            assert_eq!(
                sums.polynomial_samples(4.0, dt, n),
                polynomial_samples(4.0, dt, n)
            );
        }
        // Spot values: T = 4 s of 0.1 s samples holds t_1 … t_40 (40·0.1 ≤ 4 as doubles).
        assert_eq!(polynomial_samples(4.0, 0.1, 100), 40);
        assert_eq!(polynomial_samples(4.0, 0.1, 30), 30);
    }

    /// Deterministic pseudo-random numbers in `[lo, hi)`.
    struct Rng(u64);
    impl Rng {
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
        }
    }

    /// Γ by summing the samples, as Eco-Cruise does (road feasibility aside).
    fn summed_gamma_g(
        tr: &SpeedTrajectory,
        table: &FuelTable,
        road: &RoadTable,
        w: &CostWeights,
        ego_s_m: f64,
        n: usize,
        dt: f64,
    ) -> f64 {
        let mut acc = CostAccumulator::default();
        let (mut v_end, mut cap_end) = (0.0, 0.0);
        for k in 1..=n {
            let kin = tr.at(k as f64 * dt);
            let (cap, sin_grade) = road.at(ego_s_m + kin.s_m);
            acc.add(
                table,
                dt,
                kin.v_mps,
                kin.a_mps2,
                kin.jerk_mps3,
                sin_grade,
                cap,
            );
            (v_end, cap_end) = (kin.v_mps, cap);
        }
        acc.finish(w, table, v_end, cap_end).total_g
    }

    /// A random case's road: the ego's position [m], a graded road (curved in every third
    /// case) with a uniform limit resampled at 1 m, and the cost weights at that limit.
    fn random_road(rng: &mut Rng, table: &FuelTable, case: usize) -> (f64, RoadTable, CostWeights) {
        let ego_s = rng.range(0.0, 2000.0);
        let (amp, period, limit) = (
            rng.range(0.0, 0.05),
            rng.range(50.0, 400.0),
            rng.range(15.0, 36.0),
        );
        let preview: Vec<PreviewPoint> = (0..60)
            .map(|i| {
                let s = ego_s - 5.0 + 10.0 * i as f64;
                PreviewPoint {
                    s_m: s,
                    speed_limit_mps: limit,
                    curvature_per_m: if case % 3 == 0 {
                        (s / 70.0).sin() / 300.0
                    } else {
                        0.0
                    },
                    grade_rad: amp * (s / period).sin(),
                }
            })
            .collect();
        let road = RoadTable::new(&preview, 2.0, ego_s, 450.0, 1.0);
        let w = CostWeights::at_speed_limit(&CostParams::default(), table, limit);
        (ego_s, road, w)
    }

    /// The bounds' context of a case: `n` samples of `dt` [s], the ego at `ego_s_m` [m].
    fn context<'a>(
        table: &'a FuelTable,
        road: &'a RoadTable,
        weights: &'a CostWeights,
        sums: &'a PowerSums,
        n: usize,
        dt: f64,
        ego_s_m: f64,
    ) -> BoundContext<'a> {
        BoundContext {
            table,
            road,
            weights,
            sums,
            samples: n,
            dt_s: dt,
            ego_s_m,
        }
    }

    #[test]
    fn bound_never_exceeds_the_summed_gamma_and_is_tight() {
        let table = synthetic_fuel_table();
        let (n, dt) = (100, 0.1);
        let mut sums = PowerSums::default();
        sums.prepare(n, dt);
        let mut rng = Rng(0x5eed_1234_abcd_0001);
        let (mut checked, mut gap_sum, mut weak_gap_sum) = (0usize, 0.0, 0.0);
        for case in 0..400 {
            let (ego_s, road, w) = random_road(&mut rng, &table, case);
            let b = context(&table, &road, &w, &sums, n, dt, ego_s);
            let v0 = rng.range(0.0, 35.0);
            let tr = SpeedTrajectory::velocity_keeping(
                v0,
                rng.range(-2.0, 1.5),
                (v0 + rng.range(-8.0, 6.0)).max(0.0),
                [4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0][case % 7],
            );
            let (s_end, v_end) = tr.position_speed(n as f64 * dt);
            let (cap_end, _) = road.at(ego_s + s_end);
            let terminal = crate::cost::terminal_cost_g(&w, &table, v_end, cap_end);
            let Some(lb) =
                candidate_lower_bound_g(&b, &mut MinorantMemo::default(), &tr, terminal, s_end, 1)
            else {
                continue;
            };
            let gamma = summed_gamma_g(&tr, &table, &road, &w, ego_s, n, dt);
            assert!(lb <= gamma, "case {case}: bound {lb} > Γ {gamma}");
            checked += 1;
            gap_sum += gamma - lb;
            // The O(1) bound the candidates are ordered by: terminal cost and idle fuel.
            weak_gap_sum += gamma - (terminal + n as f64 * dt * table.min_rate_gps());
        }
        // Most cases are inside the region of the bound, and it closes most of the distance
        // left by the weak bound (a bound of 0 would pass the first assertion, prune nothing).
        assert!(checked > 300, "{checked} cases bounded");
        let (mean, weak) = (gap_sum / checked as f64, weak_gap_sum / checked as f64);
        assert!(
            mean < 0.2 * weak,
            "mean Γ − bound {mean} g vs {weak} g for the weak bound"
        );
    }

    /// The bound asked to reach a value: with `∞` the tight bound, bit for bit; otherwise the
    /// tight one, or a looser one at least that value, and never above the summed Γ; on
    /// quartics (one piece) and quintics ([`FOLLOWING_PIECES`]), for values around Γ.
    #[test]
    fn bound_until_a_value_is_tight_or_reaches_it_and_stays_below_gamma() {
        let table = synthetic_fuel_table();
        let (n, dt) = (100, 0.1);
        let mut sums = PowerSums::default();
        sums.prepare(n, dt);
        let mut rng = Rng(0x5eed_0001_7e57_0001);
        let (mut looser, mut tight) = (0usize, 0usize);
        for case in 0..600 {
            let (ego_s, road, w) = random_road(&mut rng, &table, case);
            let b = context(&table, &road, &w, &sums, n, dt, ego_s);
            let v0 = rng.range(2.0, 35.0);
            let t = [4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0][case % 7];
            let v1 = (v0 + rng.range(-8.0, 6.0)).max(0.0);
            let (tr, pieces) = if case % 2 == 0 {
                let a0 = rng.range(-2.0, 1.5);
                (SpeedTrajectory::velocity_keeping(v0, a0, v1, t), 1)
            } else {
                let s1 = 0.5 * (v0 + v1) * t + rng.range(-15.0, 15.0);
                let a0 = rng.range(-1.5, 1.0);
                let tr = SpeedTrajectory::following(v0, a0, s1, v1, t);
                (tr, FOLLOWING_PIECES)
            };
            let (s_end, v_end) = tr.position_speed(n as f64 * dt);
            let (cap_end, _) = road.at(ego_s + s_end);
            let terminal = crate::cost::terminal_cost_g(&w, &table, v_end, cap_end);
            let mut memo = MinorantMemo::default();
            let full = candidate_lower_bound_g(&b, &mut memo, &tr, terminal, s_end, pieces);
            let gamma = summed_gamma_g(&tr, &table, &road, &w, ego_s, n, dt);
            let at = |x: f64| {
                candidate_lower_bound_until_g(
                    &b,
                    &mut memo.clone(),
                    &tr,
                    terminal,
                    s_end,
                    pieces,
                    x,
                )
            };
            let unbounded = at(f64::INFINITY);
            assert_eq!(
                unbounded.map(|u| (u.lower_bound_g.to_bits(), u.complete)),
                full.map(|f| (f.to_bits(), true)),
                "case {case}"
            );
            for x in [0.5 * gamma, 0.9 * gamma, gamma, 1.1 * gamma, 2.0 * gamma] {
                let Some(bound) = at(x) else {
                    continue;
                };
                assert!(
                    bound.lower_bound_g <= gamma,
                    "case {case}: {bound:?} > Γ {gamma}"
                );
                if bound.complete {
                    assert_eq!(Some(bound.lower_bound_g.to_bits()), full.map(f64::to_bits));
                    tight += 1;
                } else {
                    assert!(bound.lower_bound_g >= x, "case {case}: {bound:?} below {x}");
                    looser += 1;
                }
            }
        }
        // Both outcomes occur.
        assert!(
            looser > 100 && tight > 100,
            "{looser} looser, {tight} tight bounds"
        );
    }

    /// Following quintics (held after `T`) on graded, curved roads: the bound stays below the
    /// summed Γ with one piece and with [`FOLLOWING_PIECES`], and the pieces close most of the
    /// distance one box leaves.
    #[test]
    fn following_bound_never_exceeds_the_summed_gamma_and_pieces_tighten_it() {
        let table = synthetic_fuel_table();
        let (n, dt) = (100, 0.1);
        let mut sums = PowerSums::default();
        sums.prepare(n, dt);
        let mut rng = Rng(0x5eed_f011_0001);
        let (mut checked, mut gap_one, mut gap_pieces) = (0usize, 0.0, 0.0);
        for case in 0..600 {
            let (ego_s, road, w) = random_road(&mut rng, &table, case);
            let b = context(&table, &road, &w, &sums, n, dt, ego_s);
            let v0 = rng.range(2.0, 35.0);
            let t = [4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0][case % 7];
            let v1 = (v0 + rng.range(-8.0, 6.0)).max(0.0);
            let s1 = 0.5 * (v0 + v1) * t + rng.range(-15.0, 15.0);
            let tr = SpeedTrajectory::following(v0, rng.range(-2.0, 1.5), s1, v1, t);
            let (s_end, v_end) = tr.position_speed(n as f64 * dt);
            let (cap_end, _) = road.at(ego_s + s_end);
            let terminal = crate::cost::terminal_cost_g(&w, &table, v_end, cap_end);
            let mut memo = MinorantMemo::default();
            let (Some(one), Some(pieces)) = (
                candidate_lower_bound_g(&b, &mut memo, &tr, terminal, s_end, 1),
                candidate_lower_bound_g(&b, &mut memo, &tr, terminal, s_end, FOLLOWING_PIECES),
            ) else {
                continue;
            };
            let gamma = summed_gamma_g(&tr, &table, &road, &w, ego_s, n, dt);
            assert!(one <= gamma, "case {case}: bound {one} > Γ {gamma}");
            assert!(
                pieces <= gamma,
                "case {case}: pieces bound {pieces} > Γ {gamma}"
            );
            checked += 1;
            gap_one += gamma - one;
            gap_pieces += gamma - pieces;
        }
        assert!(checked > 300, "{checked} cases bounded");
        assert!(
            gap_pieces < 0.5 * gap_one,
            "mean Γ − bound {} g with pieces vs {} g with one box",
            gap_pieces / checked as f64,
            gap_one / checked as f64
        );
    }

    /// The held tail's bound stays below what the held samples add to Γ, and is close (2.3 %
    /// below them in all, measured).
    #[test]
    fn held_tail_bound_never_exceeds_the_summed_tail() {
        let table = synthetic_fuel_table();
        let (n, dt) = (100, 0.1);
        let mut sums = PowerSums::default();
        sums.prepare(n, dt);
        let mut rng = Rng(0x7a11_5eed);
        let (mut checked, mut gap_sum, mut tail_sum) = (0usize, 0.0, 0.0);
        for case in 0..400 {
            let (ego_s, road, w) = random_road(&mut rng, &table, case);
            let b = context(&table, &road, &w, &sums, n, dt, ego_s);
            let v_t = rng.range(0.5, 40.0);
            let k = (rng.range(0.0, 99.0) as usize).min(n - 1);
            let from = ego_s + rng.range(0.0, 100.0);
            let mut acc = CostAccumulator::default();
            for j in 1..=n - k {
                let (cap, sin_grade) = road.at(from + v_t * dt * j as f64);
                acc.add(&table, dt, v_t, 0.0, 0.0, sin_grade, cap);
            }
            let tail = acc.partial_total_g(&w);
            let to = from + v_t * dt * (n - k) as f64;
            let Some(lb) =
                held_tail_lower_bound_g(&b, &mut MinorantMemo::default(), v_t, from, to, n - k)
            else {
                continue;
            };
            assert!(lb <= tail, "case {case}: bound {lb} > tail {tail}");
            checked += 1;
            gap_sum += tail - lb;
            tail_sum += tail;
        }
        assert!(checked > 300, "{checked} cases bounded");
        assert!(
            gap_sum < 0.05 * tail_sum,
            "tail − bound {gap_sum} g of {tail_sum} g in all"
        );
    }

    #[test]
    fn minorant_stays_below_the_table_in_its_box() {
        let table = synthetic_fuel_table();
        let mut rng = Rng(0x0dd_ba11);
        for _ in 0..300 {
            let v_lo = rng.range(0.0, 40.0);
            let v_hi = (v_lo + rng.range(0.0, 5.0)).min(45.0);
            let a_lo = rng.range(-4.0, 2.5);
            let a_hi = (a_lo + rng.range(0.0, 2.0)).min(3.0);
            let [p0, p1, p2, p3] = table.bilinear_minorant(v_lo, v_hi, a_lo, a_hi).unwrap();
            for _ in 0..50 {
                let (v, a) = (rng.range(v_lo, v_hi), rng.range(a_lo, a_hi));
                let g = p0 + p1 * v + p2 * a + p3 * v * a;
                assert!(g <= table.rate_gps(v, a) + 1e-12, "g {g} > F({v}, {a})");
            }
        }
        assert!(table.bilinear_minorant(-1.0, 3.0, 0.0, 1.0).is_none());
        assert!(table.bilinear_minorant(3.0, 4.0, 0.0, 3.5).is_none());
    }
}
