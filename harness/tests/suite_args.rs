//! `multicruise suite` and `plan` argument checks made before any file is read.

use std::process::{Command, Output};

fn suite(cmd: &str, args: &[&str], out: &std::path::Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_multicruise"))
        .arg(cmd)
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn assert_refused(o: &Output, needle: &str) {
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "succeeded: {e}");
    assert_ne!(o.status.code(), Some(101), "panicked: {e}");
    assert!(e.contains(needle), "expected {needle:?} in: {e}");
}

#[test]
fn a_non_finite_or_negative_run_timeout_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    for cmd in ["suite", "plan"] {
        for v in ["nan", "inf", "-1"] {
            let o = suite(
                cmd,
                &[&format!("--run-timeout-s={v}")],
                &dir.path().join("o"),
            );
            assert_refused(&o, "must be a finite number of seconds >= 0 (0 = no limit)");
        }
    }
}

#[test]
fn a_missing_maps_entry_is_named_instead_of_the_presets_derived_from_it() {
    let dir = tempfile::tempdir().unwrap();
    for cmd in ["suite", "plan"] {
        let o = suite(cmd, &["--maps", "/nonexistent"], &dir.path().join("o"));
        assert_refused(&o, "--maps /nonexistent: no such file or folder");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!e.contains("traffic.toml"), "{e}");
    }
}
