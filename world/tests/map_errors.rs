//! Every kind of map error names the file and the place, and says what is allowed.

use multicruise_world::{Map, MapError, TrafficPresets};

const BASE: &str = r#"
name = "t"
[ego]
start_lane = 0
[[segment]]
kind = "arterial"
length_m = 1000.0
lanes = 2
speed_limit_kmh = 50.0
"#;

fn load(text: &str) -> MapError {
    Map::from_toml_str(text, "bad.toml").expect_err("must fail")
}

fn invalid(text: &str) -> (String, String, String, String) {
    match load(text) {
        e @ MapError::Invalid { .. } => {
            let msg = e.to_string();
            let MapError::Invalid {
                field,
                problem,
                allowed,
                ..
            } = e
            else {
                unreachable!()
            };
            (msg, field, problem, allowed)
        }
        other => panic!("expected a semantic error, got {other}"),
    }
}

#[test]
fn base_map_is_valid() {
    let m = Map::from_toml_str(BASE, "ok.toml").unwrap();
    assert_eq!(m.length_m(), 1000.0);
}

#[test]
fn toml_syntax_error_names_file_line_and_column() {
    let text = format!("{BASE}\nlanes_extra = = 3\n");
    let e = load(&text);
    let MapError::Parse {
        line,
        column,
        ref file,
        ..
    } = e
    else {
        panic!("{e}")
    };
    assert_eq!(file.to_str(), Some("bad.toml"));
    assert_eq!(line, 11);
    assert!(column > 1, "column {column}");
    assert!(e.to_string().starts_with("bad.toml:11:"), "{e}");
}

#[test]
fn unknown_field_is_rejected_with_its_line_and_the_expected_names() {
    let text = BASE.replace("lanes = 2", "lanes = 2\nspeed_limit_mph = 30");
    let e = load(&text);
    let msg = e.to_string();
    let MapError::Parse { line, .. } = e else {
        panic!("{msg}")
    };
    assert_eq!(line, 9, "{msg}");
    assert!(msg.contains("speed_limit_mph"), "{msg}");
    assert!(
        msg.contains("speed_limit_kmh"),
        "lists the allowed fields: {msg}"
    );
}

#[test]
fn unknown_segment_kind_lists_the_kinds() {
    let msg = load(&BASE.replace("\"arterial\"", "\"freeway\"")).to_string();
    assert!(
        msg.contains("freeway") && msg.contains("highway") && msg.contains("on_ramp"),
        "{msg}"
    );
}

#[test]
fn negative_length() {
    let (msg, field, _, allowed) = invalid(&BASE.replace("length_m = 1000.0", "length_m = -5.0"));
    assert_eq!(field, "segment[0].length_m");
    assert!(allowed.contains("greater than 0"), "{msg}");
    assert!(msg.starts_with("bad.toml: segment[0].length_m"), "{msg}");
}

#[test]
fn signal_outside_its_segment() {
    let text = format!(
        "{BASE}[[segment.signal]]\nstop_line_m = 1200.0\ncycle_s = 60\ngreen_s = 25\nyellow_s = 4\n"
    );
    let (msg, field, problem, allowed) = invalid(&text);
    assert_eq!(field, "segment[0].signal[0].stop_line_m");
    assert!(
        problem.contains("1200") && problem.contains("outside"),
        "{msg}"
    );
    assert!(allowed.contains("1000"), "{msg}");
}

#[test]
fn signal_plan_longer_than_cycle() {
    let text = format!(
        "{BASE}[[segment.signal]]\nstop_line_m = 500.0\ncycle_s = 60\ngreen_s = 58\nyellow_s = 4\n"
    );
    let (_, field, _, allowed) = invalid(&text);
    assert_eq!(field, "segment[0].signal[0].yellow_s");
    assert!(allowed.contains("green_s + yellow_s <= cycle_s"));
}

#[test]
fn signal_on_a_highway() {
    let text = format!(
        "{BASE}[[segment.signal]]\nstop_line_m = 500.0\ncycle_s = 60\ngreen_s = 25\nyellow_s = 4\n"
    )
    .replace("\"arterial\"", "\"highway\"");
    let (_, field, _, allowed) = invalid(&text);
    assert_eq!(field, "segment[0].signal");
    assert!(allowed.contains("arterial"));
}

#[test]
fn non_monotonic_profile() {
    let text = BASE.replace(
        "lanes = 2",
        "lanes = 2\ngrade = [{ s_m = 0.0, grade_pct = 1.0 }, { s_m = 500.0, grade_pct = 2.0 }, { s_m = 400.0, grade_pct = 0.0 }]",
    );
    let (msg, field, problem, allowed) = invalid(&text);
    assert_eq!(field, "segment[0].grade[2].s_m");
    assert!(problem.contains("non-monotonic"), "{msg}");
    assert_eq!(allowed, "strictly increasing s_m");
}

#[test]
fn grade_needs_exactly_one_unit() {
    let text = BASE.replace(
        "lanes = 2",
        "lanes = 2\ngrade = [{ s_m = 0.0, grade_pct = 1.0, grade_rad = 0.01 }]",
    );
    let (_, field, _, allowed) = invalid(&text);
    assert_eq!(field, "segment[0].grade[0]");
    assert!(allowed.contains("grade_pct") && allowed.contains("grade_rad"));
}

#[test]
fn unknown_lane_for_scripted_vehicle_and_ego() {
    let text = format!("{BASE}[[scripted]]\nlane = 2\nstart_s_m = 100.0\nspeed_kmh = 40.0\n");
    let (msg, field, problem, allowed) = invalid(&text);
    assert_eq!(field, "scripted[0].lane");
    assert!(problem.contains("unknown lane 2"), "{msg}");
    assert!(allowed.contains("0 (rightmost) to 1"), "{msg}");

    let (_, field, _, _) = invalid(&BASE.replace("start_lane = 0", "start_lane = -1"));
    assert_eq!(field, "ego.start_lane");
}

#[test]
fn ramps_must_connect_to_a_highway() {
    let text = BASE.replace("\"arterial\"", "\"off_ramp\"");
    let (_, field, _, allowed) = invalid(&text);
    assert_eq!(field, "segment[0].kind");
    assert!(allowed.contains("after a highway"));
}

#[test]
fn missing_file_names_the_file() {
    let e = Map::load("/nonexistent/dir/m.toml").unwrap_err();
    assert!(matches!(e, MapError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/dir/m.toml"));
}

#[test]
fn preset_errors_name_the_field() {
    let text = r#"
[preset.x]
truck_share = 1.5
desired_speed_factor_mean = 1.0
desired_speed_factor_sd = 0.1
truck_max_speed_kmh = 90
[preset.x.spacing_m_per_vehicle_per_lane]
highway = 50
on_ramp = 80
off_ramp = 80
arterial = 100
"#;
    let e = TrafficPresets::from_toml_str(text, "traffic.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("traffic.toml: preset.x.truck_share") && e.contains("0 to 1"),
        "{e}"
    );
    let e = TrafficPresets::from_toml_str(
        &text.replace("arterial = 100", "arterial = 100\nbus = 3"),
        "traffic.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("traffic.toml:12:") && e.contains("bus"), "{e}");
}
