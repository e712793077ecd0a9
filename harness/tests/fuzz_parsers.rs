//! Bounded, fixed-seed fuzzing of the harness-side parsers: the speed trace
//! (`SpeedTrace::parse`), the fuel table (`scenario::load_fuel_table`, the planner's
//! `FuelTable::from_csv_str` behind it) and the planner-parameter overrides
//! (`scenario::load_planner_params`). Arbitrary text and mutated bundled files never panic, and
//! every error names the file.

#[path = "../../tests/fuzz_support/mutate.rs"]
mod mutate;

use std::path::Path;

use multicruise::cycle::SpeedTrace;
use multicruise::scenario::{load_fuel_table, load_planner_params};
use multicruise_planner::PlannerParams;
use proptest::test_runner::TestCaseError;

const UDDS: &[u8] = include_bytes!("../../data/cycles/udds.csv");
const FUEL_TABLE: &[u8] = include_bytes!("../data/fuel_table_vdpt.csv");

fn check_trace(text: &str) -> Result<(), TestCaseError> {
    match SpeedTrace::parse(text, Path::new("udds.csv")) {
        Ok(_) => Ok(()),
        Err(e) => mutate::names_file(&e.to_string(), "udds.csv"),
    }
}

/// Writes `text` to `dir/file` and runs `load` on it (these loaders take a path).
fn check_file<T, E: std::fmt::Display>(
    dir: &Path,
    file: &str,
    text: &str,
    load: impl Fn(&Path) -> Result<T, E>,
) -> Result<(), TestCaseError> {
    let path = dir.join(file);
    std::fs::write(&path, text).unwrap();
    match load(&path) {
        Ok(_) => Ok(()),
        Err(e) => mutate::names_file(&e.to_string(), file),
    }
}

#[test]
fn fuzz_speed_trace_parser() {
    mutate::run(1000, mutate::arbitrary_text(), |t| check_trace(&t));
    mutate::run(500, mutate::mutated(UDDS), |t| check_trace(&t));
}

#[test]
fn fuzz_fuel_table_parser() {
    let dir = tempfile::tempdir().unwrap();
    let load = |p: &Path| load_fuel_table(Some(p));
    mutate::run(500, mutate::arbitrary_text(), |t| {
        check_file(dir.path(), "fuel.csv", &t, load)
    });
    mutate::run(500, mutate::mutated(FUEL_TABLE), |t| {
        check_file(dir.path(), "fuel.csv", &t, load)
    });
}

#[test]
fn fuzz_planner_params_override_parser() {
    let dir = tempfile::tempdir().unwrap();
    let defaults: &'static [u8] = toml::to_string(&PlannerParams::default())
        .unwrap()
        .into_bytes()
        .leak();
    let load = |p: &Path| load_planner_params(Some(p));
    check_file(
        dir.path(),
        "params.toml",
        std::str::from_utf8(defaults).unwrap(),
        load,
    )
    .unwrap();
    mutate::run(500, mutate::arbitrary_text(), |t| {
        check_file(dir.path(), "params.toml", &t, load)
    });
    mutate::run(500, mutate::mutated(defaults), |t| {
        check_file(dir.path(), "params.toml", &t, load)
    });
}
