//! `fmu-packager`: writes a standard FMI 2.0 `.fmu` (zip) from a built `vdpt` shared library and a
//! vehicle folder, byte-identical for identical inputs:
//!   modelDescription.xml            generated from vdpt's variable table and the vehicle folder
//!   binaries/linux64/<id>.so        the cdylib, named after the vehicle's model identifier
//!                                   (`vdpt` unless vehicle.toml sets `model_identifier`)
//!   resources/…                     the vehicle folder, file by file
//! Entries are sorted, timestamps fixed at 1980-01-01 00:00:00, permissions fixed (0644 files,
//! 0755 the library, 0755 directories), deflate compression.
//!
//! Usage: fmu-packager --resources fmus/vdpt/vehicles/sedan --binary target/release/libvdpt.so \
//!                     --out target/fmu/vdpt.fmu

use anyhow::{Context, Result, bail};
use clap::Parser;
use std::io::Write;
use std::path::{Path, PathBuf};
use vdpt::model_description::{generate, resource_files};
use vdpt::vehicle_data::VehicleData;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

#[derive(Debug, Parser)]
#[command(
    version,
    about = "Package the VD&PT model into an FMI 2.0 Co-Simulation FMU"
)]
struct Args {
    /// Vehicle folder that becomes the FMU's resources/ (vehicle.toml + tables).
    #[arg(long)]
    resources: PathBuf,
    /// The built shared library (target/release/libvdpt.so).
    #[arg(long)]
    binary: PathBuf,
    /// Output .fmu path (its folder is created).
    #[arg(long)]
    out: PathBuf,
    /// FMI platform folder of the binary.
    #[arg(long, default_value = "linux64")]
    platform: String,
}

/// One zip entry: a directory (name ends in '/') or a file.
enum Entry {
    Dir(String),
    File {
        name: String,
        bytes: Vec<u8>,
        mode: u32,
    },
}

impl Entry {
    fn name(&self) -> &str {
        match self {
            Entry::Dir(n) => n,
            Entry::File { name, .. } => name,
        }
    }
}

fn options(mode: u32) -> SimpleFileOptions {
    SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .compression_level(Some(6))
        .last_modified_time(DateTime::default())
        .unix_permissions(mode)
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))
}

fn main() -> Result<()> {
    let args = Args::parse();
    let guid = package(&args.resources, &args.binary, &args.out, &args.platform)?;
    println!("{} (GUID {guid})", args.out.display());
    Ok(())
}

/// Writes the FMU to `out` and returns its GUID.
fn package(resources: &Path, binary: &Path, out: &Path, platform: &str) -> Result<String> {
    let args = Args {
        resources: resources.to_path_buf(),
        binary: binary.to_path_buf(),
        out: out.to_path_buf(),
        platform: platform.to_owned(),
    };
    let data = VehicleData::load(&args.resources)
        .with_context(|| format!("vehicle folder {} is not valid", args.resources.display()))?;
    let (xml, guid) = generate(&data).context("cannot generate modelDescription.xml")?;
    let library = read(&args.binary)?;
    if library.get(..4) != Some(b"\x7fELF".as_slice()) {
        bail!(
            "{} is not an ELF shared library (build it with `cargo build --release -p vdpt`)",
            args.binary.display()
        );
    }

    // (name, bytes, mode), sorted by name; directories are added before their contents.
    let mut files: Vec<(String, Vec<u8>, u32)> = vec![
        ("modelDescription.xml".into(), xml.into_bytes(), 0o644),
        (
            format!(
                "binaries/{}/{}.so",
                args.platform,
                data.spec.model_identifier()
            ),
            library,
            0o755,
        ),
    ];
    for (rel, path) in resource_files(&args.resources)? {
        files.push((format!("resources/{rel}"), read(&path)?, 0o644));
    }
    files.sort_by(|a, b| a.0.cmp(&b.0));
    let mut dirs: Vec<String> = Vec::new();
    for (name, _, _) in &files {
        let parts: Vec<&str> = name.split('/').collect();
        for k in 1..parts.len() {
            let d = format!("{}/", parts[..k].join("/"));
            if !dirs.contains(&d) {
                dirs.push(d);
            }
        }
    }

    if let Some(parent) = args.out.parent() {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create {}", parent.display()))?;
    }
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut zip = ZipWriter::new(&mut buf);
        let mut entries: Vec<Entry> = dirs
            .into_iter()
            .map(Entry::Dir)
            .chain(
                files
                    .into_iter()
                    .map(|(name, bytes, mode)| Entry::File { name, bytes, mode }),
            )
            .collect();
        entries.sort_by(|a, b| a.name().cmp(b.name()));
        for entry in entries {
            match entry {
                Entry::Dir(name) => {
                    zip.add_directory(name.trim_end_matches('/'), options(0o755))?
                }
                Entry::File { name, bytes, mode } => {
                    zip.start_file(name.as_str(), options(mode))?;
                    zip.write_all(&bytes)?;
                }
            }
        }
        zip.finish()?;
    }
    // Write atomically so that a reader never sees a half-written FMU.
    let tmp = args.out.with_extension("fmu.tmp");
    std::fs::write(&tmp, buf.get_ref())
        .with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, &args.out)
        .with_context(|| format!("cannot move {} to {}", tmp.display(), args.out.display()))?;
    Ok(guid)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    #[test]
    fn packaging_is_byte_reproducible_and_complete() {
        let dir = tempfile::tempdir().unwrap();
        let resources = vdpt::bundled_vehicle_dir();
        // A stand-in with the ELF magic (the packager does not look further).
        let binary = dir.path().join("libvdpt.so");
        let mut elf = b"\x7fELF".to_vec();
        elf.extend((0..4096u32).map(|k| (k % 251) as u8));
        std::fs::write(&binary, elf).unwrap();
        let (a, b) = (dir.path().join("a.fmu"), dir.path().join("b/b.fmu"));
        let ga = package(&resources, &binary, &a, "linux64").unwrap();
        let gb = package(&resources, &binary, &b, "linux64").unwrap();
        assert_eq!(ga, gb);
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());

        let mut zip = zip::ZipArchive::new(std::fs::File::open(&a).unwrap()).unwrap();
        let names: Vec<String> = (0..zip.len())
            .map(|i| zip.by_index(i).unwrap().name().to_owned())
            .collect();
        let mut sorted = names.clone();
        sorted.sort();
        assert_eq!(names, sorted, "entries sorted");
        for n in [
            "modelDescription.xml",
            "binaries/linux64/vdpt.so",
            "resources/vehicle.toml",
            "resources/engine_fuel_map.csv",
        ] {
            assert!(names.iter().any(|x| x == n), "{n} missing in {names:?}");
        }
        let mut xml = String::new();
        zip.by_name("modelDescription.xml")
            .unwrap()
            .read_to_string(&mut xml)
            .unwrap();
        assert!(xml.contains(&format!("guid=\"{ga}\"")));
        assert!(xml.contains(r#"modelIdentifier="vdpt""#));
        assert!(
            !xml.contains("generationDateAndTime"),
            "no timestamps in the XML"
        );
    }

    #[test]
    fn rejects_a_non_elf_binary_and_a_bad_vehicle_folder() {
        let dir = tempfile::tempdir().unwrap();
        let fake = dir.path().join("lib.so");
        std::fs::write(&fake, b"not a library").unwrap();
        let out = dir.path().join("x.fmu");
        let e = package(&vdpt::bundled_vehicle_dir(), &fake, &out, "linux64").unwrap_err();
        assert!(format!("{e:#}").contains("not an ELF"), "{e:#}");
        let e = package(dir.path(), &fake, &out, "linux64").unwrap_err();
        assert!(format!("{e:#}").contains("vehicle.toml"), "{e:#}");
        assert!(!out.exists());
    }
}
