//! Aggregates per map × traffic level: MultiCruise against the lane-following baseline, paired
//! by seed, and the safety figures of both.
//!
//! Relative fuel per seed = (fuel_MultiCruise − fuel_lane-following) / fuel_lane-following ·
//! 100 % (negative = MultiCruise saves fuel), for raw fuel (`fuel_g`) and kinetic-energy
//! corrected fuel (`fuel_g_ke_corrected`); travel-time difference per seed =
//! t_MultiCruise − t_lane-following [s]. Only seeds where both protocols finished ok (and,
//! for the time, both reached the end) are paired. Failed runs count in `failed_runs` only.

use multicruise_planner::Protocol;
use serde::{Deserialize, Serialize};

pub use crate::stats::Spread;
use crate::stats::relative_pct;
use crate::stats::spread::{mean, min_present as min_opt};

use super::results::RunRecord;

/// One protocol's runs of a map × traffic level (ok runs only in the means).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ProtocolStats {
    pub ok_runs: usize,
    pub failed_runs: usize,
    /// Means over ok runs [g], [g], [s] (time: over ok runs that reached the end).
    pub fuel_g_mean: Option<f64>,
    pub fuel_g_ke_corrected_mean: Option<f64>,
    pub travel_time_s_mean: Option<f64>,
    /// Mean lane changes per ok run: all, mandatory, aborted.
    pub lane_changes_mean: Option<f64>,
    pub mandatory_lane_changes_mean: Option<f64>,
    pub aborted_lane_changes_mean: Option<f64>,
    /// Σ collisions, min gap [m], min TTC [s], Σ fallback ticks over ok runs.
    pub collisions_sum: u64,
    pub min_gap_m: Option<f64>,
    pub min_ttc_s: Option<f64>,
    pub fallback_ticks_sum: u64,
}

/// One map × traffic level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Aggregate {
    pub map: String,
    pub traffic: String,
    /// Seeds where both protocols finished ok, ascending.
    pub paired_seeds: Vec<u64>,
    /// Relative fuel of MultiCruise, raw fuel_g [%].
    pub rel_fuel_pct: Spread,
    /// Relative fuel of MultiCruise, fuel_g_ke_corrected [%].
    pub rel_fuel_ke_pct: Spread,
    /// t_MultiCruise − t_lane-following [s].
    pub travel_time_diff_s: Spread,
    pub multicruise: ProtocolStats,
    pub lane_following: ProtocolStats,
    /// Over both protocols' ok runs: Σ collisions, min gap [m], min TTC [s], Σ fallback ticks.
    pub collisions_sum: u64,
    pub min_gap_m: Option<f64>,
    pub min_ttc_s: Option<f64>,
    pub fallback_ticks_sum: u64,
    pub ok_runs: usize,
    pub failed_runs: usize,
}

fn protocol_stats(runs: &[&RunRecord]) -> ProtocolStats {
    let ok: Vec<_> = runs
        .iter()
        .filter(|r| r.is_ok())
        .filter_map(|r| r.metrics.as_ref())
        .collect();
    ProtocolStats {
        ok_runs: ok.len(),
        failed_runs: runs.len() - ok.len(),
        fuel_g_mean: mean(ok.iter().map(|m| m.fuel_g)),
        fuel_g_ke_corrected_mean: mean(ok.iter().map(|m| m.fuel_g_ke_corrected)),
        travel_time_s_mean: mean(ok.iter().filter_map(|m| m.travel_time_s)),
        lane_changes_mean: mean(ok.iter().map(|m| f64::from(m.lane_changes))),
        mandatory_lane_changes_mean: mean(ok.iter().map(|m| f64::from(m.mandatory_lane_changes))),
        aborted_lane_changes_mean: mean(ok.iter().map(|m| f64::from(m.aborted_lane_changes))),
        collisions_sum: ok.iter().map(|m| m.collisions).sum(),
        min_gap_m: min_opt(ok.iter().map(|m| m.min_gap_m)),
        min_ttc_s: min_opt(ok.iter().map(|m| m.min_ttc_s)),
        fallback_ticks_sum: ok.iter().map(|m| m.fallback_ticks).sum(),
    }
}

/// Aggregates of `runs` (any order) per map × traffic level, sorted by (map, traffic).
pub fn aggregate(runs: &[RunRecord]) -> Vec<Aggregate> {
    let mut groups: std::collections::BTreeMap<(&str, &str), Vec<&RunRecord>> = Default::default();
    for r in runs {
        groups
            .entry((&r.key.map, &r.key.traffic))
            .or_default()
            .push(r);
    }
    groups
        .into_iter()
        .map(|((map, traffic), group)| {
            let of = |p: &str| -> Vec<&RunRecord> {
                group
                    .iter()
                    .copied()
                    .filter(|r| r.key.protocol == p)
                    .collect()
            };
            let (mc, lf) = (
                of(Protocol::MultiCruise.as_str()),
                of(Protocol::LaneFollowing.as_str()),
            );
            let ok_by_seed =
                |rs: &[&RunRecord]| -> std::collections::BTreeMap<u64, super::results::RunMetrics> {
                    rs.iter()
                        .filter(|r| r.is_ok())
                        .filter_map(|r| r.metrics.clone().map(|m| (r.key.seed, m)))
                        .collect()
                };
            let (mc_ok, lf_ok) = (ok_by_seed(&mc), ok_by_seed(&lf));
            let pairs: Vec<_> = mc_ok
                .iter()
                .filter_map(|(s, m)| lf_ok.get(s).map(|l| (*s, m, l)))
                .collect();
            let mcs = protocol_stats(&mc);
            let lfs = protocol_stats(&lf);
            let ok_runs = group.iter().filter(|r| r.is_ok()).count();
            Aggregate {
                map: map.to_owned(),
                traffic: traffic.to_owned(),
                paired_seeds: pairs.iter().map(|p| p.0).collect(),
                rel_fuel_pct: Spread::of(
                    pairs
                        .iter()
                        .filter_map(|(_, m, l)| relative_pct(m.fuel_g, l.fuel_g))
                        .collect(),
                ),
                rel_fuel_ke_pct: Spread::of(
                    pairs
                        .iter()
                        .filter_map(|(_, m, l)| {
                            relative_pct(m.fuel_g_ke_corrected, l.fuel_g_ke_corrected)
                        })
                        .collect(),
                ),
                travel_time_diff_s: Spread::of(
                    pairs
                        .iter()
                        .filter_map(|(_, m, l)| Some(m.travel_time_s? - l.travel_time_s?))
                        .collect(),
                ),
                collisions_sum: mcs.collisions_sum + lfs.collisions_sum,
                min_gap_m: min_opt([mcs.min_gap_m, lfs.min_gap_m].into_iter()),
                min_ttc_s: min_opt([mcs.min_ttc_s, lfs.min_ttc_s].into_iter()),
                fallback_ticks_sum: mcs.fallback_ticks_sum + lfs.fallback_ticks_sum,
                ok_runs,
                failed_runs: group.len() - ok_runs,
                multicruise: mcs,
                lane_following: lfs,
            }
        })
        .collect()
}
