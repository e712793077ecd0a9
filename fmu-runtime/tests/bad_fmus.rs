//! Every bad-FMU case gives a message naming the file and the problem (library level; the CLI
//! exit codes are tested in harness/tests/cli.rs).

use fmu_runtime::archive::{ArchiveLimits, FmuArchive};
use fmu_runtime::{self as fmu, Backend, FmuError, Mapping, ModelStart, RuntimeError};
use multicruise_tests::{fixture_entries, write_zip};

fn md(version: &str, interfaces: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="{version}" modelName="m" guid="{{0}}">
  {interfaces}
  <ModelVariables>
    <ScalarVariable name="v" valueReference="0" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#
    )
}

const MAP: &str = "[signals]\naccel_demand = { variable = \"accel_demand\" }\nvehicle_speed = { variable = \"vehicle_speed\" }\nfuel_rate = { variable = \"fuel_rate\" }";

fn open_err(path: &std::path::Path) -> String {
    let e = fmu::open(
        path,
        &Mapping::parse(MAP, "m.toml").unwrap(),
        Backend::Native,
        &ModelStart::default(),
    )
    .unwrap_err();
    fmu::error_chain(&e)
}

#[test]
fn not_a_zip() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("text.fmu");
    std::fs::write(&p, "this is not a zip").unwrap();
    let msg = open_err(&p);
    assert!(
        msg.contains("text.fmu is not an FMU: not a zip archive"),
        "{msg}"
    );
}

#[test]
fn missing_file() {
    let msg = open_err(std::path::Path::new("/nonexistent/none.fmu"));
    assert!(
        msg.contains("cannot read FMU /nonexistent/none.fmu"),
        "{msg}"
    );
}

#[test]
fn no_model_description() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_zip(dir.path(), "empty.fmu", &[("resources/x.txt", b"x")]);
    let msg = open_err(&p);
    assert!(
        msg.contains("empty.fmu is not an FMU: it has no modelDescription.xml"),
        "{msg}"
    );
}

#[test]
fn malformed_xml_gives_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let xml = "<?xml version=\"1.0\"?>\n<fmiModelDescription fmiVersion=\"2.0\">\n  <ModelVariables>\n</fmiModelDescription>";
    let p = write_zip(
        dir.path(),
        "malformed.fmu",
        &[("modelDescription.xml", xml.as_bytes())],
    );
    let msg = open_err(&p);
    assert!(
        msg.contains("malformed.fmu: modelDescription.xml is malformed XML at line 4"),
        "{msg}"
    );
    assert!(msg.contains("column"), "{msg}");
}

#[test]
fn fmi_1_0_is_unsupported() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_zip(
        dir.path(),
        "fmi1.fmu",
        &[("modelDescription.xml", md("1.0", "").as_bytes())],
    );
    let msg = open_err(&p);
    assert!(
        msg.contains("fmi1.fmu: FMI version \"1.0\" is not supported"),
        "{msg}"
    );
}

#[test]
fn no_cs_or_me_interface_is_unsupported() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_zip(
        dir.path(),
        "none.fmu",
        &[("modelDescription.xml", md("2.0", "").as_bytes())],
    );
    let msg = open_err(&p);
    assert!(
        msg.contains(
            "none.fmu: the FMU has no Co-Simulation or Model Exchange interface (it offers no interface)"
        ),
        "{msg}"
    );
}

#[test]
fn no_binary_for_this_platform_lists_the_platforms_it_has() {
    let dir = tempfile::tempdir().unwrap();
    let xml = md("2.0", r#"<CoSimulation modelIdentifier="m"/>"#);
    let p = write_zip(
        dir.path(),
        "win.fmu",
        &[
            ("modelDescription.xml", xml.as_bytes()),
            ("binaries/win64/m.dll", b"MZ"),
            ("binaries/darwin64/m.dylib", b"x"),
        ],
    );
    let msg = open_err(&p);
    assert!(
        msg.contains("win.fmu: no binary for this platform: expected binaries/linux64/m.so"),
        "{msg}"
    );
    assert!(msg.contains("darwin64 (m.dylib); win64 (m.dll)"), "{msg}");
}

#[test]
fn zip_slip_entry_is_refused_before_extraction() {
    let dir = tempfile::tempdir().unwrap();
    let xml = md("2.0", r#"<CoSimulation modelIdentifier="m"/>"#);
    let p = write_zip(
        dir.path(),
        "slip.fmu",
        &[
            ("modelDescription.xml", xml.as_bytes()),
            ("../../evil.so", b"x"),
        ],
    );
    let msg = open_err(&p);
    assert!(
        msg.contains("slip.fmu: zip entry \"../../evil.so\" would be extracted outside"),
        "{msg}"
    );
    assert!(!dir.path().parent().unwrap().join("evil.so").exists());
}

#[test]
fn absurd_uncompressed_size_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let xml = md("2.0", r#"<CoSimulation modelIdentifier="m"/>"#);
    let zeros = vec![0u8; 1 << 20];
    let p = write_zip(
        dir.path(),
        "bomb.fmu",
        &[
            ("modelDescription.xml", xml.as_bytes()),
            ("resources/zeros", &zeros),
        ],
    );
    let limits = ArchiveLimits {
        max_uncompressed_bytes: 64 << 10,
        ..ArchiveLimits::default()
    };
    let msg = FmuArchive::open_with(&p, limits).unwrap_err().to_string();
    assert!(msg.contains("bomb.fmu: uncompressed size"), "{msg}");
    assert!(msg.contains("exceeds the limit of 65536 bytes"), "{msg}");
}

#[test]
fn a_corrupt_binary_fails_to_load_with_the_file_named() {
    let dir = tempfile::tempdir().unwrap();
    let mut entries = fixture_entries("pointmass");
    for (name, content) in &mut entries {
        if name.starts_with("binaries/") {
            *content = b"not an ELF".to_vec();
        }
    }
    let refs: Vec<(&str, &[u8])> = entries
        .iter()
        .map(|(n, c)| (n.as_str(), c.as_slice()))
        .collect();
    let p = write_zip(dir.path(), "corrupt.fmu", &refs);
    let e = fmu::open(
        &p,
        &Mapping::parse(MAP, "m.toml").unwrap(),
        Backend::Native,
        &ModelStart::default(),
    )
    .unwrap_err();
    assert!(
        matches!(e, FmuError::Runtime(RuntimeError::Load { .. })),
        "{e}"
    );
    assert!(
        e.to_string()
            .contains("corrupt.fmu: cannot load the FMU binary"),
        "{e}"
    );
}
