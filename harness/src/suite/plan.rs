//! Which runs a suite makes: the map files found, × traffic levels × protocols × seeds, filtered.
//!
//! `--maps` takes folders and files. A folder contributes every `*.toml` in it except the
//! traffic presets (`traffic.toml` and the `--traffic-presets` file), sorted by file name: for
//! maps/ that is simple.toml and map_a.toml … map_f.toml. A map without background traffic
//! (`background_traffic = false`, the simple scenario) has nothing for the traffic level to
//! change, so it is run once per protocol × seed with the first requested level (`moderate` by
//! default) instead of once per level.

use std::path::{Path, PathBuf};

use super::error::SuiteError;
use super::results::RunKey;
use crate::lead_amplitude::LeadAmplitude;

/// A map file of the suite.
#[derive(Debug, Clone)]
pub struct MapEntry {
    pub path: PathBuf,
    /// File stem: the map part of run ids.
    pub stem: String,
    /// `name = …` of the map file.
    pub name: String,
    pub background_traffic: bool,
    /// Whether a scripted vehicle has an `oscillation` (what `--lead-amplitudes-mps` sweeps).
    pub unsteady_lead: bool,
}

/// One planned run.
#[derive(Debug, Clone)]
pub struct PlannedRun {
    pub key: RunKey,
    pub map: MapEntry,
}

/// Map files named by `--maps` (folders expanded), in order; `presets` is left out.
pub fn find_maps(args: &[PathBuf], presets: Option<&Path>) -> Result<Vec<MapEntry>, SuiteError> {
    let mut files = Vec::new();
    for a in args {
        if a.is_dir() {
            let rd = std::fs::read_dir(a).map_err(|source| SuiteError::Read {
                path: a.clone(),
                source,
            })?;
            let mut found: Vec<PathBuf> = Vec::new();
            for e in rd {
                let p = e
                    .map_err(|source| SuiteError::Read {
                        path: a.clone(),
                        source,
                    })?
                    .path();
                let is_toml = p.extension().is_some_and(|x| x == "toml") && p.is_file();
                let is_presets = p.file_name().is_some_and(|n| n == "traffic.toml")
                    || presets.is_some_and(|t| same_file(t, &p));
                if is_toml && !is_presets {
                    found.push(p);
                }
            }
            if found.is_empty() {
                return Err(SuiteError::NoMaps { path: a.clone() });
            }
            found.sort();
            files.extend(found);
        } else if a.is_file() {
            files.push(a.clone());
        } else {
            // Name the folder a relative path was taken against (a suite run outside the
            // repository root does not find the default `maps`).
            let shown = std::path::absolute(a).unwrap_or_else(|_| a.clone());
            return Err(SuiteError::NotAMap { path: shown });
        }
    }
    let mut maps: Vec<MapEntry> = Vec::new();
    for path in files {
        let map = multicruise_world::Map::load(&path).map_err(|e| SuiteError::Map {
            path: path.clone(),
            message: crate::errors::error_chain(&e),
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        if let Some(prev) = maps.iter().find(|m| m.stem == stem) {
            return Err(SuiteError::DuplicateMap {
                stem,
                first: prev.path.clone(),
                second: path,
            });
        }
        maps.push(MapEntry {
            path,
            stem,
            unsteady_lead: map.lead_amplitude_mps().is_some(),
            name: map.name,
            background_traffic: map.background_traffic,
        });
    }
    Ok(maps)
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// Every run: maps × traffic levels (one level for maps without background traffic) × lead
/// amplitudes (none when `amplitudes` is empty) × protocols × seeds 1..=`seeds`, keeping those
/// whose id matches one of `only` (all if empty); sorted by key.
pub fn plan(
    maps: &[MapEntry],
    traffic: &[String],
    amplitudes: &[LeadAmplitude],
    protocols: &[String],
    seeds: u64,
    only: &[String],
) -> Vec<PlannedRun> {
    let amplitudes: Vec<Option<LeadAmplitude>> = if amplitudes.is_empty() {
        vec![None]
    } else {
        amplitudes.iter().copied().map(Some).collect()
    };
    let mut runs = Vec::new();
    for m in maps {
        let levels = if m.background_traffic {
            traffic
        } else {
            &traffic[..traffic.len().min(1)]
        };
        for t in levels {
            for a in &amplitudes {
                for p in protocols {
                    for seed in 1..=seeds {
                        let key = RunKey {
                            map: m.stem.clone(),
                            traffic: t.clone(),
                            lead_amplitude_mps: *a,
                            protocol: p.clone(),
                            seed,
                        };
                        let id = key.id();
                        if only.is_empty() || only.iter().any(|g| glob_match(g, &id)) {
                            runs.push(PlannedRun {
                                key,
                                map: m.clone(),
                            });
                        }
                    }
                }
            }
        }
    }
    runs.sort_by(|a, b| a.key.cmp(&b.key));
    runs
}

/// Shell-style match of the whole `text`: `*` any run of characters, `?` one character.
pub fn glob_match(pattern: &str, text: &str) -> bool {
    let p: Vec<char> = pattern.chars().collect();
    let t: Vec<char> = text.chars().collect();
    // Iterative matcher with backtracking to the last `*`.
    let (mut pi, mut ti) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while ti < t.len() {
        if pi < p.len() && (p[pi] == '?' || p[pi] == t[ti]) {
            pi += 1;
            ti += 1;
        } else if pi < p.len() && p[pi] == '*' {
            star = Some((pi, ti));
            pi += 1;
        } else if let Some((sp, st)) = star {
            pi = sp + 1;
            ti = st + 1;
            star = Some((sp, st + 1));
        } else {
            return false;
        }
    }
    p[pi..].iter().all(|c| *c == '*')
}

#[cfg(test)]
mod tests {
    use super::glob_match;

    #[test]
    fn globs_match_whole_ids() {
        assert!(glob_match("map_a_*", "map_a_heavy_multicruise_s1"));
        assert!(glob_match("*_s?", "simple_moderate_lane-following_s3"));
        assert!(!glob_match("*_s?", "simple_moderate_lane-following_s10"));
        assert!(glob_match("*heavy*", "map_f_heavy_multicruise_s2"));
        assert!(!glob_match("map_a", "map_a_heavy_multicruise_s1"));
        assert!(glob_match("*", ""));
        assert!(!glob_match("a*b", "acbd"));
    }
}
