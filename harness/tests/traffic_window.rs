//! `--traffic-window on|off`: a windowed run says so in summary.json, reruns bit-identically,
//! and differs from the unwindowed run; the plan's fingerprints keep the two apart; a bad value
//! is a clear error.

mod common;

use std::path::Path;

use common::{multicruise, text};
use serde_json::Value;

fn run(out: &Path, window: &str) -> Value {
    let o = multicruise(&[
        "run",
        "--map",
        "maps/map_f.toml",
        "--traffic",
        "heavy",
        "--protocol",
        "lane-following-acc",
        "--record",
        "minimal",
        "--traffic-window",
        window,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let bytes = std::fs::read(out.join("summary.json")).unwrap();
    serde_json::from_slice(&bytes).unwrap()
}

/// summary.json without its wall-clock fields.
fn without_wall_time(mut s: Value) -> Value {
    let m = s.as_object_mut().unwrap();
    m.remove("wall_time_s");
    m.remove("real_time_factor");
    s
}

#[test]
fn a_windowed_run_states_its_window_and_reruns_bit_identically() {
    let d = tempfile::tempdir().unwrap();
    let (a, b, off) = (d.path().join("a"), d.path().join("b"), d.path().join("off"));
    let sa = run(&a, "on");
    let sb = run(&b, "on");
    let w = &sa["traffic_window"];
    assert_eq!(w["ahead_m"], 2000.0, "{sa}");
    assert_eq!(w["behind_m"], 500.0, "{sa}");
    assert_eq!(sa["status"], "ok", "{sa}");
    assert_eq!(without_wall_time(sa.clone()), without_wall_time(sb));
    assert_eq!(
        std::fs::read(a.join("run.mcap")).unwrap(),
        std::fs::read(b.join("run.mcap")).unwrap(),
        "run.mcap differs between two windowed runs"
    );
    let so = run(&off, "off");
    assert!(so.get("traffic_window").is_none(), "{so}");
    assert_ne!(sa["fuel_g"], so["fuel_g"], "the window changes the traffic");
}

#[test]
fn plan_fingerprints_keep_windowed_and_unwindowed_runs_apart() {
    let d = tempfile::tempdir().unwrap();
    let plan = |name: &str, window: &str| -> Value {
        let out = d.path().join(name);
        let o = multicruise(&[
            "plan",
            "--maps",
            "maps/map_f.toml",
            "--seeds",
            "1",
            "--traffic",
            "heavy",
            "--protocols",
            "multicruise",
            "--traffic-window",
            window,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        serde_json::from_slice(&std::fs::read(out.join("plan.json")).unwrap()).unwrap()
    };
    let (on, off) = (plan("on", "on"), plan("off", "off"));
    let fp = |p: &Value| p["runs"][0]["fingerprint"].as_str().unwrap().to_owned();
    assert_ne!(fp(&on), fp(&off));
    assert_eq!(on["inputs"]["traffic_window"]["ahead_m"], 2000.0, "{on}");
    assert!(off["inputs"].get("traffic_window").is_none(), "{off}");
    assert!(
        off["runs"][0]["inputs"].get("traffic_window").is_none(),
        "{off}"
    );
}

#[test]
fn a_bad_traffic_window_value_is_a_clear_error() {
    let d = tempfile::tempdir().unwrap();
    let o = multicruise(&[
        "run",
        "--map",
        "maps/map_f.toml",
        "--traffic-window",
        "maybe",
        "--out",
        d.path().join("x").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let t = text(&o);
    assert!(
        t.contains("--traffic-window") && t.contains("on") && t.contains("off"),
        "{t}"
    );
}
