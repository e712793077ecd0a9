//! Issue 8's map hardening: an ego starting at the route end, oversized map and presets files,
//! too many tables, and scripted vehicles overlapping at t = 0 are refused with located errors.

use multicruise_world::map::{MAX_MAP_FILE_BYTES, MAX_SEGMENTS};
use multicruise_world::traffic::MAX_PRESETS_FILE_BYTES;
use multicruise_world::{Map, TrafficPresets};

const BASE: &str = r#"
name = "t"
[ego]
start_s_m = EGO
start_lane = 0
start_speed_kmh = 50.0

[[segment]]
kind = "highway"
length_m = 1600.0
lanes = 2
speed_limit_kmh = 112.0
"#;

fn map(ego_s_m: &str, extra: &str) -> String {
    format!("{}{extra}", BASE.replace("EGO", ego_s_m))
}

fn err(text: &str) -> String {
    Map::from_toml_str(text, "t.toml").unwrap_err().to_string()
}

#[test]
fn an_ego_starting_at_the_route_end_is_refused() {
    let e = err(&map("1600.0", ""));
    assert!(
        e.starts_with("t.toml: ego.start_s_m: start at 1600 m"),
        "{e}"
    );
    assert!(e.contains("0 <= start_s_m < 1600 m"), "{e}");
    // Just before the end is a (short) route.
    Map::from_toml_str(&map("1599.0", ""), "t.toml").unwrap();
}

#[test]
fn a_map_file_over_the_size_limit_is_refused_naming_the_file_and_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.toml");
    let mut text = map("0.0", "");
    text.push_str(&"#".repeat(MAX_MAP_FILE_BYTES as usize));
    std::fs::write(&path, &text).unwrap();
    let e = Map::load(&path).unwrap_err().to_string();
    assert!(
        e.contains(&format!(
            "{}: the file is {} bytes, more than the limit of {MAX_MAP_FILE_BYTES} bytes (a map file)",
            path.display(),
            text.len()
        )),
        "{e}"
    );
    // The same limit applies to text handed over directly.
    assert!(
        err(&text).starts_with("t.toml: the file is"),
        "{}",
        err(&text)
    );
}

#[test]
fn a_presets_file_over_the_size_limit_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("traffic.toml");
    let mut text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../maps/traffic.toml"),
    )
    .unwrap();
    TrafficPresets::from_toml_str(&text, "traffic.toml").unwrap();
    text.push_str(&"#".repeat(MAX_PRESETS_FILE_BYTES as usize));
    std::fs::write(&path, &text).unwrap();
    let e = TrafficPresets::load(&path).unwrap_err().to_string();
    assert!(
        e.contains(&format!(
            "{}: the file is {} bytes, more than the limit of {MAX_PRESETS_FILE_BYTES} bytes",
            path.display(),
            text.len()
        )),
        "{e}"
    );
}

#[test]
fn too_many_segments_are_refused() {
    let seg =
        "\n[[segment]]\nkind = \"highway\"\nlength_m = 10.0\nlanes = 2\nspeed_limit_kmh = 112.0\n";
    let e = err(&map("0.0", &seg.repeat(MAX_SEGMENTS)));
    assert!(
        e.contains(&format!(
            "t.toml: segment: {} [[segment]] tables; allowed: at most {MAX_SEGMENTS}",
            MAX_SEGMENTS + 1
        )),
        "{e}"
    );
}

fn scripted(name: &str, lane: i64, s_m: f64, kind: &str) -> String {
    format!(
        "\n[[scripted]]\nname = \"{name}\"\nkind = \"{kind}\"\nlane = {lane}\nstart_s_m = {s_m:?}\nspeed_kmh = 60.0\n"
    )
}

#[test]
fn scripted_vehicles_overlapping_at_t0_are_refused_naming_both() {
    // A car's front 3 m behind a truck's front: inside the truck's 12 m.
    let text = map(
        "0.0",
        &(scripted("lorry", 0, 300.0, "truck") + &scripted("small car", 0, 297.0, "car")),
    );
    let e = err(&text);
    assert!(e.starts_with("t.toml: scripted[1].start_s_m: "), "{e}");
    assert!(
        e.contains("lorry (front at 300 m, length 12 m) and small car (front at 297 m, length 4.5 m) overlap in lane 0 at t = 0"),
        "{e}"
    );
    // The same two in different lanes, or one truck length apart, are fine.
    for extra in [
        scripted("lorry", 0, 300.0, "truck") + &scripted("small car", 1, 297.0, "car"),
        scripted("lorry", 0, 300.0, "truck") + &scripted("small car", 0, 288.0, "car"),
    ] {
        Map::from_toml_str(&map("0.0", &extra), "t.toml").unwrap();
    }
}
