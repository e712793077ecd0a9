//! `multicruise report`: a small suite-like folder made with `multicruise run` (the simple
//! scenario and the short_mixed fixture, both protocols), rendered to report.html and read back
//! through headless Chromium's DOM.

mod common;
use common::multicruise;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use serde_json::Value;

/// Runs one scenario into `suite/runs/<map>_<traffic>_<protocol>_s<seed>/` as the suite lays
/// them out; returns its summary.
fn run_into(suite: &Path, map_file: &str, map: &str, traffic: &str, protocol: &str) -> Value {
    let out = suite
        .join("runs")
        .join(format!("{map}_{traffic}_{protocol}_s1"));
    let o = multicruise(&[
        "run",
        "--map",
        map_file,
        "--traffic",
        traffic,
        "--traffic-presets",
        "maps/traffic.toml",
        "--protocol",
        protocol,
        "--seed",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        o.status.success(),
        "run {map} {protocol}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("summary is JSON")
}

/// The simple scenario's two runs, made once and shared by the tests that only read them.
fn simple_runs() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = tempfile::tempdir().unwrap();
        run_into(
            d.path(),
            "maps/simple.toml",
            "simple",
            "moderate",
            "multicruise",
        );
        run_into(
            d.path(),
            "maps/simple.toml",
            "simple",
            "moderate",
            "lane-following",
        );
        d
    })
    .path()
}

fn report(dir: &Path) -> Output {
    multicruise(&["report", dir.to_str().unwrap()])
}

const CHROMIUM: &str = "/usr/bin/chromium";

/// The DOM of `html` as rendered by headless Chromium.
fn rendered_dom(html: &Path) -> String {
    assert!(
        Path::new(CHROMIUM).is_file(),
        "{CHROMIUM} is missing: the report test renders report.html in headless Chromium; run scripts/setup"
    );
    let profile = tempfile::tempdir().unwrap();
    let url = format!("file://{}", html.canonicalize().unwrap().display());
    let mut child = Command::new(CHROMIUM)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg("--dump-dom")
        .arg(&url)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start chromium");
    // Drain stdout while waiting (the DOM is larger than a pipe's buffer).
    let mut stdout = child.stdout.take().expect("piped stdout");
    let reader = std::thread::spawn(move || {
        let mut buf = Vec::new();
        std::io::Read::read_to_end(&mut stdout, &mut buf).map(|_| buf)
    });
    // A guard against a hung browser, not a performance assertion.
    let deadline = Instant::now() + Duration::from_secs(120);
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for chromium") {
            break status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("chromium did not finish rendering {url} within 120 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(status.success(), "chromium failed on {url}: {status}");
    let dom = reader
        .join()
        .expect("reader thread")
        .expect("read chromium's output");
    String::from_utf8(dom).expect("DOM is UTF-8")
}

/// The element with `id` (from its start tag to the matching close of `tag`, not nested).
fn element<'a>(dom: &'a str, tag: &str, id: &str) -> &'a str {
    let start = dom
        .find(&format!("<{tag} id=\"{id}\""))
        .unwrap_or_else(|| panic!("no <{tag} id=\"{id}\"> in the rendered report"));
    let end = dom[start..]
        .find(&format!("</{tag}>"))
        .expect("element closed")
        + start;
    &dom[start..end]
}

/// As the report writes relative figures: explicit sign, U+2212 minus, none on a rounded zero.
fn signed(x: f64, prec: usize) -> String {
    let s = format!("{x:+.prec$}");
    if s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_owned()
    } else {
        s.replace('-', "−")
    }
}

fn f(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

#[test]
fn report_of_a_small_suite_renders_the_plots_tables_and_fmu_identity() {
    let d = tempfile::tempdir().unwrap();
    let suite = d.path();
    // The simple scenario's runs (shared), copied whole (summary.json and run.mcap).
    for e in std::fs::read_dir(simple_runs().join("runs")).unwrap() {
        let e = e.unwrap();
        let dst = suite.join("runs").join(e.file_name());
        std::fs::create_dir_all(&dst).unwrap();
        for f in ["summary.json", "run.mcap"] {
            std::fs::copy(e.path().join(f), dst.join(f)).unwrap();
        }
    }
    let summary = |id: &str| -> Value {
        let text =
            std::fs::read_to_string(suite.join("runs").join(id).join("summary.json")).unwrap();
        serde_json::from_str(&text).unwrap()
    };
    let simple_mc = summary("simple_moderate_multicruise_s1");
    let simple_lf = summary("simple_moderate_lane-following_s1");
    let short = "tests/fixtures/maps/short_mixed.toml";
    let mixed_mc = run_into(suite, short, "short_mixed", "heavy", "multicruise");
    let mixed_lf = run_into(suite, short, "short_mixed", "heavy", "lane-following");

    let o = report(suite);
    assert!(
        o.status.success(),
        "report: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let html_path = suite.join("report.html");
    let html = std::fs::read_to_string(&html_path).expect("report.html written");
    // Self-contained: nothing fetched from elsewhere.
    for external in [
        "<link",
        "<script",
        "src=\"http",
        "href=\"http",
        "@import",
        "url(",
    ] {
        assert!(
            !html.contains(external),
            "report.html refers to an external resource ({external})"
        );
    }

    let dom = rendered_dom(&html_path);
    // The paper's four figures of the simple scenario, each an SVG with drawn curves.
    for id in ["plot-distance", "plot-yaw", "plot-fuel", "plot-fuel-rate"] {
        let fig = element(&dom, "figure", id);
        assert!(fig.contains("<svg"), "{id}: no SVG");
        let curves = fig.matches("<polyline").count() + fig.matches("<path").count();
        assert!(
            curves >= 2,
            "{id}: expected a curve per protocol, found {curves} polylines/paths"
        );
        assert!(
            fig.contains("MultiCruise") && fig.contains("lane following"),
            "{id}: legend missing"
        );
        assert!(fig.contains("time [s]"), "{id}: x axis label missing");
    }
    // Headline numbers of the simple scenario: relative fuel computed here from the summaries.
    let rel = |mc: &Value, lf: &Value, key: &str| (f(mc, key) - f(lf, key)) / f(lf, key) * 100.0;
    let headline = element(&dom, "table", "simple-relative");
    for key in ["fuel_g", "fuel_g_ke_corrected"] {
        let want = signed(rel(&simple_mc, &simple_lf, key), 1);
        assert!(
            headline.contains(&want),
            "simple scenario {key}: expected {want} in {headline}"
        );
    }
    assert!(
        headline.contains("32 % saving"),
        "the paper's 32 % saving is not beside the figures"
    );

    // The maps table: short_mixed heavy with one paired seed and its relative fuel.
    let maps = element(&dom, "table", "maps-table");
    let row_start = maps
        .find("short_mixed")
        .expect("short_mixed row in the maps table");
    let row = &maps[row_start..maps[row_start..].find("</tr>").unwrap() + row_start];
    assert!(row.contains("heavy"), "{row}");
    let want = signed(rel(&mixed_mc, &mixed_lf, "fuel_g"), 2);
    assert!(
        row.contains(&want),
        "short_mixed raw relative fuel {want} missing from {row}"
    );
    assert!(
        dom.contains("id=\"plot-maps\""),
        "bar chart of relative fuel missing"
    );
    let table_one = element(&dom, "table", "table-one");
    assert!(
        table_one.contains("3.20"),
        "short_mixed's 3.2 km route missing from {table_one}"
    );

    // Safety: a row per map × traffic × protocol.
    let safety = element(&dom, "table", "safety-table");
    assert_eq!(safety.matches("<tr>").count(), 1 + 4, "{safety}");
    // The FMU identity from the summaries.
    let fmu = element(&dom, "table", "fmu");
    let id = &simple_mc["fmu"];
    for key in ["guid", "model_name", "backend"] {
        let v = id[key].as_str().unwrap();
        assert!(fmu.contains(v), "FMU {key} {v} missing from {fmu}");
    }
    // The recording level and the traffic window, as the summaries state them.
    let row_of = |label: &str| {
        let at = dom.find(label).unwrap_or_else(|| panic!("no {label} row"));
        &dom[at..at + dom[at..].find("</tr>").unwrap()]
    };
    let level = simple_mc["record_level"].as_str().unwrap();
    assert!(row_of("recording level").contains(level), "{level}");
    assert!(simple_mc.get("traffic_window").is_none());
    assert!(row_of("traffic window").contains("off (whole route)"));
    // Timing: one row per run plus the total.
    let timing = element(&dom, "table", "timing-table");
    assert_eq!(timing.matches("<tr>").count(), 1 + 4 + 1, "{timing}");

    // Deterministic: the same folder gives the same bytes.
    let o = report(suite);
    assert!(o.status.success());
    assert_eq!(
        std::fs::read_to_string(&html_path).unwrap(),
        html,
        "report is not reproducible"
    );
}

fn copy_summaries(from: &Path, to: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(from.join("runs")).unwrap() {
        let e = e.unwrap();
        let dst = to.join("runs").join(e.file_name());
        std::fs::create_dir_all(&dst).unwrap();
        std::fs::copy(e.path().join("summary.json"), dst.join("summary.json")).unwrap();
        out.push(dst);
    }
    out
}

#[test]
fn missing_mcap_failed_runs_and_no_maps_are_reported_in_their_sections() {
    let d = tempfile::tempdir().unwrap();
    let src = simple_runs();
    // Summaries only (no run.mcap), and one run marked failed with an error.
    let suite = d.path().join("suite");
    let dirs = copy_summaries(src, &suite);
    let failed = dirs
        .iter()
        .find(|p| p.to_string_lossy().contains("lane-following"))
        .unwrap();
    let file = failed.join("summary.json");
    let mut s: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    s["status"] = "failed".into();
    s["error"] = "FMU doStep returned Error at t = 12.3 s".into();
    std::fs::write(&file, serde_json::to_string(&s).unwrap()).unwrap();
    // A folder whose summary is not a summary is listed, not dropped.
    let junk = suite.join("runs/junk_moderate_multicruise_s1");
    std::fs::create_dir_all(&junk).unwrap();
    std::fs::write(junk.join("summary.json"), "{ not json").unwrap();

    let o = report(&suite);
    assert!(
        o.status.success(),
        "report: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let html = std::fs::read_to_string(suite.join("report.html")).unwrap();
    assert!(
        html.contains("No curves for simple_moderate_multicruise_s1"),
        "missing MCAP not reported"
    );
    assert!(html.contains("No run.mcap could be read"));
    assert!(html.contains("No runs of maps other than the simple scenario"));
    let failed_table = &html[html.find("id=\"failed-runs\"").expect("failed runs listed")..];
    assert!(failed_table.contains("FMU doStep returned Error at t = 12.3 s"));
    assert!(failed_table.contains("junk_moderate_multicruise_s1"));
}

#[test]
fn a_folder_without_runs_is_a_clear_error_naming_it() {
    let d = tempfile::tempdir().unwrap();
    let o = report(d.path());
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&d.path().display().to_string()), "{err}");
    assert!(
        err.contains("runs/<map>_<traffic>_<protocol>_s<seed>/"),
        "{err}"
    );
    assert!(err.contains("summary.json"), "{err}");
    assert!(!d.path().join("report.html").exists());
}

#[test]
fn a_suite_folder_uses_the_suites_aggregates_and_totals() {
    let d = tempfile::tempdir().unwrap();
    let suite = d.path().join("suite");
    let o = multicruise(&[
        "suite",
        "--maps",
        "tests/fixtures/maps/short_mixed.toml",
        "--traffic-presets",
        "maps/traffic.toml",
        "--traffic",
        "heavy",
        "--seeds",
        "1",
        "--jobs",
        "2",
        "--out",
        suite.to_str().unwrap(),
    ]);
    assert!(
        o.status.success(),
        "suite: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(suite.join("results.json")).unwrap())
            .unwrap();
    // Every run carries its KE price (from the fuel table) and its highway-only figures, and
    // its summary's per-kind fuel adds up to its fuel.
    for r in results["runs"].as_array().unwrap() {
        let m = &r["metrics"];
        assert_eq!(m["ke_price_source"], "fuel_table", "{}", r["id"]);
        let price = f(m, "ke_price_g_per_kj");
        assert!((0.03..0.1).contains(&price), "{}: {price} g/kJ", r["id"]);
        let (hw, fuel) = (f(m, "highway_fuel_g"), f(m, "fuel_g"));
        assert!(
            hw > 0.0 && hw < fuel,
            "{}: highway {hw} of {fuel} g",
            r["id"]
        );
        let summary: Value = serde_json::from_str(
            &std::fs::read_to_string(suite.join(r["dir"].as_str().unwrap()).join("summary.json"))
                .unwrap(),
        )
        .unwrap();
        let kinds = summary["by_segment_kind"]
            .as_object()
            .expect("by_segment_kind");
        let sum: f64 = kinds.values().map(|k| f(k, "fuel_g")).sum();
        assert!(
            (sum - fuel).abs() < 1e-6 * fuel,
            "{}: {sum} vs {fuel}",
            r["id"]
        );
        assert_eq!(f(&kinds["highway"], "fuel_g"), hw);
        assert_eq!(summary["ke_price_source"], "fuel_table");
    }
    // A run whose folder lost its summary is still listed, from results.json.
    let lost = suite.join("runs/short_mixed_heavy_lane-following_s1/summary.json");
    std::fs::remove_file(&lost).unwrap();

    let o = report(&suite);
    assert!(
        o.status.success(),
        "report: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let html = std::fs::read_to_string(suite.join("report.html")).unwrap();
    assert!(html.contains("Source of the relative figures: the suite's aggregates (results.json)"));
    let agg = results["aggregates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["map"] == "short_mixed")
        .expect("short_mixed aggregate");
    let want = signed(agg["rel_fuel_pct"]["mean"].as_f64().unwrap(), 2);
    let maps = &html[html.find("id=\"maps-table\"").unwrap()..];
    let row = &maps[maps.find("short_mixed").unwrap()..];
    let row = &row[..row.find("</tr>").unwrap()];
    assert!(
        row.contains(&want),
        "suite's relative fuel {want} not in {row}"
    );
    // MultiCruise against each baseline, the ACC one's highway-only figure included.
    let acc = agg["versus"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["baseline"] == "lane-following-acc")
        .expect("versus ACC");
    let versus = &html[html.find("id=\"versus-table\"").expect("versus table")..];
    let row = &versus[versus.find("short_mixed").unwrap()..];
    let row = &row[..row.find("</tr>").unwrap()];
    for key in ["rel_fuel_pct", "rel_fuel_ke_pct", "rel_fuel_highway_pct"] {
        let want = signed(acc[key]["mean"].as_f64().unwrap(), 2);
        assert!(row.contains(&want), "ACC {key} {want} not in {row}");
    }
    assert!(html.contains("id=\"lane-changes-by-kind\""));
    let ke = &html[html.find("id=\"ke-price\"").expect("KE price table")..];
    assert!(ke[..ke.find("</table>").unwrap()].contains("fuel_table"));
    let totals = &html[html
        .find("id=\"suite-totals\"")
        .expect("suite totals table")..];
    let jobs = results["timing"]["jobs"].as_u64().unwrap();
    assert!(
        totals.contains(&format!("<td>{jobs}</td>")),
        "jobs missing from {}",
        &totals[..400]
    );
    let failed = &html[html
        .find("id=\"failed-runs\"")
        .expect("the lost run is listed")..];
    assert!(failed.contains("short_mixed_heavy_lane-following_s1"));
    assert!(failed.contains("no summary.json"));
}
