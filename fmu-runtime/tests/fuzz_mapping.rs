//! Bounded, fixed-seed fuzzing of the signal-mapping parser (`Mapping::parse`): arbitrary text
//! and mutated copies of the bundled mapping never panic, and every error names the file.

#[path = "../../tests/fuzz_support/mutate.rs"]
mod mutate;

use fmu_runtime::Mapping;

const VDPT_MAP: &[u8] = include_bytes!("../../harness/data/vdpt.map.toml");

fn check(text: &str) -> Result<(), proptest::test_runner::TestCaseError> {
    match Mapping::parse(text, "vdpt.map.toml") {
        Ok(_) => Ok(()),
        Err(e) => mutate::names_file(&e.to_string(), "vdpt.map.toml"),
    }
}

#[test]
fn fuzz_mapping_parser_on_arbitrary_text() {
    mutate::run(1000, mutate::arbitrary_text(), |t| check(&t));
}

#[test]
fn fuzz_mapping_parser_on_the_mutated_bundled_mapping() {
    Mapping::parse(std::str::from_utf8(VDPT_MAP).unwrap(), "vdpt.map.toml").unwrap();
    mutate::run(2000, mutate::mutated(VDPT_MAP), |t| check(&t));
}
