//! The unsteady-lead sweep: `suite --lead-amplitudes-mps`, `run --lead-amplitude-mps`, their
//! refusals, the run ids, fingerprints, summaries, aggregates and the report's section.

mod common;
use common::{multicruise, text};
use std::process::Output;

use multicruise::stats::relative_pct;
use serde_json::Value;

const UNSTEADY: &str = "maps/disturbed/simple_unsteady.toml";

fn assert_refused(o: &Output, needles: &[&str]) {
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "succeeded: {}", text(o));
    assert_ne!(o.status.code(), Some(101), "panicked: {e}");
    for n in needles {
        assert!(e.contains(n), "expected {n:?} in: {e}");
    }
}

fn json(path: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn bad_amplitudes_and_maps_without_an_unsteady_lead_are_refused_naming_the_option() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o");
    let out = out.to_str().unwrap();
    for bad in ["-2", "nan", "inf", "11", "two"] {
        let amps = format!("0,{bad}");
        let o = multicruise(&[
            "suite",
            "--maps",
            UNSTEADY,
            "--lead-amplitudes-mps",
            &amps,
            "--out",
            out,
        ]);
        assert_refused(
            &o,
            &["--lead-amplitudes-mps", "allowed: a speed in m/s from 0"],
        );
        assert_eq!(o.status.code(), Some(2), "a usage error: {}", text(&o));
        let opt = format!("--lead-amplitude-mps={bad}");
        let o = multicruise(&["run", "--map", UNSTEADY, &opt, "--out", out]);
        assert_refused(
            &o,
            &["--lead-amplitude-mps", "allowed: a speed in m/s from 0"],
        );
    }
    // A map without an oscillating scripted lead: the suite refuses before running anything.
    for cmd in ["suite", "plan"] {
        let o = multicruise(&[
            cmd,
            "--maps",
            UNSTEADY,
            "maps/disturbed/simple_braking.toml",
            "--lead-amplitudes-mps",
            "0,2",
            "--out",
            out,
        ]);
        assert_refused(
            &o,
            &[
                "--lead-amplitudes-mps: map maps/disturbed/simple_braking.toml",
                "no scripted vehicle with an `oscillation`",
                "allowed: only maps with an unsteady scripted lead",
            ],
        );
    }
    assert!(!d.path().join("o/runs").exists(), "nothing ran");
    // `run` fails with the option and the map named.
    let o = multicruise(&[
        "run",
        "--map",
        "maps/simple.toml",
        "--lead-amplitude-mps",
        "2",
        "--out",
        out,
    ]);
    assert_refused(
        &o,
        &[
            "--lead-amplitude-mps",
            "simple.toml",
            "no scripted vehicle has an oscillation",
        ],
    );
}

#[test]
fn a_sweep_runs_each_amplitude_and_aggregates_per_amplitude_with_a_report_section() {
    let d = tempfile::tempdir().unwrap();
    let suite = d.path().join("suite");
    let o = multicruise(&[
        "suite",
        "--maps",
        UNSTEADY,
        "--lead-amplitudes-mps",
        "4,0,4",
        "--protocols",
        "multicruise,lane-following",
        "--seeds",
        "1",
        "--jobs",
        "2",
        "--out",
        suite.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "suite: {}", text(&o));
    let r = json(&suite.join("results.json"));
    assert_eq!(
        r["inputs"]["lead_amplitudes_mps"],
        serde_json::json!([0.0, 4.0])
    );
    let ids: Vec<&str> = r["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["id"].as_str().unwrap())
        .collect();
    assert_eq!(
        ids,
        [
            "simple_unsteady_moderate_lane-following_a0mps_s1",
            "simple_unsteady_moderate_multicruise_a0mps_s1",
            "simple_unsteady_moderate_lane-following_a4mps_s1",
            "simple_unsteady_moderate_multicruise_a4mps_s1",
        ]
    );
    let run = |id: &str| {
        r["runs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["id"] == id)
            .unwrap()
            .clone()
    };
    // The amplitude is in the fingerprint and in the summary, and it changes the run.
    let (lf0, lf4) = (
        run("simple_unsteady_moderate_lane-following_a0mps_s1"),
        run("simple_unsteady_moderate_lane-following_a4mps_s1"),
    );
    assert_ne!(lf0["fingerprint"], lf4["fingerprint"]);
    assert_eq!(lf4["lead_amplitude_mps"], 4.0);
    let s4 =
        json(&suite.join("runs/simple_unsteady_moderate_lane-following_a4mps_s1/summary.json"));
    assert_eq!(s4["lead_amplitude_mps"], 4.0);
    assert_ne!(lf0["metrics"]["fuel_g"], lf4["metrics"]["fuel_g"]);
    let stored = json(
        &suite.join("runs/simple_unsteady_moderate_lane-following_a4mps_s1/suite_inputs.json"),
    );
    assert_eq!(stored["inputs"]["lead_amplitude_mps"], 4.0);

    // One aggregate per amplitude, each pairing only its own amplitude's runs.
    let aggs = r["aggregates"].as_array().unwrap();
    assert_eq!(aggs.len(), 2, "{aggs:?}");
    for (agg, amp) in aggs.iter().zip(["0", "4"]) {
        assert_eq!(agg["lead_amplitude_mps"].as_f64().unwrap().to_string(), amp);
        let mc = run(&format!(
            "simple_unsteady_moderate_multicruise_a{amp}mps_s1"
        ));
        let lf = run(&format!(
            "simple_unsteady_moderate_lane-following_a{amp}mps_s1"
        ));
        let fuel = |x: &Value, k: &str| x["metrics"][k].as_f64().unwrap();
        let want = relative_pct(fuel(&mc, "fuel_g"), fuel(&lf, "fuel_g")).unwrap();
        let want_ke = relative_pct(
            fuel(&mc, "fuel_g_ke_corrected"),
            fuel(&lf, "fuel_g_ke_corrected"),
        )
        .unwrap();
        let v = &agg["versus"][0];
        assert_eq!(v["baseline"], "lane-following");
        // The mean of one seed (up to the spread's summation order).
        let close = |k: &str, want: f64| (v[k]["mean"].as_f64().unwrap() - want).abs() < 1e-9;
        assert!(close("rel_fuel_pct", want), "{v} vs {want}");
        assert!(close("rel_fuel_ke_pct", want_ke), "{v} vs {want_ke}");
        assert_eq!(agg["ok_runs"], 2);
    }

    // A rerun reuses every run (same ids, same fingerprints).
    let o = multicruise(&[
        "suite",
        "--maps",
        UNSTEADY,
        "--lead-amplitudes-mps",
        "0,4",
        "--protocols",
        "multicruise,lane-following",
        "--seeds",
        "1",
        "--out",
        suite.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "rerun: {}", text(&o));
    assert_eq!(
        json(&suite.join("results.json"))["timing"]["runs_skipped"],
        4
    );

    // The report: the sweep's plot and its table with both amplitudes.
    let o = multicruise(&["report", suite.to_str().unwrap()]);
    assert!(o.status.success(), "report: {}", text(&o));
    let html = std::fs::read_to_string(suite.join("report.html")).unwrap();
    assert!(html.contains("Unsteady-lead sweep: simple_unsteady (moderate)"));
    let fig = &html[html
        .find("<figure id=\"plot-sweep-simple_unsteady-moderate\">")
        .expect("the sweep plot")..];
    assert!(fig[..fig.find("</figure>").unwrap()].contains("<svg"));
    assert!(fig.contains("lead speed amplitude [m/s]"));
    let table = &html[html
        .find("id=\"sweep-table-simple_unsteady-moderate\"")
        .expect("the sweep table")..];
    let table = &table[..table.find("</table>").unwrap()];
    let want = aggs[1]["versus"][0]["rel_fuel_pct"]["mean"]
        .as_f64()
        .unwrap();
    let shown = format!("{want:+.2}").replace('-', "−");
    assert!(table.contains(&shown), "{shown} not in {table}");
    assert_eq!(
        table.matches("<tr>").count(),
        1 + 2,
        "header + one row per amplitude"
    );
    // The sweep's map is not mixed over amplitudes in the Maps A–F table.
    if let Some(i) = html.find("id=\"maps-table\"") {
        let maps = &html[i..];
        assert!(!maps[..maps.find("</table>").unwrap()].contains("simple_unsteady"));
    }
}
