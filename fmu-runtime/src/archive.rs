//! Opening an `.fmu` file safely: the zip is checked entry by entry (zip-slip, links, sizes)
//! and extracted by the runtime itself BEFORE any backend sees it, so that neither the `fmi`
//! crate's nor FMPy's own extraction ever runs on an untrusted archive; and choosing the
//! interface (Co-Simulation or Model Exchange) the runtime will run.

use std::io::Read;
use std::path::{Path, PathBuf};

use super::description::{DescriptionError, FmiVersion, ModelDescription};

/// What the runtime supports, for refusal messages.
pub const SUPPORTED: &str = "FMI 2.0 or 3.0, Co-Simulation or Model Exchange, without clocks";

/// An archive that cannot be opened, or an FMU the runtime cannot run.
#[derive(Debug, thiserror::Error)]
pub enum ArchiveError {
    #[error("cannot read FMU {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    #[error("{path} is not an FMU: not a zip archive ({source})")]
    NotAZip {
        path: PathBuf,
        #[source]
        source: zip::result::ZipError,
    },

    #[error("{path} is not an FMU: corrupt zip entry {entry:?} ({detail})")]
    CorruptEntry {
        path: PathBuf,
        entry: String,
        detail: String,
    },

    #[error("{path} is not an FMU: it has no modelDescription.xml at the top level of the archive")]
    MissingModelDescription { path: PathBuf },

    #[error(
        "{path}: zip entry {entry:?} would be extracted outside the extraction folder \
         (absolute path or `..`); refusing the FMU"
    )]
    ZipSlip { path: PathBuf, entry: String },

    #[error("{path}: zip entry {entry:?} is a symbolic link; FMUs may not contain links")]
    SymlinkEntry { path: PathBuf, entry: String },

    #[error(
        "{path}: uncompressed size {bytes} bytes exceeds the limit of {limit} bytes \
         (zip bomb or absurd FMU); refusing the FMU"
    )]
    TooLarge {
        path: PathBuf,
        bytes: u64,
        limit: u64,
    },

    #[error("{path}: {entries} zip entries exceed the limit of {limit}; refusing the FMU")]
    TooManyEntries {
        path: PathBuf,
        entries: usize,
        limit: usize,
    },

    #[error("{path}: cannot extract to {dir}: {source}")]
    Extract {
        path: PathBuf,
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },

    #[error(transparent)]
    Description(#[from] DescriptionError),

    #[error(
        "{path}: the FMU has no Co-Simulation or Model Exchange interface (it offers {offered}); \
         the runtime runs {SUPPORTED}"
    )]
    NoSupportedInterface { path: PathBuf, offered: String },

    #[error(
        "{path}: the FMU uses FMI 3.0 clocks (variables {clocks}); the runtime runs {SUPPORTED}"
    )]
    Clocks { path: PathBuf, clocks: String },

    #[error(
        "{path}: no binary for this platform: expected {expected} in the archive; \
         the FMU has binaries for: {available}"
    )]
    NoBinary {
        path: PathBuf,
        expected: String,
        available: String,
    },
}

/// The FMI interface the runtime drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum InterfaceType {
    /// The FMU integrates itself (`doStep`).
    #[serde(rename = "CS")]
    CoSimulation,
    /// The runtime integrates the FMU's derivatives (see [`crate::integrator`]).
    #[serde(rename = "ME")]
    ModelExchange,
}

impl InterfaceType {
    pub fn as_str(self) -> &'static str {
        match self {
            InterfaceType::CoSimulation => "Co-Simulation",
            InterfaceType::ModelExchange => "Model Exchange",
        }
    }
}

/// The interface chosen for an FMU, with its binary.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunnableInterface {
    pub fmi_version: FmiVersion,
    pub kind: InterfaceType,
    pub model_identifier: String,
}

/// Limits applied to an FMU archive before it is extracted.
#[derive(Debug, Clone, Copy)]
pub struct ArchiveLimits {
    /// Total uncompressed size of all entries, bytes. Default 2 GiB: far above any real
    /// vehicle FMU (tens of MB), far below what fills a disk.
    pub max_uncompressed_bytes: u64,
    /// Number of entries. Default 100 000.
    pub max_entries: usize,
}

impl Default for ArchiveLimits {
    fn default() -> Self {
        Self {
            max_uncompressed_bytes: 2 << 30,
            max_entries: 100_000,
        }
    }
}

/// The standard name of the model description entry.
pub const MODEL_DESCRIPTION: &str = "modelDescription.xml";

/// A checked FMU archive: its model description and its entry list.
#[derive(Debug, Clone)]
pub struct FmuArchive {
    /// The `.fmu` file.
    pub path: PathBuf,
    /// The parsed model description.
    pub description: ModelDescription,
    /// Entry names (all checked to stay inside the extraction folder).
    pub entries: Vec<String>,
    /// Total uncompressed size, bytes (as declared by the zip directory).
    pub uncompressed_bytes: u64,
    limits: ArchiveLimits,
}

fn open_zip(path: &Path) -> Result<zip::ZipArchive<std::fs::File>, ArchiveError> {
    let file = std::fs::File::open(path).map_err(|source| ArchiveError::Io {
        path: path.to_owned(),
        source,
    })?;
    zip::ZipArchive::new(file).map_err(|source| ArchiveError::NotAZip {
        path: path.to_owned(),
        source,
    })
}

impl FmuArchive {
    /// Opens and checks `path` with the default limits.
    pub fn open(path: &Path) -> Result<Self, ArchiveError> {
        Self::open_with(path, ArchiveLimits::default())
    }

    /// Opens and checks `path`: every entry name must stay inside the extraction folder, no
    /// entry may be a link, the total size and count must be within `limits`, and
    /// `modelDescription.xml` must be present and parse.
    pub fn open_with(path: &Path, limits: ArchiveLimits) -> Result<Self, ArchiveError> {
        let mut zip = open_zip(path)?;
        if zip.len() > limits.max_entries {
            return Err(ArchiveError::TooManyEntries {
                path: path.to_owned(),
                entries: zip.len(),
                limit: limits.max_entries,
            });
        }
        let mut entries = Vec::with_capacity(zip.len());
        let mut total: u64 = 0;
        for i in 0..zip.len() {
            let entry = zip
                .by_index_raw(i)
                .map_err(|e| ArchiveError::CorruptEntry {
                    path: path.to_owned(),
                    entry: format!("#{i}"),
                    detail: e.to_string(),
                })?;
            let name = entry.name().to_owned();
            if entry.enclosed_name().is_none() || (name.contains('\\') && name.contains("..")) {
                return Err(ArchiveError::ZipSlip {
                    path: path.to_owned(),
                    entry: name,
                });
            }
            if entry.is_symlink() {
                return Err(ArchiveError::SymlinkEntry {
                    path: path.to_owned(),
                    entry: name,
                });
            }
            total = total.saturating_add(entry.size());
            if total > limits.max_uncompressed_bytes {
                return Err(ArchiveError::TooLarge {
                    path: path.to_owned(),
                    bytes: total,
                    limit: limits.max_uncompressed_bytes,
                });
            }
            entries.push(name);
        }

        let xml = {
            let entry = match zip.by_name(MODEL_DESCRIPTION) {
                Ok(e) => e,
                Err(zip::result::ZipError::FileNotFound) => {
                    return Err(ArchiveError::MissingModelDescription {
                        path: path.to_owned(),
                    });
                }
                Err(e) => {
                    return Err(ArchiveError::CorruptEntry {
                        path: path.to_owned(),
                        entry: MODEL_DESCRIPTION.into(),
                        detail: e.to_string(),
                    });
                }
            };
            let mut bytes = Vec::new();
            entry
                .take(limits.max_uncompressed_bytes + 1)
                .read_to_end(&mut bytes)
                .map_err(|e| ArchiveError::CorruptEntry {
                    path: path.to_owned(),
                    entry: MODEL_DESCRIPTION.into(),
                    detail: e.to_string(),
                })?;
            String::from_utf8(bytes).map_err(|e| DescriptionError::InvalidModelDescription {
                path: path.to_owned(),
                message: format!("modelDescription.xml is not UTF-8 ({e})"),
            })?
        };
        let description = ModelDescription::parse(&xml, path)?;
        Ok(Self {
            path: path.to_owned(),
            description,
            entries,
            uncompressed_bytes: total,
            limits,
        })
    }

    /// Platform folders under `binaries/` (e.g. `linux64`, `win64`, `x86_64-linux`), sorted.
    pub fn platforms(&self) -> Vec<String> {
        let mut p: Vec<String> = self
            .entries
            .iter()
            .filter_map(|e| {
                let rest = e.strip_prefix("binaries/")?;
                let (dir, file) = rest.split_once('/')?;
                (!file.is_empty()).then(|| dir.to_owned())
            })
            .collect();
        p.sort();
        p.dedup();
        p
    }

    /// The platform folder this process loads binaries from, for this FMU's FMI version.
    pub fn host_platform(version: FmiVersion) -> &'static str {
        match (version, std::env::consts::OS, std::env::consts::ARCH) {
            (FmiVersion::V2, "linux", "x86_64") => "linux64",
            (FmiVersion::V2, "linux", _) => "linux32",
            (FmiVersion::V2, "macos", _) => "darwin64",
            (FmiVersion::V2, "windows", "x86") => "win32",
            (FmiVersion::V2, "windows", _) => "win64",
            (FmiVersion::V3, "linux", "x86_64") => "x86_64-linux",
            (FmiVersion::V3, "linux", "aarch64") => "aarch64-linux",
            (FmiVersion::V3, "macos", "aarch64") => "aarch64-darwin",
            (FmiVersion::V3, "macos", _) => "x86_64-darwin",
            (FmiVersion::V3, _, _) => "x86_64-windows",
            (FmiVersion::V2, _, _) => "unknown",
        }
    }

    /// Chooses the interface to run: Co-Simulation when offered, else Model Exchange; refuses
    /// Scheduled-Execution-only FMUs, FMI 3.0 clocks and FMUs without a binary for this
    /// platform.
    pub fn runnable_interface(&self) -> Result<RunnableInterface, ArchiveError> {
        self.interface_of(None)
    }

    /// As [`runnable_interface`](Self::runnable_interface), but for the given interface
    /// (refused when the FMU does not offer it).
    pub fn interface_of(
        &self,
        wanted: Option<InterfaceType>,
    ) -> Result<RunnableInterface, ArchiveError> {
        let md = &self.description;
        let clocks = md.clocks();
        if !clocks.is_empty() {
            return Err(ArchiveError::Clocks {
                path: self.path.clone(),
                clocks: clocks.join(", "),
            });
        }
        let chosen = match wanted {
            Some(InterfaceType::CoSimulation) => md
                .co_simulation
                .as_ref()
                .map(|i| (InterfaceType::CoSimulation, i)),
            Some(InterfaceType::ModelExchange) => md
                .model_exchange
                .as_ref()
                .map(|i| (InterfaceType::ModelExchange, i)),
            None => md
                .co_simulation
                .as_ref()
                .map(|i| (InterfaceType::CoSimulation, i))
                .or_else(|| {
                    md.model_exchange
                        .as_ref()
                        .map(|i| (InterfaceType::ModelExchange, i))
                }),
        };
        let Some((kind, iface)) = chosen else {
            return Err(ArchiveError::NoSupportedInterface {
                path: self.path.clone(),
                offered: md.interfaces_text(),
            });
        };
        let platform = Self::host_platform(md.fmi_version);
        let expected = format!(
            "binaries/{platform}/{}{}",
            iface.model_identifier,
            std::env::consts::DLL_SUFFIX
        );
        if self.entries.contains(&expected) {
            return Ok(RunnableInterface {
                fmi_version: md.fmi_version,
                kind,
                model_identifier: iface.model_identifier.clone(),
            });
        }
        let available: Vec<String> = self
            .platforms()
            .into_iter()
            .map(|p| {
                let files: Vec<&str> = self
                    .entries
                    .iter()
                    .filter_map(|e| e.strip_prefix(&format!("binaries/{p}/")))
                    .filter(|f| !f.is_empty())
                    .collect();
                format!("{p} ({})", files.join(", "))
            })
            .collect();
        Err(ArchiveError::NoBinary {
            path: self.path.clone(),
            expected,
            available: if available.is_empty() {
                "none (no binaries/ folder)".to_owned()
            } else {
                available.join("; ")
            },
        })
    }

    /// Extracts the checked archive into a fresh temporary folder. Sizes are enforced while
    /// writing (the zip directory's declared sizes may lie).
    pub fn extract(&self) -> Result<tempfile::TempDir, ArchiveError> {
        let dir = tempfile::Builder::new()
            .prefix("multicruise-fmu-")
            .tempdir()
            .map_err(|source| ArchiveError::Extract {
                path: self.path.clone(),
                dir: std::env::temp_dir(),
                source,
            })?;
        let mut zip = open_zip(&self.path)?;
        let mut budget = self.limits.max_uncompressed_bytes;
        for i in 0..zip.len() {
            let mut entry = zip.by_index(i).map_err(|e| ArchiveError::CorruptEntry {
                path: self.path.clone(),
                entry: format!("#{i}"),
                detail: e.to_string(),
            })?;
            let name = entry.name().to_owned();
            let rel = entry.enclosed_name().ok_or_else(|| ArchiveError::ZipSlip {
                path: self.path.clone(),
                entry: name.clone(),
            })?;
            let target = dir.path().join(rel);
            let io_err = |source| ArchiveError::Extract {
                path: self.path.clone(),
                dir: dir.path().to_owned(),
                source,
            };
            if entry.is_dir() {
                std::fs::create_dir_all(&target).map_err(io_err)?;
                continue;
            }
            if let Some(parent) = target.parent() {
                std::fs::create_dir_all(parent).map_err(io_err)?;
            }
            let mut out = std::fs::File::create(&target).map_err(io_err)?;
            let written =
                std::io::copy(&mut (&mut entry).take(budget + 1), &mut out).map_err(|e| {
                    ArchiveError::CorruptEntry {
                        path: self.path.clone(),
                        entry: name.clone(),
                        detail: e.to_string(),
                    }
                })?;
            if written > budget {
                return Err(ArchiveError::TooLarge {
                    path: self.path.clone(),
                    bytes: self.limits.max_uncompressed_bytes - budget + written,
                    limit: self.limits.max_uncompressed_bytes,
                });
            }
            budget -= written;
        }
        Ok(dir)
    }
}
