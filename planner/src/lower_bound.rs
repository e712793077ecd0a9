//! A tight lower bound of a velocity-keeping candidate's Γ, in O(1) per candidate, so that
//! Eco-Cruise never sums the samples of a candidate that cannot beat a lane's best (bounds
//! before integration). It only ever skips work: a candidate is skipped when its bound is at
//! least the best Γ found, which a candidate with a lower Γ can never be; what is summed is
//! summed exactly as before, so the decisions are bit for bit those of costing everything.
//!
//! Each term of Γ (see [`crate::cost`]) is bounded from below:
//!
//! - **fuel** `Σ F(v_k, a_k + g·sin θ_k)·Δt`: `F ≥ p0 + p1·v + p2·a + p3·v·a` over the box of
//!   speeds and equivalent accelerations the candidate can reach
//!   ([`FuelTable::bilinear_minorant`]); summed, that needs `Σv`, `Σa`, `Σv·a` (closed forms of
//!   the quartic over the samples, from power sums of the sample times), `Σ sin θ_k·Δt`
//!   (between the lowest and highest grade) and `Σ v_k·sin θ_k·Δt`, which is `∫ sin θ ds` over
//!   the distance travelled (a prefix integral of the road) within a Riemann-sum error of
//!   `(v_max·Δt)·TV(sin θ) + max|sin θ|·Δt·TV(v)`;
//! - **progress** `Σ (v_cap,k − v_k)⁺·Δt ≥ v_cap,min·N·Δt − Σ v_k·Δt`;
//! - **comfort** `Σ j_k²·Δt` in closed form (the quartic's jerk is linear in t);
//! - **terminal cost**: exact.
//!
//! The closed forms are sums in a different order than the samples', so the bound keeps a
//! margin of `1e-6 g + 1e-9` of the magnitudes involved against rounding.

use crate::cost::CostWeights;
use crate::feasibility::RoadTable;
use crate::fuel_table::{FuelTable, MinorantCells};
use crate::params::GRAVITY_MPS2;
use crate::trajectory::SpeedTrajectory;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Highest power of t needed: `v·a` of a quartic is of degree 3 + 2.
const POWERS: usize = 6;

/// `S_p(K) = Σ_{k=1..K} t_k^p`, `t_k = k·Δt`, for `K = 0 … N`, `p = 0 … 5`.
#[derive(Debug, Clone, Default)]
pub struct PowerSums {
    samples: usize,
    dt_bits: u64,
    sums: Vec<[f64; POWERS]>,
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
}

/// The fuel-table minorants by the grid cells they cover ([`FuelTable::minorant_cells`]):
/// candidates reach the same few boxes of cells, tick after tick, and a minorant costs a pass
/// over every corner of its box. A minorant is a function of the table and its cells alone, so
/// a remembered one has the bits of one computed afresh; the memo is only valid for the one
/// table it was filled from (the owner clears it when the table may differ).
#[derive(Debug, Clone, Default)]
pub struct MinorantMemo {
    entries: HashMap<MinorantCells, Option<[f64; 4]>, BuildHasherDefault<CellHasher>>,
}

/// Boxes remembered at most [-]; past this the memo starts afresh (a bound on its memory over
/// a long run; a tick reaches a few dozen).
const MINORANT_MEMO_CAPACITY: usize = 4096;

impl MinorantMemo {
    /// Forgets every minorant (the buffer is kept).
    pub fn clear(&mut self) {
        self.entries.clear();
    }

    /// The minorant of `table` over `cells`, computed on first use.
    fn get(&mut self, table: &FuelTable, cells: MinorantCells) -> Option<[f64; 4]> {
        if let Some(m) = self.entries.get(&cells) {
            return *m;
        }
        if self.entries.len() >= MINORANT_MEMO_CAPACITY {
            self.entries.clear();
        }
        let m = table.minorant_of_cells(cells);
        self.entries.insert(cells, m);
        m
    }
}

/// A multiplicative hash of the few integers of a [`MinorantCells`] (the std default hashes
/// them at several times the cost of the lookup it serves; no adversarial keys here).
#[derive(Debug, Clone, Copy, Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u32(&mut self, x: u32) {
        self.write_u64(u64::from(x));
    }

    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

/// `Σ_p c_p·S_p` for a polynomial `Σ c_p t^p`.
fn poly_sum(c: &[f64], s: &[f64; POWERS]) -> f64 {
    c.iter().zip(s).map(|(c, s)| c * s).sum()
}

/// `min(x·lo, x·hi)`: the lower bound of `x·y` for `y ∈ [lo, hi]`.
fn scaled_lower(x: f64, lo: f64, hi: f64) -> f64 {
    (x * lo).min(x * hi)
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
    /// Samples `N` [-] and their spacing `Δt` [s].
    pub samples: usize,
    /// `Δt` [s].
    pub dt_s: f64,
    /// The ego's route position [m].
    pub ego_s_m: f64,
}

/// The lower bound of the Γ of velocity-keeping candidate `tr` [g], given its exact terminal
/// cost `terminal_g` [g] and its position after `N` samples `s_end_m` [m]; `None` when the
/// candidate leaves the region where the bound is derived (speeds below zero, accelerations
/// off the fuel grid). `minorants` remembers the fuel-table minorants of the tick.
pub fn velocity_keeping_lower_bound_g(
    b: &BoundContext<'_>,
    minorants: &mut MinorantMemo,
    tr: &SpeedTrajectory,
    terminal_g: f64,
    s_end_m: f64,
) -> Option<f64> {
    let (n, dt) = (b.samples, b.dt_s);
    let c = &tr.polynomial().c;
    if c[0] != 0.0 || c[5] != 0.0 {
        return None;
    }
    let t_end = tr.duration_s();
    // Samples on the polynomial (t_k ≤ T, as the summation decides it), the rest held.
    let mut k_poly = ((t_end / dt).floor().max(0.0) as usize).min(n);
    while k_poly < n && (k_poly + 1) as f64 * dt <= t_end {
        k_poly += 1;
    }
    while k_poly > 0 && k_poly as f64 * dt > t_end {
        k_poly -= 1;
    }
    let k_hold = (n - k_poly) as f64;
    let v_t = tr.terminal_speed_mps();
    let s = b.sums.get(k_poly);
    // v, a, j of the quartic, and v·a.
    let v = [c[1], 2.0 * c[2], 3.0 * c[3], 4.0 * c[4]];
    let a = [2.0 * c[2], 6.0 * c[3], 12.0 * c[4]];
    let j = [6.0 * c[3], 24.0 * c[4]];
    let mut va = [0.0; POWERS];
    for (p, vp) in v.iter().enumerate() {
        for (q, aq) in a.iter().enumerate() {
            va[p + q] += vp * aq;
        }
    }
    let sum_v = dt * poly_sum(&v, s) + k_hold * dt * v_t;
    let sum_a = dt * poly_sum(&a, s);
    let sum_va = dt * poly_sum(&va, s);
    let sum_j2 = dt * (j[0] * j[0] * s[0] + 2.0 * j[0] * j[1] * s[1] + j[1] * j[1] * s[2]);
    // Ranges over the horizon: speed at the ends and where a = 0; acceleration at the ends
    // and its vertex, and 0 while held.
    let (v_lo, v_hi) = speed_range_mps(tr);
    let (v_lo, v_hi) = (v_lo - 1e-6, v_hi + 1e-6);
    let (a_lo, a_hi) = accel_range_mps2(tr);
    let (a_lo, a_hi) = (a_lo - 1e-9, a_hi + 1e-9);
    if v_lo < 0.0 {
        return None;
    }
    let (sin_lo, sin_hi) = b.road.sin_range();
    let g = GRAVITY_MPS2;
    let cells = b
        .table
        .minorant_cells(v_lo, v_hi, a_lo + g * sin_lo, a_hi + g * sin_hi)?;
    let minorant = minorants.get(b.table, cells)?;
    let [p0, p1, p2, p3] = minorant;
    let horizon_s = n as f64 * dt;
    // Σ sin θ_k·Δt within [N·Δt·sin_lo, N·Δt·sin_hi]; Σ v_k·sin θ_k·Δt within ∫ sin θ ds ± E.
    let end_s = b.ego_s_m + s_end_m;
    let integral = b.road.sin_integral_to_m(end_s);
    let sin_abs = sin_lo.abs().max(sin_hi.abs());
    let v_variation = t_end * a_lo.abs().max(a_hi.abs());
    let err = v_hi * dt * b.road.sin_variation_to(end_s) + sin_abs * dt * v_variation;
    let fuel_terms = [
        p0 * horizon_s,
        p1 * sum_v,
        p2 * sum_a,
        scaled_lower(p2 * g, horizon_s * sin_lo, horizon_s * sin_hi),
        p3 * sum_va,
        scaled_lower(p3 * g, integral - err, integral + err),
    ];
    let fuel_gs = fuel_terms
        .iter()
        .sum::<f64>()
        .max(horizon_s * b.table.min_rate_gps());
    let shortfall_m = (b.road.min_cap_mps() * horizon_s - sum_v).max(0.0);
    let w = b.weights;
    let terms = [
        terminal_g,
        w.fuel_per_g * fuel_gs,
        w.progress_g_per_m * shortfall_m,
        w.comfort * sum_j2.max(0.0),
    ];
    let magnitude: f64 = terms.iter().map(|x| x.abs()).sum::<f64>()
        + w.fuel_per_g * fuel_terms.iter().map(|x| x.abs()).sum::<f64>()
        + w.progress_g_per_m * (b.road.min_cap_mps() * horizon_s).abs();
    let total = terms.iter().sum::<f64>() - 1e-6 - 1e-9 * magnitude;
    total.is_finite().then_some(total)
}

/// Lowest and highest speed over the horizon [m/s] of a quartic (held after `T`).
fn speed_range_mps(tr: &SpeedTrajectory) -> (f64, f64) {
    let p = tr.polynomial();
    let c = &p.c;
    let t_end = tr.duration_s();
    let v0 = p.eval(0.0)[1];
    let v_t = tr.terminal_speed_mps();
    let (mut lo, mut hi) = (v0.min(v_t), v0.max(v_t));
    let mut consider = |t: f64| {
        if t > 0.0 && t < t_end {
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
    // Near-degenerate roots: also bound by the endpoints' slopes (|a| ≤ max over [0, T]).
    let (a_lo, a_hi) = accel_range_mps2(tr);
    let slack = 1e-9 * (1.0 + t_end * a_lo.abs().max(a_hi.abs()));
    (lo - slack, hi + slack)
}

/// Lowest and highest acceleration over the horizon [m/s²] of a quartic (0 after `T`).
fn accel_range_mps2(tr: &SpeedTrajectory) -> (f64, f64) {
    let p = tr.polynomial();
    let c = &p.c;
    let t_end = tr.duration_s();
    let (a0, a1) = (p.eval(0.0)[2], p.eval(t_end)[2]);
    let (mut lo, mut hi) = (a0.min(a1).min(0.0), a0.max(a1).max(0.0));
    if c[4] != 0.0 {
        let tv = -c[3] / (4.0 * c[4]);
        if tv > 0.0 && tv < t_end {
            let av = p.eval(tv)[2];
            lo = lo.min(av);
            hi = hi.max(av);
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

    #[test]
    fn bound_never_exceeds_the_summed_gamma_and_is_tight() {
        let table = synthetic_fuel_table();
        let (n, dt) = (100, 0.1);
        let mut sums = PowerSums::default();
        sums.prepare(n, dt);
        let mut rng = Rng(0x5eed_1234_abcd_0001);
        let (mut checked, mut gap_sum, mut weak_gap_sum) = (0usize, 0.0, 0.0);
        for case in 0..400 {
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
            let w = CostWeights::at_speed_limit(&CostParams::default(), &table, limit);
            let b = BoundContext {
                table: &table,
                road: &road,
                weights: &w,
                sums: &sums,
                samples: n,
                dt_s: dt,
                ego_s_m: ego_s,
            };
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
            let Some(lb) = velocity_keeping_lower_bound_g(
                &b,
                &mut MinorantMemo::default(),
                &tr,
                terminal,
                s_end,
            ) else {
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
