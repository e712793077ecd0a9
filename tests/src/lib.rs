//! Support for the multicruise end-to-end tests: where the fixture FMUs and the bundled FMU are,
//! and how to make deliberately broken FMUs.
//!
//! Fixture FMUs (built from `tests/fixtures/fmu` by `build.rs`; FMI 2.0 Co-Simulation unless
//! the name says otherwise: `_cs3` FMI 3.0 Co-Simulation, `_me2` / `_me3` FMI 2.0 / 3.0 Model
//! Exchange, whose model descriptions `fixtures/fmu/gen_xml.py` writes):
//! - `dahlquist`: der(x) = −k·x by explicit Euler at a fixed internal step `h_int` (default
//!   1 ms), so x_n = x0·(1 − k·h_int)ⁿ exactly; feedthrough y = u; Integer `steps`; fault
//!   injection by the parameters `fail_time` (doStep → fmi2Error with a log line) and `nan_time`
//!   (y becomes NaN).
//! - `pointmass`: a point-mass vehicle that achieves its acceleration demand (bundled-FMU
//!   variable names, `fuel_rate_kgps` in kg/s for scale tests), with `fail_time`/`nan_time`.
//! - `pedalmass`: the same with accelerator/brake pedal inputs and a non-linear response.
//! - `dahlquist_cs3`, `pointmass_cs3`: the same models as FMI 3.0 Co-Simulation FMUs.
//! - `dahlquist_me2`/`_me3`: der(x) = −k·x for the importer to integrate, with a time event
//!   (`t_reset`: x := x0) and step events (`halvings`).
//! - `pointmass_me2`/`_me3`: the point mass (states v, distance, fuel mass), gears by step events.
//! - `ball_me2`/`_me3`: a bouncing ball (state event on h = 0, restitution `e`).
//! - `fault`: the point-mass vehicle with injected faults (`tests/fixtures/fmu/fault/`): the
//!   Integer parameter `fault_kind` (1 segfault, 2 abort, 3 exit(0), 4 busy hang, 5 sleep hang,
//!   6 fmi2Error, 7 fmi2Fatal, 8 NaN, 9 +inf, 10 −inf speed, 11 negative fuel rate, 12 stuck
//!   outputs) fires in the first doStep starting at or after `fault_time_s`; its mapping is
//!   `tests/fixtures/fmu/fault/fault.map.toml`.

use std::io::Write;
use std::path::{Path, PathBuf};

/// The path of fixture FMU `name` (see the crate documentation for the list).
pub fn fixture(name: &str) -> PathBuf {
    let p = Path::new(env!("OUT_DIR")).join(format!("{name}.fmu"));
    assert!(p.is_file(), "fixture {name} was not built: {}", p.display());
    p
}

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ is inside the workspace")
        .to_owned()
}

/// The bundled FMU (`$MULTICRUISE_FMU`, else `target/fmu/vdpt.fmu`), or a panic telling how to
/// make it.
pub fn bundled_fmu() -> PathBuf {
    let p = std::env::var_os("MULTICRUISE_FMU")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target/fmu/vdpt.fmu"));
    assert!(
        p.is_file(),
        "the bundled FMU {} is missing: run scripts/package-fmu",
        p.display()
    );
    p
}

/// A drive cycle from `data/cycles/` (e.g. `udds.csv`).
pub fn cycle(name: &str) -> PathBuf {
    workspace_root().join("data/cycles").join(name)
}

/// Writes a zip with `entries` (name, content) to `dir/file_name`; returns its path.
pub fn write_zip(dir: &Path, file_name: &str, entries: &[(&str, &[u8])]) -> PathBuf {
    let path = dir.join(file_name);
    let file = std::fs::File::create(&path).expect("create zip");
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default();
    for (name, content) in entries {
        zip.start_file(*name, opts).expect("zip entry");
        zip.write_all(content).expect("zip write");
    }
    zip.finish().expect("zip finish");
    path
}

/// The entries of the fixture FMU `name`, to rebuild variants of it.
pub fn fixture_entries(name: &str) -> Vec<(String, Vec<u8>)> {
    archive_entries(&fixture(name))
}

/// The entries (name, content) of the FMU archive at `path`, folders included as empty
/// entries named `…/`.
pub fn archive_entries(path: &Path) -> Vec<(String, Vec<u8>)> {
    let file = std::fs::File::open(path).expect("open FMU archive");
    let mut zip = zip::ZipArchive::new(file).expect("the FMU is a zip");
    (0..zip.len())
        .map(|i| {
            let mut e = zip.by_index(i).expect("entry");
            let mut buf = Vec::new();
            std::io::Read::read_to_end(&mut e, &mut buf).expect("read entry");
            (e.name().to_owned(), buf)
        })
        .collect()
}
