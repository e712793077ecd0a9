//! Shared by the crates' bounded fuzz tests (included with `#[path]`): a fixed-seed proptest
//! runner and a strategy that mutates a valid file (flip, replace, insert, delete bytes, and
//! insert tokens that parsers trip on), so CI runs the same cases every time.

#![allow(dead_code)]

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

/// The fixed seed: the same inputs on every run.
const SEED: [u8; 32] = *b"multicruise-fuzz-seed-issue-8-v1";

/// Tokens inserted by [`mutated`]: numbers parsers mishandle, and structure.
const TOKENS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e308",
    "1e400",
    "-0.0",
    "9223372036854775808",
    "\"",
    "[",
    "]",
    "{",
    "}",
    "=",
    ",",
    "\n",
    "[[segment]]\n",
    "[[scripted]]\n",
    "#",
    "\u{0}",
    "é",
];

/// Runs `check` on `cases` inputs of `strategy` with the fixed seed; a panic or an `Err` in
/// `check` fails the test, with the (shrunk) input.
pub fn run<S: Strategy>(
    cases: u32,
    strategy: S,
    check: impl Fn(S::Value) -> Result<(), TestCaseError>,
) {
    let config = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &SEED));
    if let Err(e) = runner.run(&strategy, check) {
        panic!("{e}");
    }
}

/// `valid` with 1 to 8 random edits.
pub fn mutated(valid: &'static [u8]) -> impl Strategy<Value = String> {
    prop::collection::vec((0u8..5, any::<prop::sample::Index>(), any::<u8>()), 1..8).prop_map(
        move |ops| {
            let mut b = valid.to_vec();
            for (op, at, byte) in ops {
                let i = at.index(b.len() + 1);
                match op {
                    0 if i < b.len() => b[i] ^= 1 << (byte % 8),
                    1 if i < b.len() => b[i] = byte,
                    2 => b.insert(i, byte),
                    3 if i < b.len() => {
                        b.remove(i);
                    }
                    _ => {
                        let t = TOKENS[usize::from(byte) % TOKENS.len()].as_bytes();
                        b.splice(i..i, t.iter().copied());
                    }
                }
            }
            String::from_utf8_lossy(&b).into_owned()
        },
    )
}

/// Arbitrary bytes, read as text the way a loader reads a file (lossily here, so the parser
/// sees every shape of text).
pub fn arbitrary_text() -> impl Strategy<Value = String> {
    prop::collection::vec(any::<u8>(), 0..512)
        .prop_map(|b| String::from_utf8_lossy(&b).into_owned())
}

/// For an error: its message must name `file`.
pub fn names_file(message: &str, file: &str) -> Result<(), TestCaseError> {
    prop_assert!(
        message.contains(file),
        "error does not name {file}: {message}"
    );
    Ok(())
}
