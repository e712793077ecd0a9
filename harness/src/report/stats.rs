//! Figures computed from the run summaries: MultiCruise's relative fuel against the
//! lane-following baseline per map × traffic (paired by seed), and safety figures per
//! map × traffic × protocol.
//!
//! Sign convention: relative fuel = (fuel_MultiCruise − fuel_baseline) / fuel_baseline · 100 [%],
//! so a negative figure is a saving. (The paper reports savings as positive percentages.)

use std::collections::BTreeMap;

use multicruise_planner::Protocol;

use super::data::SuiteData;
use crate::scenario::RunSummary;
use crate::stats::spread::{mean, min_present};
use crate::stats::{Spread, relative_pct};
use crate::suite::results::Results;

/// The protocol names as `summary.json` spells them.
pub const MULTICRUISE: &str = Protocol::MultiCruise.as_str();
pub const LANE_FOLLOWING: &str = Protocol::LaneFollowing.as_str();

/// A map × traffic level.
pub type Case = (String, String);

/// MultiCruise's fuel against the baseline on one map × traffic level.
#[derive(Debug, Clone)]
pub struct RelativeFuel {
    pub map: String,
    pub traffic: String,
    /// Relative fuel from `fuel_g` [%] over the paired seeds.
    pub raw_pct: Spread,
    /// Relative fuel from `fuel_g_ke_corrected` [%] over the paired seeds.
    pub ke_corrected_pct: Spread,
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

/// The runs of one map × traffic level: seed → protocol name → summary.
type CaseRuns<'a> = BTreeMap<u64, BTreeMap<&'a str, &'a RunSummary>>;

/// Relative fuel for every map × traffic level that has runs, in name order.
pub fn relative_fuel(data: &SuiteData) -> Vec<RelativeFuel> {
    let mut cases: BTreeMap<Case, CaseRuns> = BTreeMap::new();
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
        .map(|((map, traffic), seeds)| case_relative_fuel(map, traffic, &seeds))
        .collect()
}

/// Relative fuel of one case over the seeds with an ok run of both protocols.
fn case_relative_fuel(map: String, traffic: String, seeds: &CaseRuns) -> RelativeFuel {
    let (mut raw, mut ke, mut paired, mut unpaired) = (vec![], vec![], vec![], vec![]);
    let (mut fuel_mc, mut fuel_lf, mut dist) = (vec![], vec![], vec![]);
    for (seed, by_protocol) in seeds {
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
    let mean_fuel_g = mean(fuel_mc.iter().copied()).zip(mean(fuel_lf.iter().copied()));
    RelativeFuel {
        map,
        traffic,
        raw_pct: Spread::of(raw),
        ke_corrected_pct: Spread::of(ke),
        paired_seeds: paired,
        unpaired_seeds: unpaired,
        mean_fuel_g,
        mean_distance_m: mean(dist.iter().copied()),
        from_suite: false,
    }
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
            c.raw_pct = a.rel_fuel_pct.clone();
            c.ke_corrected_pct = a.rel_fuel_ke_pct.clone();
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
    pub protocol: Protocol,
    pub runs: usize,
    pub failed: usize,
    /// Collisions summed over the runs.
    pub collisions: usize,
    /// Stop lines crossed on red, summed over the runs (failed ones included: such a run is
    /// failed).
    pub red_lights_run: u64,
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

/// Safety figures per map × traffic × protocol, in name order.
pub fn safety(data: &SuiteData) -> Vec<SafetyRow> {
    let mut rows: BTreeMap<(String, String, &str), SafetyRow> = BTreeMap::new();
    for (_, r) in data.records() {
        let key = (r.map.clone(), r.traffic.clone(), r.protocol.as_str());
        let row = rows.entry(key).or_insert_with(|| SafetyRow {
            map: r.map.clone(),
            traffic: r.traffic.clone(),
            protocol: r.protocol,
            runs: 0,
            failed: 0,
            collisions: 0,
            red_lights_run: 0,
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
        row.red_lights_run += u64::from(r.red_lights_run);
        row.min_gap_m =
            min_present([row.min_gap_m, r.min_gap_m.filter(|g| g.is_finite())].into_iter());
        row.min_ttc_s =
            min_present([row.min_ttc_s, r.min_ttc_s.filter(|t| t.is_finite())].into_iter());
        row.fallback_ticks += r.fallback_ticks;
        row.planner_ticks += r.planner_ticks;
        row.aborted_lane_changes += r.aborted_lane_changes;
        row.lane_changes += r.lane_changes;
    }
    rows.into_values().collect()
}
