//! What a run depends on, and its fingerprint: a finished run is reused by a rerun of the
//! suite only if its stored inputs equal the current ones.
//!
//! Files enter by content digest (64-bit FNV-1a, hex; a change detector, not a cryptographic
//! hash) and path; the FMU also by its GUID. The harness enters by its package version only, so
//! a rebuilt binary of the same version reuses earlier runs — delete the run folders (or use
//! another `--out`) after changing the harness's code.

use crate::lead_amplitude::LeadAmplitude;
use crate::sim::params::RecordLevel;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::SuiteError;

pub use crate::digest::fnv1a_hex;

/// A file the runs read: path as given and content digest.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileDigest {
    pub path: PathBuf,
    pub digest: String,
}

impl FileDigest {
    pub fn of(path: &Path) -> Result<Self, SuiteError> {
        let bytes = std::fs::read(path).map_err(|source| SuiteError::Read {
            path: path.to_owned(),
            source,
        })?;
        Ok(Self {
            path: path.to_owned(),
            digest: fnv1a_hex(&bytes),
        })
    }

    /// A file that is not there and not needed (the default traffic presets of a suite whose
    /// maps have no background traffic): `digest` is [`FileDigest::ABSENT`].
    pub fn absent(path: &Path) -> Self {
        Self {
            path: path.to_owned(),
            digest: Self::ABSENT.into(),
        }
    }

    /// The digest of an absent file.
    pub const ABSENT: &'static str = "absent";
}

/// The FMU every run uses.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FmuInputs {
    pub file: FileDigest,
    pub guid: String,
    pub model_name: String,
    /// Variable mapping; `null` = the bundled FMU's mapping.
    pub mapping: Option<FileDigest>,
    /// `native` or `fmpy`.
    pub backend: String,
}

/// Inputs common to all runs of a suite (results.json `inputs`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SuiteInputs {
    pub harness_version: String,
    /// Map files, in the order found.
    pub maps: Vec<FileDigest>,
    pub traffic_presets: FileDigest,
    pub fmu: FmuInputs,
    /// `null` = the bundled fuel table.
    pub fuel_table: Option<FileDigest>,
    /// `null` = the planner's defaults.
    pub planner_params: Option<FileDigest>,
    /// Seeds 1..=N.
    pub seeds: u64,
    pub traffic_levels: Vec<String>,
    pub protocols: Vec<String>,
    /// `--only` patterns, if any.
    pub only: Vec<String>,
    /// `--lead-amplitudes-mps` of a sweep, ascending; left out when none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lead_amplitudes_mps: Vec<LeadAmplitude>,
    /// `--shard K/N` of a suite that ran a share of the plan; absent for the whole plan (a
    /// local suite without `--shard`, or `multicruise merge`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<String>,
    /// The traffic window of every run (`--traffic-window on`), extents in metres; left out
    /// when off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub traffic_window: Option<crate::traffic_window::StoredWindow>,
}

/// Everything one run depends on (stored as runs/<id>/suite_inputs.json).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunInputs {
    pub harness_version: String,
    pub map: FileDigest,
    pub traffic_presets: FileDigest,
    pub traffic: String,
    pub protocol: String,
    pub seed: u64,
    /// The unsteady lead's amplitude [m/s] of a sweep; left out when none, so that
    /// fingerprints of other runs are those of earlier versions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lead_amplitude_mps: Option<LeadAmplitude>,
    pub fmu: FmuInputs,
    pub fuel_table: Option<FileDigest>,
    pub planner_params: Option<FileDigest>,
    /// The recording level (`--record`); left out of the canonical form at the default, so
    /// that fingerprints of default runs are those of earlier versions.
    #[serde(default, skip_serializing_if = "is_default_record")]
    pub record: RecordLevel,
    /// The traffic window (`--traffic-window on`), extents in metres; left out when off, so
    /// that fingerprints of unwindowed runs are those of earlier versions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub traffic_window: Option<crate::traffic_window::StoredWindow>,
}

fn is_default_record(r: &RecordLevel) -> bool {
    *r == RecordLevel::Default
}

impl RunInputs {
    /// Digest of the inputs' canonical JSON form.
    pub fn fingerprint(&self) -> String {
        // Struct fields serialise in declaration order: the form is canonical.
        fnv1a_hex(serde_json::to_string(self).unwrap_or_default().as_bytes())
    }
}
