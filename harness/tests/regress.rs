//! `multicruise regress`: an unchanged build passes against its own earlier results; a
//! deliberately worse planner parameter fails with a table naming the run and what changed;
//! the JUnit file parses (Python's xml.etree) and counts the failures; the rules on a
//! hand-made set.

mod common;
use common::{multicruise, text};
use std::path::{Path, PathBuf};
use std::process::Command;

use multicruise::regress::{RegressParams, Verdict, compare, junit_xml};
use multicruise::suite::results::{Results, RunRecord};
use multicruise_tests::workspace_root;

/// The simple scenario, both protocols, seed 1, into `out`.
fn simple_suite(out: &Path, extra: &[&str]) {
    let mut args = vec![
        "suite",
        "--protocols",
        "multicruise,lane-following",
        "--maps",
        "maps/simple.toml",
        "--seeds",
        "1",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = multicruise(&args);
    assert!(o.status.success(), "{}", text(&o));
}

/// (tests, failures, skipped, failing testcase names) of a JUnit file, read by Python.
fn junit_counts(path: &Path) -> (u64, u64, u64, Vec<String>) {
    let python = workspace_root().join(".venv/bin/python");
    assert!(
        python.is_file(),
        "no project venv at {}: run scripts/setup",
        python.display()
    );
    let script = r#"
import sys, json, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
assert root.tag == "testsuite", root.tag
cases = root.findall("testcase")
assert int(root.get("tests")) == len(cases)
failing = [c.get("name") for c in cases if c.find("failure") is not None]
assert int(root.get("failures")) == len(failing)
print(json.dumps([len(cases), len(failing), len([c for c in cases if c.find("skipped") is not None]), failing]))
"#;
    let o = Command::new(python)
        .arg("-c")
        .arg(script)
        .arg(path)
        .output()
        .expect("run python");
    assert!(
        o.status.success(),
        "JUnit file does not parse: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    (
        v[0].as_u64().unwrap(),
        v[1].as_u64().unwrap(),
        v[2].as_u64().unwrap(),
        v[3].as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap().to_owned())
            .collect(),
    )
}

#[test]
fn a_planner_that_stops_overtaking_regresses_and_an_unchanged_build_passes() {
    let d = tempfile::tempdir().unwrap();
    let (base, same, worse) = (
        d.path().join("base"),
        d.path().join("same"),
        d.path().join("worse"),
    );
    simple_suite(&base, &[]);
    simple_suite(&same, &[]);
    let params = d.path().join("no_lane_changes.toml");
    std::fs::write(&params, "[lane_selection]\ncost_threshold_g = 1e9\n").unwrap();
    simple_suite(&worse, &["--planner-params", params.to_str().unwrap()]);
    let baseline = base.join("results.json");

    let junit = d.path().join("same.xml");
    let o = multicruise(&[
        "regress",
        "--baseline",
        baseline.to_str().unwrap(),
        same.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("PASS"),
        "{}",
        text(&o)
    );
    assert_eq!(junit_counts(&junit), (3, 0, 0, vec![]));

    let junit = d.path().join("worse.xml");
    let o = multicruise(&[
        "regress",
        "--baseline",
        baseline.to_str().unwrap(),
        worse.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let line = out
        .lines()
        .find(|l| l.starts_with("REGRESSED simple_moderate_multicruise_s1"))
        .unwrap_or_else(|| panic!("no regression line for the MultiCruise run: {out}"));
    // Without overtaking the ego follows the 70 km/h lead: it arrives much later. Whether its
    // KE-corrected fuel (the default metric) rises is not the point: with the lead-aware
    // terminal cost (issue 9 a) following slows without braking, and the kinetic energy priced
    // from the fuel table (≈ 0.06 g/kJ) is worth about what overtaking costs. The travel-time
    // rule is what must catch this regression.
    assert!(line.contains("travel time"), "{line}");
    assert!(
        out.contains("planner params: default →") && out.contains("FAILS the gate"),
        "the changed input is named and fails the gate: {out}"
    );
    // The baseline protocol does not change lanes anyway: unaffected.
    assert!(
        !out.contains("REGRESSED simple_moderate_lane-following_s1"),
        "{out}"
    );
    assert!(out.contains("FAIL"), "{out}");
    assert_eq!(
        junit_counts(&junit),
        (
            3,
            2,
            0,
            vec![
                "inputs".to_owned(),
                "simple_moderate_multicruise_s1".to_owned()
            ]
        )
    );

    // Raw fuel alone would call the change an improvement: the time rule still catches it
    // (with the changed parameters accepted, so that only the runs decide).
    let o = multicruise(&[
        "regress",
        "--baseline",
        baseline.to_str().unwrap(),
        worse.to_str().unwrap(),
        "--fuel-metric",
        "raw",
        "--allow-input-change",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    // Raw fuel fell by 45 %: not an increase, and more than the plausible drop, so flagged
    // as such (driving behind the lead for 37 % longer burns far less).
    let line = out
        .lines()
        .find(|l| l.starts_with("REGRESSED simple_moderate_multicruise_s1"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(line.contains("implausible drop"), "raw fuel fell: {line}");
    assert!(!line.contains("tolerance 1 %"), "no fuel increase: {line}");
    assert!(out.contains("travel time"), "{out}");

    // Could not compare: exit 2, not 1.
    let o = multicruise(&[
        "regress",
        "--baseline",
        d.path().join("nothing.json").to_str().unwrap(),
        same.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("nothing.json"), "{}", text(&o));

    // An empty or incomplete results file cannot be compared either: exit 2, naming it.
    for (name, edit) in [
        (
            "empty",
            (|r: &mut Results| r.runs.clear()) as fn(&mut Results),
        ),
        ("incomplete", |r: &mut Results| r.complete = false),
    ] {
        let mut r = load(&same);
        edit(&mut r);
        let dir = d.path().join(name);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("results.json"), serde_json::to_string(&r).unwrap()).unwrap();
        for (b, n) in [
            (dir.join("results.json"), same.clone()),
            (baseline.clone(), dir.clone()),
        ] {
            let o = multicruise(&[
                "regress",
                "--baseline",
                b.to_str().unwrap(),
                n.to_str().unwrap(),
            ]);
            assert_eq!(o.status.code(), Some(2), "{name}: {}", text(&o));
            assert!(text(&o).contains("cannot compare"), "{name}: {}", text(&o));
        }
    }
}

fn load(dir: &Path) -> Results {
    Results::read(&dir.join("results.json")).unwrap()
}

fn with<F: FnOnce(&mut RunRecord)>(mut r: Results, id: &str, f: F) -> Results {
    f(r.runs.iter_mut().find(|x| x.id == id).unwrap());
    r
}

#[test]
fn the_rules_flag_fuel_safety_failure_and_missing_runs_and_nothing_else() {
    let d = tempfile::tempdir().unwrap();
    let base_dir: PathBuf = d.path().join("base");
    simple_suite(&base_dir, &[]);
    let base = load(&base_dir);
    let p = RegressParams::default();
    let mc = "simple_moderate_multicruise_s1";
    let lf = "simple_moderate_lane-following_s1";
    let verdict = |new: &Results, id: &str| {
        let c = compare(&base, new, &p);
        let r = c.runs.iter().find(|r| r.id == id).unwrap().clone();
        (r.verdict, r.reasons.join("; "))
    };
    assert_eq!(verdict(&base, mc).0, Verdict::Pass);
    // Fuel within / beyond the 1 % tolerance.
    let up = |k: f64| {
        with(base.clone(), mc, |r| {
            r.metrics.as_mut().unwrap().fuel_g_ke_corrected *= k
        })
    };
    assert_eq!(verdict(&up(1.009), mc).0, Verdict::Pass);
    let (v, why) = verdict(&up(1.02), mc);
    assert_eq!(v, Verdict::Regressed);
    assert!(why.contains("+2.00 %"), "{why}");
    // Less fuel is no regression — within what a planner change can plausibly save.
    assert_eq!(verdict(&up(0.9), mc).0, Verdict::Pass);
    // An implausible drop (a broken fuel output, a unit error) is flagged, down to zero fuel.
    for k in [0.5, 0.0] {
        let (v, why) = verdict(&up(k), mc);
        assert_eq!(v, Verdict::Regressed, "×{k}");
        assert!(why.contains("implausible drop"), "{why}");
    }
    // A collision.
    let (v, why) = verdict(
        &with(base.clone(), lf, |r| {
            r.metrics.as_mut().unwrap().collisions += 1
        }),
        lf,
    );
    assert_eq!(v, Verdict::Regressed);
    assert!(why.contains("collisions 0 → 1"), "{why}");
    // Min gap: 38 m → 20 m is no safety regression; below the 2 m floor is.
    let gap = |g: f64| {
        with(base.clone(), lf, |r| {
            r.metrics.as_mut().unwrap().min_gap_m = Some(g)
        })
    };
    assert_eq!(verdict(&gap(20.0), lf).0, Verdict::Pass);
    let (v, why) = verdict(&gap(1.5), lf);
    assert_eq!(v, Verdict::Regressed);
    assert!(why.contains("min gap 1.50 m below the floor"), "{why}");
    // Min TTC within the relevance limit, dropping by more than the margin.
    let b2 = with(base.clone(), lf, |r| {
        r.metrics.as_mut().unwrap().min_ttc_s = Some(3.5)
    });
    let n2 = with(b2.clone(), lf, |r| {
        r.metrics.as_mut().unwrap().min_ttc_s = Some(2.5)
    });
    let c = compare(&b2, &n2, &p);
    let r = c.runs.iter().find(|r| r.id == lf).unwrap();
    assert_eq!(r.verdict, Verdict::Regressed, "{:?}", r.reasons);
    // Fallback ticks.
    assert_eq!(
        verdict(
            &with(base.clone(), mc, |r| r
                .metrics
                .as_mut()
                .unwrap()
                .fallback_ticks += 1),
            mc
        )
        .0,
        Verdict::Regressed
    );
    // Ok → failed, and a missing run.
    let failed = with(base.clone(), mc, |r| {
        r.status = "failed".into();
        r.error = Some("FMU crashed".into());
    });
    let (v, why) = verdict(&failed, mc);
    assert_eq!(v, Verdict::Regressed);
    assert!(why.contains("FMU crashed"), "{why}");
    let mut missing = base.clone();
    missing.runs.retain(|r| r.id != mc);
    let c = compare(&base, &missing, &p);
    assert_eq!(c.regressed(), 1);
    // A new run is reported but passes; failed → ok is fixed.
    let c = compare(&missing, &base, &p);
    assert_eq!(c.regressed(), 0);
    assert_eq!(
        c.runs.iter().find(|r| r.id == mc).unwrap().verdict,
        Verdict::New
    );
    assert_eq!(
        compare(&failed, &base, &p)
            .runs
            .iter()
            .find(|r| r.id == mc)
            .unwrap()
            .verdict,
        Verdict::Fixed
    );
    // Failed in both, or new and failed: the gate does not pass runs that did not finish.
    let c = compare(&failed, &failed, &p);
    let r = c.runs.iter().find(|r| r.id == mc).unwrap();
    assert_eq!(r.verdict, Verdict::StillFailed);
    assert!(
        r.reasons.join(" ").contains("FMU crashed"),
        "{:?}",
        r.reasons
    );
    assert!(!c.passes());
    let c = compare(&missing, &failed, &p);
    assert_eq!(
        c.runs.iter().find(|r| r.id == mc).unwrap().verdict,
        Verdict::StillFailed
    );
    assert!(!c.passes());
    // A swapped FMU fails the gate unless allowed; the same FMU at another path does not.
    let mut swapped = base.clone();
    swapped.inputs.fmu.file.digest = "0123456789abcdef".into();
    let c = compare(&base, &swapped, &p);
    assert_eq!(c.regressed(), 0);
    assert!(!c.passes(), "{:?}", c.input_changes);
    let allow = RegressParams {
        allow_input_change: true,
        ..p.clone()
    };
    assert!(compare(&base, &swapped, &allow).passes());
    let mut moved = base.clone();
    moved.inputs.fmu.file.path = PathBuf::from("/elsewhere/vdpt.fmu");
    let c = compare(&base, &moved, &p);
    assert!(c.passes(), "{:?}", c.input_changes);
    assert_eq!(c.input_changes.len(), 1);
    // XML special characters in a failure message stay well-formed.
    let odd = with(base.clone(), mc, |r| {
        r.status = "failed".into();
        r.error = Some("<bad> & \"quoted\" \u{1}".into());
    });
    let xml = junit_xml(&compare(&base, &odd, &p));
    let file = d.path().join("odd.xml");
    std::fs::write(&file, xml).unwrap();
    assert_eq!(junit_counts(&file).1, 1);
}

/// A run through the short amber of tests/fixtures/maps/short_amber.toml: the suite records
/// the red light in results.json, results.csv and the aggregates, and the gate's red-light rule
/// names it against a baseline with fewer.
#[test]
fn a_red_light_run_is_counted_in_the_results_and_fails_the_gate_against_fewer() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("amber");
    let o = multicruise(&[
        "suite",
        "--protocols",
        "multicruise",
        "--maps",
        "tests/fixtures/maps/short_amber.toml",
        "--seeds",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        !o.status.success(),
        "a failed run fails the suite: {}",
        text(&o)
    );
    let new = load(&out);
    let id = "short_amber_moderate_multicruise_s1";
    let run = new.runs.iter().find(|r| r.id == id).unwrap();
    assert_eq!(run.status, "failed");
    assert!(
        run.error
            .as_deref()
            .unwrap()
            .contains("ran the red light short amber"),
        "{:?}",
        run.error
    );
    let m = run
        .metrics
        .as_ref()
        .expect("a failed run keeps its figures");
    assert_eq!(m.red_lights_run, 1);
    assert!(m.travel_time_s.is_some(), "the run goes on to the end");
    assert_eq!(new.aggregates[0].red_lights_run_sum, 1);
    assert_eq!(new.aggregates[0].multicruise.red_lights_run_sum, 1);
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut rows = csv::Reader::from_reader(csv.as_bytes());
    let col = rows
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == "red_lights_run")
        .expect("results.csv has red_lights_run");
    let row = rows.records().next().unwrap().unwrap();
    assert_eq!(&row[col], "1");
    let agg = std::fs::read_to_string(out.join("aggregates.csv")).unwrap();
    assert!(agg.lines().next().unwrap().contains("red_lights_run_sum"));

    let p = RegressParams::default();
    let reasons = |old: &Results| {
        let c = compare(old, &new, &p);
        let r = c.runs.iter().find(|r| r.id == id).unwrap().clone();
        (r.verdict, r.reasons.join("; "))
    };
    // Against itself: still failed, but no more red lights than before.
    let (v, why) = reasons(&new);
    assert_eq!(v, Verdict::StillFailed);
    assert!(!why.contains("red lights run"), "{why}");
    // Against a failed baseline without the red light, and an ok one.
    let fewer = with(new.clone(), id, |r| {
        r.metrics.as_mut().unwrap().red_lights_run = 0
    });
    let (v, why) = reasons(&fewer);
    assert_eq!(v, Verdict::StillFailed);
    assert!(why.contains("red lights run 0 → 1"), "{why}");
    let ok = with(fewer, id, |r| {
        r.status = "ok".into();
        r.error = None;
    });
    let (v, why) = reasons(&ok);
    assert_eq!(v, Verdict::Regressed);
    assert!(
        why.contains("was ok, now failed: ran the red light")
            && why.contains("red lights run 0 → 1"),
        "{why}"
    );
    // The printed table has the column.
    let c = compare(&ok, &new, &p);
    let table = multicruise::regress::render_table(&c);
    assert!(table.contains(" red "), "{table}");
}
