//! `fmu check` severities and `fmu info` contents, on fixture FMUs edited into the cases.

use multicruise::check::check;
use multicruise::fmu::{FmuArchive, Mapping};
use multicruise_tests::{fixture, fixture_entries, write_zip};

/// `name`'s entries with its modelDescription.xml passed through `edit`, zipped into `dir`.
fn edited(dir: &std::path::Path, name: &str, edit: impl Fn(&str) -> String) -> std::path::PathBuf {
    let entries: Vec<(String, Vec<u8>)> = fixture_entries(name)
        .into_iter()
        .map(|(n, c)| {
            if n == "modelDescription.xml" {
                let xml = String::from_utf8(c).unwrap();
                (n, edit(&xml).into_bytes())
            } else {
                (n, c)
            }
        })
        .collect();
    let refs: Vec<(&str, &[u8])> = entries
        .iter()
        .map(|(n, c)| (n.as_str(), c.as_slice()))
        .collect();
    write_zip(dir, &format!("{name}_edited.fmu"), &refs)
}

const POINTMASS_MAP: &str = "[signals]\naccel_demand = { variable = \"accel_demand\" }\nvehicle_speed = { variable = \"speed\" }\nfuel_rate = { variable = \"fuel_rate\" }";

#[test]
fn missing_initial_unknowns_is_a_warning_not_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = edited(dir.path(), "pointmass", |xml| {
        let (a, rest) = xml.split_once("<InitialUnknowns>").unwrap();
        let (_, b) = rest.split_once("</InitialUnknowns>").unwrap();
        format!("{a}{b}")
    });
    let r = check(&p, None);
    let text = r.lines.join("\n");
    assert_eq!(r.failed, 0, "{text}");
    assert!(r.warnings >= 1, "{text}");
    assert!(
        text.contains("WARN model structure: no InitialUnknowns"),
        "{text}"
    );
    assert!(text.contains("ok   backends agree"), "{text}");
    assert!(text.contains("(every Real output, no mapping)"), "{text}");
}

#[test]
fn a_foreign_fmu_is_not_checked_against_a_mapping_unless_one_is_given() {
    let r = check(&fixture("dahlquist_me3"), None);
    let text = r.lines.join("\n");
    assert_eq!(r.failed, 0, "{text}");
    assert!(text.contains("skip mapping: no --fmu-map given"), "{text}");
    // A given mapping is checked: `speed` is not a variable of the point mass.
    let bad = Mapping::parse(POINTMASS_MAP, "bad.map.toml").unwrap();
    let r = check(&fixture("pointmass_cs3"), Some(&bad));
    let text = r.lines.join("\n");
    assert_eq!(r.failed, 1, "{text}");
    assert!(
        text.contains("FAIL mapping: mapping bad.map.toml"),
        "{text}"
    );
}

#[test]
fn an_fmi3_alias_resolves_in_a_mapping_and_fmpy_reads_the_same_variables() {
    let dir = tempfile::tempdir().unwrap();
    let p = edited(dir.path(), "pointmass_cs3", |xml| {
        xml.replacen(
            r#"description="speed"/>"#,
            r#"description="speed"><Alias name="speed"/></Float64>"#,
            1,
        )
    });
    let map = Mapping::parse(POINTMASS_MAP, "alias.map.toml").unwrap();
    let r = check(&p, Some(&map));
    let text = r.lines.join("\n");
    assert_eq!(r.failed, 0, "{text}");
    assert!(text.contains("ok   fmpy model description"), "{text}");
    assert!(text.contains("ok   mapping"), "{text}");
    let info = multicruise::info::render(&FmuArchive::open(&p).unwrap());
    assert!(info.contains("speed"), "{info}");
}

#[test]
fn info_shows_units_descriptions_and_the_interfaces_offered() {
    let info = multicruise::info::render(&FmuArchive::open(&fixture("ball_me2")).unwrap());
    for needle in [
        "CoSimulation:       -",
        "ModelExchange:      modelIdentifier ball_me2",
        "ScheduledExecution: -",
        "continuous states: 2, event indicators: 1",
        "runs as:     FMI 2.0 Model Exchange (ball_me2)",
        "coefficient of restitution",
        "m/s2",
    ] {
        assert!(info.contains(needle), "{needle:?} missing:\n{info}");
    }
}
