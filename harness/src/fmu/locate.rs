//! Where the bundled, packaged VD&PT FMU is.
//!
//! Order: `MULTICRUISE_FMU` if set (must exist); else `<exe dir>/../fmu/vdpt.fmu` (i.e.
//! `target/fmu/vdpt.fmu` next to `target/release/multicruise`); else the first
//! `target/fmu/vdpt.fmu` walking upward from the current folder.

use std::path::{Path, PathBuf};

/// The environment variable that overrides the bundled FMU's path.
pub const FMU_ENV: &str = "MULTICRUISE_FMU";

/// The bundled FMU was not found.
#[derive(Debug, thiserror::Error)]
pub enum LocateError {
    #[error("{FMU_ENV}={0} does not exist")]
    EnvMissing(PathBuf),
    #[error(
        "the bundled FMU is not packaged (looked for {searched}); run scripts/package-fmu \
         (or scripts/setup), or pass --fmu"
    )]
    NotPackaged { searched: String },
}

const RELATIVE: &str = "target/fmu/vdpt.fmu";

/// The bundled FMU's path.
pub fn bundled_fmu() -> Result<PathBuf, LocateError> {
    if let Some(p) = std::env::var_os(FMU_ENV) {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(LocateError::EnvMissing(p))
        };
    }
    let mut searched = Vec::new();
    if let Ok(exe) = std::env::current_exe() {
        let exe = exe.canonicalize().unwrap_or(exe);
        if let Some(dir) = exe.parent() {
            let cand = dir.join("../fmu/vdpt.fmu");
            if cand.is_file() {
                return Ok(normalize(&cand));
            }
            searched.push(normalize(&cand));
            // Test and bench executables live one level deeper (target/<profile>/deps).
            let cand = dir.join("../../fmu/vdpt.fmu");
            if dir.ends_with("deps") && cand.is_file() {
                return Ok(normalize(&cand));
            }
        }
    }
    if let Ok(cwd) = std::env::current_dir() {
        for dir in cwd.ancestors() {
            let cand = dir.join(RELATIVE);
            if cand.is_file() {
                return Ok(cand);
            }
        }
        searched.push(cwd.join(RELATIVE));
    }
    Err(LocateError::NotPackaged {
        searched: searched
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
            + " and upward",
    })
}

fn normalize(p: &Path) -> PathBuf {
    p.canonicalize().unwrap_or_else(|_| p.to_owned())
}
