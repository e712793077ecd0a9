//! Finding the project's Python virtual environment (with FMPy) without activation.
//!
//! Order: `MULTICRUISE_VENV` (the venv folder) if set; else the first `.venv/` with FMPy found
//! walking upward from the executable's folder, then from the current folder. A venv "has FMPy"
//! when `lib/python*/site-packages/fmpy/` exists in it.

use std::path::{Path, PathBuf};

use super::PythonError;

/// The environment variable that overrides venv discovery.
pub const VENV_ENV: &str = "MULTICRUISE_VENV";

/// The site-packages folders with FMPy inside `venv`, sorted.
pub fn fmpy_site_packages(venv: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    if let Ok(rd) = std::fs::read_dir(venv.join("lib")) {
        for e in rd.flatten() {
            let sp = e.path().join("site-packages");
            if e.file_name().to_string_lossy().starts_with("python") && sp.join("fmpy").is_dir() {
                found.push(sp);
            }
        }
    }
    found.sort();
    found
}

fn search_upward(start: &Path, searched: &mut Vec<PathBuf>) -> Option<PathBuf> {
    for dir in start.ancestors() {
        let cand = dir.join(".venv");
        searched.push(cand.clone());
        if !fmpy_site_packages(&cand).is_empty() {
            return Some(cand);
        }
    }
    None
}

/// Finds the venv, or says where it looked.
pub fn find_venv() -> Result<PathBuf, PythonError> {
    let mut searched = Vec::new();
    if let Some(v) = std::env::var_os(VENV_ENV) {
        let v = PathBuf::from(v);
        if !fmpy_site_packages(&v).is_empty() {
            return Ok(v);
        }
        return Err(PythonError::VenvNotFound {
            searched: format!(
                "{VENV_ENV}={} (no lib/python*/site-packages/fmpy in it)",
                v.display()
            ),
        });
    }
    if let Ok(exe) = std::env::current_exe() {
        let exe = exe.canonicalize().unwrap_or(exe);
        if let Some(dir) = exe.parent()
            && let Some(v) = search_upward(dir, &mut searched)
        {
            return Ok(v);
        }
    }
    if let Ok(cwd) = std::env::current_dir()
        && let Some(v) = search_upward(&cwd, &mut searched)
    {
        return Ok(v);
    }
    Err(PythonError::VenvNotFound {
        searched: format!(
            "{VENV_ENV} unset; .venv/ upward from the executable and the current folder: {}",
            searched
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })
}
