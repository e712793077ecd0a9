//! Figures computed from the run summaries: MultiCruise's relative fuel against the
//! lane-following baseline per map × traffic (paired by seed), and safety figures per
//! map × traffic × protocol.
//!
//! Sign convention: relative fuel = (fuel_MultiCruise − fuel_baseline) / fuel_baseline · 100 [%],
//! so a negative figure is a saving. (The paper reports savings as positive percentages.)

use std::collections::BTreeMap;

use super::data::{RunRecord, SuiteData};
use crate::suite::aggregate::Spread as SuiteSpread;
use crate::suite::results::Results;

/// The protocol names as `summary.json` spells them.
pub const MULTICRUISE: &str = "multicruise";
pub const LANE_FOLLOWING: &str = "lane-following";

/// Mean and sample standard deviation of a set of figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    pub mean: f64,
    /// Sample standard deviation (n − 1); `None` for a single value.
    pub sd: Option<f64>,
    pub n: usize,
}

/// Mean and spread of `xs`, `None` if empty.
pub fn spread(xs: &[f64]) -> Option<Spread> {
    let n = xs.len();
    if n == 0 {
        return None;
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    let sd = (n > 1).then(|| {
        let ss: f64 = xs.iter().map(|x| (x - mean).powi(2)).sum();
        (ss / (n - 1) as f64).sqrt()
    });
    Some(Spread { mean, sd, n })
}

/// (fuel − baseline) / baseline · 100 [%], `None` unless the baseline is positive and finite.
pub fn relative_pct(fuel_g: f64, baseline_g: f64) -> Option<f64> {
    (baseline_g.is_finite() && baseline_g > 0.0 && fuel_g.is_finite())
        .then(|| (fuel_g - baseline_g) / baseline_g * 100.0)
}

/// A map × traffic level.
pub type Case = (String, String);

/// MultiCruise's fuel against the baseline on one map × traffic level.
#[derive(Debug, Clone)]
pub struct RelativeFuel {
    pub map: String,
    pub traffic: String,
    /// Relative fuel from `fuel_g` [%] over the paired seeds.
    pub raw_pct: Option<Spread>,
    /// Relative fuel from `fuel_g_ke_corrected` [%] over the paired seeds.
    pub ke_corrected_pct: Option<Spread>,
    /// Seeds with an "ok" run of both protocols.
    pub paired_seeds: Vec<u64>,
    /// Seeds left out (a protocol missing or failed).
    pub unpaired_seeds: Vec<u64>,
    /// Mean fuel of the paired runs [g]: (MultiCruise, baseline).
    pub mean_fuel_g: Option<(f64, f64)>,
    /// Mean distance driven over every ok run of the case [m].
    pub mean_distance_m: Option<f64>,
    /// Whether the relative figures and seeds are the suite's (results.json `aggregates`)
    /// rather than computed here from the summaries.
    pub from_suite: bool,
}

/// Relative fuel for every map × traffic level that has runs, in name order.
pub fn relative_fuel(data: &SuiteData) -> Vec<RelativeFuel> {
    // (map, traffic) → seed → protocol → record
    let mut cases: BTreeMap<Case, BTreeMap<u64, BTreeMap<&str, &RunRecord>>> = BTreeMap::new();
    for (_, r) in data.records() {
        cases
            .entry((r.map.clone(), r.traffic.clone()))
            .or_default()
            .entry(r.seed)
            .or_default()
            .insert(r.protocol.as_str(), r);
    }
    cases
        .into_iter()
        .map(|((map, traffic), seeds)| {
            let (mut raw, mut ke, mut paired, mut unpaired) = (vec![], vec![], vec![], vec![]);
            let (mut fuel_mc, mut fuel_lf, mut dist) = (vec![], vec![], vec![]);
            for (seed, by_protocol) in &seeds {
                dist.extend(
                    by_protocol
                        .values()
                        .filter(|r| r.ok())
                        .map(|r| r.distance_m),
                );
                let pair = (
                    by_protocol.get(MULTICRUISE),
                    by_protocol.get(LANE_FOLLOWING),
                );
                let (Some(mc), Some(lf)) = pair else {
                    unpaired.push(*seed);
                    continue;
                };
                let rel = (
                    relative_pct(mc.fuel_g, lf.fuel_g),
                    relative_pct(mc.fuel_g_ke_corrected, lf.fuel_g_ke_corrected),
                );
                match (mc.ok() && lf.ok(), rel) {
                    (true, (Some(r), Some(k))) => {
                        raw.push(r);
                        ke.push(k);
                        paired.push(*seed);
                        fuel_mc.push(mc.fuel_g);
                        fuel_lf.push(lf.fuel_g);
                    }
                    _ => unpaired.push(*seed),
                }
            }
            let mean_fuel_g = spread(&fuel_mc)
                .zip(spread(&fuel_lf))
                .map(|(a, b)| (a.mean, b.mean));
            RelativeFuel {
                map,
                traffic,
                raw_pct: spread(&raw),
                ke_corrected_pct: spread(&ke),
                paired_seeds: paired,
                unpaired_seeds: unpaired,
                mean_fuel_g,
                mean_distance_m: spread(&dist).map(|s| s.mean),
                from_suite: false,
            }
        })
        .collect()
}

fn from_suite_spread(s: &SuiteSpread) -> Option<Spread> {
    s.mean.map(|mean| Spread {
        mean,
        sd: s.sd,
        n: s.per_seed.len(),
    })
}

/// Replaces the relative figures by the suite's aggregates where results.json has the case
/// (the suite keys maps by file stem; the summaries by the map's name: matched through the
/// suite's run records).
pub fn apply_suite_aggregates(rel: &mut [RelativeFuel], results: &Results) {
    let name_of = |stem: &str| {
        results
            .runs
            .iter()
            .find(|r| r.key.map == stem)
            .map_or_else(|| stem.to_owned(), |r| r.map_name.clone())
    };
    for a in &results.aggregates {
        let map = name_of(&a.map);
        if let Some(c) = rel
            .iter_mut()
            .find(|c| c.map == map && c.traffic == a.traffic)
        {
            c.raw_pct = from_suite_spread(&a.rel_fuel_pct);
            c.ke_corrected_pct = from_suite_spread(&a.rel_fuel_ke_pct);
            c.unpaired_seeds.retain(|s| !a.paired_seeds.contains(s));
            c.unpaired_seeds.extend(
                c.paired_seeds
                    .iter()
                    .filter(|s| !a.paired_seeds.contains(s)),
            );
            c.unpaired_seeds.sort_unstable();
            c.paired_seeds = a.paired_seeds.clone();
            if let (Some(mc), Some(lf)) = (a.multicruise.fuel_g_mean, a.lane_following.fuel_g_mean)
            {
                c.mean_fuel_g = Some((mc, lf));
            }
            c.from_suite = true;
        }
    }
}

/// Safety figures of one map × traffic × protocol over its seeds.
#[derive(Debug, Clone)]
pub struct SafetyRow {
    pub map: String,
    pub traffic: String,
    pub protocol: String,
    pub runs: usize,
    pub failed: usize,
    /// Collisions summed over the runs.
    pub collisions: usize,
    /// Smallest gap to a vehicle ahead over the runs [m].
    pub min_gap_m: Option<f64>,
    /// Smallest time to collision over the runs [s].
    pub min_ttc_s: Option<f64>,
    /// Planner ticks on the fallback, summed over the runs.
    pub fallback_ticks: u64,
    pub planner_ticks: u64,
    /// Aborted lane changes summed over the runs.
    pub aborted_lane_changes: u32,
    pub lane_changes: u32,
}

fn min_opt(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, None) => x,
        (None, y) => y,
    }
}

/// Safety figures per map × traffic × protocol, in name order.
pub fn safety(data: &SuiteData) -> Vec<SafetyRow> {
    let mut rows: BTreeMap<(String, String, String), SafetyRow> = BTreeMap::new();
    for (_, r) in data.records() {
        let key = (r.map.clone(), r.traffic.clone(), r.protocol.clone());
        let row = rows.entry(key).or_insert_with(|| SafetyRow {
            map: r.map.clone(),
            traffic: r.traffic.clone(),
            protocol: r.protocol.clone(),
            runs: 0,
            failed: 0,
            collisions: 0,
            min_gap_m: None,
            min_ttc_s: None,
            fallback_ticks: 0,
            planner_ticks: 0,
            aborted_lane_changes: 0,
            lane_changes: 0,
        });
        row.runs += 1;
        row.failed += usize::from(!r.ok());
        row.collisions += r.collisions;
        row.min_gap_m = min_opt(row.min_gap_m, r.min_gap_m.filter(|g| g.is_finite()));
        row.min_ttc_s = min_opt(row.min_ttc_s, r.min_ttc_s.filter(|t| t.is_finite()));
        row.fallback_ticks += r.fallback_ticks;
        row.planner_ticks += r.planner_ticks;
        row.aborted_lane_changes += r.aborted_lane_changes;
        row.lane_changes += r.lane_changes;
    }
    rows.into_values().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_is_mean_and_sample_sd() {
        let s = spread(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert!((s.mean - 2.5).abs() < 1e-12);
        assert!((s.sd.unwrap() - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(s.n, 4);
        assert_eq!(spread(&[7.0]).unwrap().sd, None);
        assert!(spread(&[]).is_none());
    }

    #[test]
    fn relative_fuel_is_negative_for_a_saving() {
        assert!((relative_pct(90.0, 100.0).unwrap() + 10.0).abs() < 1e-12);
        assert!((relative_pct(132.0, 100.0).unwrap() - 32.0).abs() < 1e-12);
        assert_eq!(relative_pct(1.0, 0.0), None);
    }
}
