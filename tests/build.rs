//! Builds the fixture FMUs (tests/fixtures/fmu): each C model is compiled to a shared library
//! with the `cc` crate's compiler and zipped with its modelDescription.xml into
//! `$OUT_DIR/<name>.fmu` (`binaries/linux64/<name>.so`, or the platform's folder and suffix).

use std::io::Write;
use std::path::{Path, PathBuf};

struct Fixture {
    name: &'static str,
    source: &'static str,
    defines: &'static [&'static str],
}

impl Fixture {
    fn fmi3(&self) -> bool {
        self.defines.contains(&"FMI3")
    }
}

const ME2: &[&str] = &["FIXTURE_ME"];
const ME3: &[&str] = &["FIXTURE_ME", "FMI3"];
const CS3: &[&str] = &["FMI3"];

const FIXTURES: &[Fixture] = &[
    Fixture {
        name: "dahlquist",
        source: "dahlquist.c",
        defines: &[],
    },
    Fixture {
        name: "pointmass",
        source: "vehicle.c",
        defines: &[],
    },
    Fixture {
        name: "pedalmass",
        source: "vehicle.c",
        defines: &["PEDAL"],
    },
    Fixture {
        name: "dahlquist_cs3",
        source: "dahlquist.c",
        defines: CS3,
    },
    Fixture {
        name: "pointmass_cs3",
        source: "vehicle.c",
        defines: CS3,
    },
    Fixture {
        name: "dahlquist_me2",
        source: "dahlquist.c",
        defines: ME2,
    },
    Fixture {
        name: "dahlquist_me3",
        source: "dahlquist.c",
        defines: ME3,
    },
    Fixture {
        name: "pointmass_me2",
        source: "vehicle.c",
        defines: ME2,
    },
    Fixture {
        name: "pointmass_me3",
        source: "vehicle.c",
        defines: ME3,
    },
    Fixture {
        name: "ball_me2",
        source: "ball.c",
        defines: ME2,
    },
    Fixture {
        name: "ball_me3",
        source: "ball.c",
        defines: ME3,
    },
    Fixture {
        name: "dahlquist_noterm",
        source: "dahlquist.c",
        defines: &["FIXTURE_NO_TERMINATE"],
    },
    Fixture {
        name: "fault",
        source: "fault/fault.c",
        defines: &[],
    },
];

/// The FMI 2.0 platform folder (FMI 3.0 uses [`platform3`]).
fn platform() -> &'static str {
    match (
        std::env::var("CARGO_CFG_TARGET_OS").as_deref(),
        std::env::var("CARGO_CFG_TARGET_ARCH").as_deref(),
    ) {
        (Ok("linux"), Ok("x86_64")) => "linux64",
        (Ok("linux"), _) => "linux32",
        (Ok("macos"), _) => "darwin64",
        (Ok("windows"), Ok("x86")) => "win32",
        _ => "win64",
    }
}

/// The FMI 3.0 platform tuple.
fn platform3() -> String {
    let arch = std::env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    let os = match std::env::var("CARGO_CFG_TARGET_OS").as_deref() {
        Ok("macos") => "darwin".to_owned(),
        Ok(os) => os.to_owned(),
        Err(_) => "linux".to_owned(),
    };
    format!("{arch}-{os}")
}

fn dll_suffix() -> &'static str {
    match std::env::var("CARGO_CFG_TARGET_OS").as_deref() {
        Ok("macos") => ".dylib",
        Ok("windows") => ".dll",
        _ => ".so",
    }
}

fn main() {
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let src_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/fmu");
    println!("cargo:rerun-if-changed={}", src_dir.display());
    let compiler = cc::Build::new()
        .pic(true)
        .opt_level(2)
        .cargo_metadata(false)
        .get_compiler();
    for f in FIXTURES {
        let lib = out.join(format!("{}{}", f.name, dll_suffix()));
        let mut cmd = compiler.to_command();
        cmd.arg(src_dir.join(f.source))
            .arg(format!("-I{}", src_dir.display()))
            .args([
                "-shared",
                "-fPIC",
                "-O2",
                "-ffp-contract=off",
                "-fvisibility=hidden",
                "-Wall",
            ])
            .arg("-o")
            .arg(&lib)
            .arg("-lm");
        for d in f.defines {
            cmd.arg(format!("-D{d}"));
        }
        let status = cmd
            .status()
            .unwrap_or_else(|e| panic!("cannot run the C compiler: {e}"));
        assert!(status.success(), "compiling fixture {} failed", f.name);

        let fmu = out.join(format!("{}.fmu", f.name));
        let file = std::fs::File::create(&fmu).expect("create fixture fmu");
        let mut zip = zip::ZipWriter::new(file);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .last_modified_time(zip::DateTime::default());
        zip.start_file("modelDescription.xml", opts).unwrap();
        // The model description sits beside the C source: <dir of source>/<name>.xml.
        let xml = src_dir
            .join(f.source)
            .with_file_name(format!("{}.xml", f.name));
        zip.write_all(&std::fs::read(xml).unwrap()).unwrap();
        let folder = if f.fmi3() {
            platform3()
        } else {
            platform().to_owned()
        };
        zip.start_file(
            format!("binaries/{folder}/{}{}", f.name, dll_suffix()),
            opts,
        )
        .unwrap();
        zip.write_all(&std::fs::read(&lib).unwrap()).unwrap();
        zip.finish().unwrap();
    }
    // The tests and benches embed Python (through `multicruise`'s fmpy backend).
    println!("cargo:rerun-if-env-changed=PYO3_PYTHON");
}
