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
        name: "fault",
        source: "fault/fault.c",
        defines: &[],
    },
];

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
        zip.start_file(
            format!("binaries/{}/{}{}", platform(), f.name, dll_suffix()),
            opts,
        )
        .unwrap();
        zip.write_all(&std::fs::read(&lib).unwrap()).unwrap();
        zip.finish().unwrap();
    }
    // The tests and benches embed Python (through `multicruise`'s fmpy backend).
    println!("cargo:rerun-if-env-changed=PYO3_PYTHON");
}
