//! Bounded, fixed-seed fuzzing of the map and traffic-presets parsers: arbitrary text and
//! mutated bundled files never panic, and every error names the file.

#[path = "../../tests/fuzz_support/mutate.rs"]
mod mutate;

use multicruise_world::{Map, TrafficPresets};

const MAPS: &[(&str, &[u8])] = &[
    ("map_a.toml", include_bytes!("../../maps/map_a.toml")),
    ("map_b.toml", include_bytes!("../../maps/map_b.toml")),
    ("map_c.toml", include_bytes!("../../maps/map_c.toml")),
    ("map_d.toml", include_bytes!("../../maps/map_d.toml")),
    ("map_e.toml", include_bytes!("../../maps/map_e.toml")),
    ("map_f.toml", include_bytes!("../../maps/map_f.toml")),
    ("simple.toml", include_bytes!("../../maps/simple.toml")),
    (
        "highway_incident.toml",
        include_bytes!("../../maps/disturbed/highway_incident.toml"),
    ),
    (
        "simple_braking.toml",
        include_bytes!("../../maps/disturbed/simple_braking.toml"),
    ),
    (
        "simple_unsteady.toml",
        include_bytes!("../../maps/disturbed/simple_unsteady.toml"),
    ),
];
const PRESETS: &[u8] = include_bytes!("../../maps/traffic.toml");

fn check_map(text: &str, file: &str) -> Result<(), proptest::test_runner::TestCaseError> {
    match Map::from_toml_str(text, file) {
        Ok(_) => Ok(()),
        Err(e) => mutate::names_file(&e.to_string(), file),
    }
}

fn check_presets(text: &str, file: &str) -> Result<(), proptest::test_runner::TestCaseError> {
    match TrafficPresets::from_toml_str(text, file) {
        Ok(_) => Ok(()),
        Err(e) => mutate::names_file(&e.to_string(), file),
    }
}

#[test]
fn fuzz_map_parser_on_arbitrary_text() {
    mutate::run(1000, mutate::arbitrary_text(), |t| {
        check_map(&t, "fuzz.toml")
    });
}

#[test]
fn fuzz_map_parser_on_mutated_bundled_maps() {
    for (name, bytes) in MAPS {
        mutate::run(300, mutate::mutated(bytes), |t| check_map(&t, name));
    }
}

#[test]
fn fuzz_presets_parser_on_arbitrary_and_mutated_text() {
    mutate::run(1000, mutate::arbitrary_text(), |t| {
        check_presets(&t, "traffic.toml")
    });
    mutate::run(1000, mutate::mutated(PRESETS), |t| {
        check_presets(&t, "traffic.toml")
    });
}
