//! Aggregates per map × traffic level (× lead amplitude in a sweep): MultiCruise against each
//! baseline, paired by seed, and the safety figures of every protocol.
//!
//! Relative fuel per seed = (fuel_MultiCruise − fuel_lane-following) / fuel_lane-following ·
//! 100 % (negative = MultiCruise saves fuel), for raw fuel (`fuel_g`) and kinetic-energy
//! corrected fuel (`fuel_g_ke_corrected`); travel-time difference per seed =
//! t_MultiCruise − t_lane-following [s]. Only seeds where both protocols finished ok (and,
//! for the time, both reached the end) are paired. Failed runs count in `failed_runs` only.
//!
//! Against each baseline ([`Versus`]) also: relative fuel on the highway segments alone
//! (`highway_fuel_g`), and the fuel–time trade, mean Δfuel / −(mean Δt) [g/s]
//! ([`crate::stats::trade::fuel_per_time_saved_g_per_s`]; `null` when |mean Δt| < 1 s).

use multicruise_planner::{LanePolicy, Protocol};
use serde::{Deserialize, Serialize};

pub use crate::stats::Spread;
use crate::stats::relative_pct;
use crate::stats::spread::{mean, min_present as min_opt};
use crate::stats::trade::fuel_per_time_saved_g_per_s;

use super::results::{RunMetrics, RunRecord};
use crate::lead_amplitude::LeadAmplitude;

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
    /// Means over ok runs with highway figures: fuel [g] and time [s] on highway segments.
    #[serde(default)]
    pub highway_fuel_g_mean: Option<f64>,
    #[serde(default)]
    pub highway_time_s_mean: Option<f64>,
    /// Mean completed lane changes per ok run by the segment kind where they started
    /// (`arterial`, `on_ramp`, `highway`, `off_ramp`); empty when no run recorded them.
    #[serde(default)]
    pub lane_changes_by_kind_mean: std::collections::BTreeMap<String, KindLaneChanges>,
    /// Σ collisions, min gap [m], min TTC [s], Σ fallback ticks over ok runs.
    pub collisions_sum: u64,
    /// Σ stop lines crossed on red over *all* runs with figures: a run that ran a red light is
    /// failed, so a sum over ok runs would always be 0.
    #[serde(default)]
    pub red_lights_run_sum: u64,
    pub min_gap_m: Option<f64>,
    pub min_ttc_s: Option<f64>,
    pub fallback_ticks_sum: u64,
}

/// One map × traffic level (× lead amplitude in a sweep).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Aggregate {
    pub map: String,
    pub traffic: String,
    /// The unsteady lead's amplitude [m/s] of a sweep's runs; absent outside sweeps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lead_amplitude_mps: Option<LeadAmplitude>,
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
    /// MultiCruise against every baseline (stay-in-lane protocol) that ran, in
    /// `Protocol::ALL` order: the relative figures above are the `lane-following` entry.
    #[serde(default)]
    pub versus: Vec<Versus>,
    /// Every protocol that ran, by name.
    #[serde(default)]
    pub protocols: std::collections::BTreeMap<String, ProtocolStats>,
    /// Over every protocol's ok runs: Σ collisions, min gap [m], min TTC [s], Σ fallback ticks.
    pub collisions_sum: u64,
    /// Σ stop lines crossed on red over every protocol's runs, failed ones included.
    #[serde(default)]
    pub red_lights_run_sum: u64,
    pub min_gap_m: Option<f64>,
    pub min_ttc_s: Option<f64>,
    pub fallback_ticks_sum: u64,
    pub ok_runs: usize,
    pub failed_runs: usize,
}

/// Mean lane changes of one segment kind per run [–].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct KindLaneChanges {
    pub discretionary: f64,
    pub mandatory: f64,
}

/// Mean lane changes per segment kind over the runs in `ok` that recorded them.
fn lane_changes_by_kind(ok: &[&RunMetrics]) -> std::collections::BTreeMap<String, KindLaneChanges> {
    let with: Vec<_> = ok.iter().filter_map(|m| m.by_segment_kind).collect();
    let mut out = std::collections::BTreeMap::new();
    if with.is_empty() {
        return out;
    }
    for kind in [
        multicruise_world::SegmentKind::Arterial,
        multicruise_world::SegmentKind::OnRamp,
        multicruise_world::SegmentKind::Highway,
        multicruise_world::SegmentKind::OffRamp,
    ] {
        let of = |f: &dyn Fn(&crate::sim::by_kind::KindFigures) -> u32| {
            mean(with.iter().map(|b| f64::from(f(b.get(kind))))).unwrap_or(0.0)
        };
        out.insert(
            kind.as_str().to_owned(),
            KindLaneChanges {
                discretionary: of(&|k| k.discretionary_lane_changes),
                mandatory: of(&|k| k.mandatory_lane_changes),
            },
        );
    }
    out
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
        highway_fuel_g_mean: mean(ok.iter().filter_map(|m| m.highway_fuel_g)),
        highway_time_s_mean: mean(ok.iter().filter_map(|m| m.highway_time_s)),
        lane_changes_by_kind_mean: lane_changes_by_kind(&ok),
        collisions_sum: ok.iter().map(|m| m.collisions).sum(),
        red_lights_run_sum: runs
            .iter()
            .filter_map(|r| r.metrics.as_ref())
            .map(|m| m.red_lights_run)
            .sum(),
        min_gap_m: min_opt(ok.iter().map(|m| m.min_gap_m)),
        min_ttc_s: min_opt(ok.iter().map(|m| m.min_ttc_s)),
        fallback_ticks_sum: ok.iter().map(|m| m.fallback_ticks).sum(),
    }
}

/// MultiCruise against one baseline protocol on a map × traffic level, paired by seed.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Versus {
    /// The baseline protocol (`lane-following`, `lane-following-acc`).
    pub baseline: String,
    /// Seeds where both finished ok, ascending.
    pub paired_seeds: Vec<u64>,
    /// Relative fuel of MultiCruise against the baseline, raw fuel_g [%] (negative = saving).
    pub rel_fuel_pct: Spread,
    /// The same from fuel_g_ke_corrected [%].
    pub rel_fuel_ke_pct: Spread,
    /// t_MultiCruise − t_baseline [s].
    pub travel_time_diff_s: Spread,
    /// Relative fuel on the highway segments alone, highway_fuel_g [%] (negative = saving),
    /// over the paired seeds where both runs drove on a highway.
    #[serde(default)]
    pub rel_fuel_highway_pct: Spread,
    /// Highway time t_MultiCruise − t_baseline [s].
    #[serde(default)]
    pub highway_time_diff_s: Spread,
    /// fuel_MultiCruise − fuel_baseline [g], raw and KE-corrected.
    #[serde(default)]
    pub fuel_diff_g: Spread,
    #[serde(default)]
    pub fuel_ke_diff_g: Spread,
    /// Fuel per second of travel time saved [g/s]: mean fuel_diff_g / −(mean
    /// travel_time_diff_s), raw and KE-corrected; positive = fuel paid for time (or saved by
    /// arriving later), negative = fuel and time saved together; `null` when |mean Δt| < 1 s.
    #[serde(default)]
    pub fuel_per_time_saved_g_per_s: Option<f64>,
    #[serde(default)]
    pub fuel_ke_per_time_saved_g_per_s: Option<f64>,
}

type OkBySeed = std::collections::BTreeMap<u64, super::results::RunMetrics>;

/// The ok runs of `rs` by seed.
fn ok_by_seed(rs: &[&RunRecord]) -> OkBySeed {
    rs.iter()
        .filter(|r| r.is_ok())
        .filter_map(|r| r.metrics.clone().map(|m| (r.key.seed, m)))
        .collect()
}

/// `candidate` against `baseline` over the seeds where both finished ok.
fn versus(baseline: &str, candidate: &OkBySeed, base: &OkBySeed) -> Versus {
    let pairs: Vec<_> = candidate
        .iter()
        .filter_map(|(s, m)| base.get(s).map(|l| (*s, m, l)))
        .collect();
    let spread = |f: &dyn Fn(&RunMetrics, &RunMetrics) -> Option<f64>| {
        Spread::of(pairs.iter().filter_map(|(_, m, l)| f(m, l)).collect())
    };
    // The trade pairs fuel and time over the same seeds: those where both reached the end.
    let timed = |f: &dyn Fn(&RunMetrics) -> f64| {
        Spread::of(
            pairs
                .iter()
                .filter(|(_, m, l)| m.travel_time_s.is_some() && l.travel_time_s.is_some())
                .map(|(_, m, l)| f(m) - f(l))
                .collect(),
        )
    };
    let travel_time_diff_s = spread(&|m, l| Some(m.travel_time_s? - l.travel_time_s?));
    let trade =
        |d_fuel: &Spread| fuel_per_time_saved_g_per_s(d_fuel.mean?, travel_time_diff_s.mean?);
    let timed_fuel = timed(&|m| m.fuel_g);
    let timed_fuel_ke = timed(&|m| m.fuel_g_ke_corrected);
    Versus {
        baseline: baseline.to_owned(),
        paired_seeds: pairs.iter().map(|p| p.0).collect(),
        rel_fuel_pct: spread(&|m, l| relative_pct(m.fuel_g, l.fuel_g)),
        rel_fuel_ke_pct: spread(&|m, l| relative_pct(m.fuel_g_ke_corrected, l.fuel_g_ke_corrected)),
        rel_fuel_highway_pct: spread(&|m, l| relative_pct(m.highway_fuel_g?, l.highway_fuel_g?)),
        highway_time_diff_s: spread(&|m, l| Some(m.highway_time_s? - l.highway_time_s?)),
        fuel_diff_g: spread(&|m, l| Some(m.fuel_g - l.fuel_g)),
        fuel_ke_diff_g: spread(&|m, l| Some(m.fuel_g_ke_corrected - l.fuel_g_ke_corrected)),
        fuel_per_time_saved_g_per_s: trade(&timed_fuel),
        fuel_ke_per_time_saved_g_per_s: trade(&timed_fuel_ke),
        travel_time_diff_s,
    }
}

/// The group of an aggregate: map, traffic level, lead amplitude.
type GroupKey<'a> = (&'a str, &'a str, Option<LeadAmplitude>);

/// Aggregates of `runs` (any order) per map × traffic level × lead amplitude, sorted by (map,
/// traffic, amplitude); without sweeps, per map × traffic level.
pub fn aggregate(runs: &[RunRecord]) -> Vec<Aggregate> {
    let mut groups: std::collections::BTreeMap<GroupKey, Vec<&RunRecord>> = Default::default();
    for r in runs {
        groups
            .entry((&r.key.map, &r.key.traffic, r.key.lead_amplitude_mps))
            .or_default()
            .push(r);
    }
    groups
        .into_iter()
        .map(|((map, traffic, lead_amplitude_mps), group)| {
            let of = |p: Protocol| -> Vec<&RunRecord> {
                group
                    .iter()
                    .copied()
                    .filter(|r| r.key.protocol == p.as_str())
                    .collect()
            };
            let mc_ok = ok_by_seed(&of(Protocol::MultiCruise));
            let present: Vec<Protocol> = Protocol::ALL
                .into_iter()
                .filter(|p| !of(*p).is_empty())
                .collect();
            let protocols: std::collections::BTreeMap<String, ProtocolStats> = present
                .iter()
                .map(|p| (p.as_str().to_owned(), protocol_stats(&of(*p))))
                .collect();
            let against: Vec<Versus> = present
                .iter()
                .filter(|p| p.lane_policy() == LanePolicy::StayInLane)
                .map(|p| versus(p.as_str(), &mc_ok, &ok_by_seed(&of(*p))))
                .collect();
            let lf = versus(
                Protocol::LaneFollowing.as_str(),
                &mc_ok,
                &ok_by_seed(&of(Protocol::LaneFollowing)),
            );
            let mcs = protocol_stats(&of(Protocol::MultiCruise));
            let lfs = protocol_stats(&of(Protocol::LaneFollowing));
            let all = || protocols.values();
            let ok_runs = group.iter().filter(|r| r.is_ok()).count();
            Aggregate {
                map: map.to_owned(),
                traffic: traffic.to_owned(),
                lead_amplitude_mps,
                paired_seeds: lf.paired_seeds,
                rel_fuel_pct: lf.rel_fuel_pct,
                rel_fuel_ke_pct: lf.rel_fuel_ke_pct,
                travel_time_diff_s: lf.travel_time_diff_s,
                collisions_sum: all().map(|s| s.collisions_sum).sum(),
                red_lights_run_sum: all().map(|s| s.red_lights_run_sum).sum(),
                min_gap_m: min_opt(all().map(|s| s.min_gap_m)),
                min_ttc_s: min_opt(all().map(|s| s.min_ttc_s)),
                fallback_ticks_sum: all().map(|s| s.fallback_ticks_sum).sum(),
                ok_runs,
                failed_runs: group.len() - ok_runs,
                multicruise: mcs,
                lane_following: lfs,
                versus: against,
                protocols,
            }
        })
        .collect()
}
