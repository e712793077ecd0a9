//! `fmu-packager`: writes a standard FMI 2.0 or FMI 3.0 Co-Simulation `.fmu` (zip) from a built
//! shared library (`vdpt` for 2.0, `vdpt-fmi3` for 3.0) and a vehicle folder, byte-identical for
//! identical inputs:
//!   modelDescription.xml            generated from vdpt's variable table and the vehicle folder
//!                                   (the 2.0 or the 3.0 form, `--fmi-version`)
//!   binaries/<platform>/<id>.so     the cdylib, named after the vehicle's model identifier
//!                                   (`vdpt` unless vehicle.toml sets `model_identifier`);
//!                                   platform `linux64` (2.0) or `x86_64-linux` (3.0) by default
//!   resources/…                     the vehicle folder, file by file
//! Entries are sorted, timestamps fixed at 1980-01-01 00:00:00, permissions fixed (0644 files,
//! 0755 the library, 0755 directories), deflate compression.
//!
//! Usage: fmu-packager --resources fmus/vdpt/vehicles/sedan --binary target/release/libvdpt.so \
//!                     --out target/fmu/vdpt.fmu
//!        fmu-packager --fmi-version 3 --resources fmus/vdpt/vehicles/sedan \
//!                     --binary target/release/libvdpt_fmi3.so --out target/fmu/vdpt_fmi3.fmu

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
    about = "Package the VD&PT model into an FMI 2.0 or 3.0 Co-Simulation FMU"
)]
struct Args {
    /// Vehicle folder that becomes the FMU's resources/ (vehicle.toml + tables).
    #[arg(long)]
    resources: PathBuf,
    /// The built shared library (target/release/libvdpt.so for 2.0,
    /// target/release/libvdpt_fmi3.so for 3.0).
    #[arg(long)]
    binary: PathBuf,
    /// Output .fmu path (its folder is created).
    #[arg(long)]
    out: PathBuf,
    /// FMI version of the FMU: 2 (modelDescription 2.0, GUID) or 3 (3.0, instantiationToken).
    #[arg(long, default_value = "2", value_parser = clap::value_parser!(u8).range(2..=3))]
    fmi_version: u8,
    /// FMI platform folder of the binary [default: linux64 for FMI 2, x86_64-linux for FMI 3].
    #[arg(long)]
    platform: Option<String>,
}

/// The FMI version of the package.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum FmiVersion {
    V2,
    V3,
}

impl FmiVersion {
    fn default_platform(self) -> &'static str {
        match self {
            FmiVersion::V2 => "linux64",
            FmiVersion::V3 => vdpt_fmi3::model_description::PLATFORM_TUPLE,
        }
    }

    /// modelDescription.xml and its GUID (2.0) or instantiation token (3.0).
    fn model_description(self, data: &VehicleData) -> Result<(String, String)> {
        Ok(match self {
            FmiVersion::V2 => generate(data)?,
            FmiVersion::V3 => vdpt_fmi3::model_description::generate(data)?,
        })
    }

    fn build_hint(self) -> &'static str {
        match self {
            FmiVersion::V2 => "cargo build --release -p vdpt",
            FmiVersion::V3 => "cargo build --release -p vdpt-fmi3",
        }
    }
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
    let version = if args.fmi_version == 3 {
        FmiVersion::V3
    } else {
        FmiVersion::V2
    };
    let platform = args
        .platform
        .clone()
        .unwrap_or_else(|| version.default_platform().to_owned());
    let id = package(&args.resources, &args.binary, &args.out, &platform, version)?;
    let what = match version {
        FmiVersion::V2 => "FMI 2.0, GUID",
        FmiVersion::V3 => "FMI 3.0, instantiationToken",
    };
    println!("{} ({what} {id})", args.out.display());
    Ok(())
}

/// Writes the FMU to `out` and returns its GUID (2.0) or instantiation token (3.0).
fn package(
    resources: &Path,
    binary: &Path,
    out: &Path,
    platform: &str,
    version: FmiVersion,
) -> Result<String> {
    let data = VehicleData::load(resources)
        .with_context(|| format!("vehicle folder {} is not valid", resources.display()))?;
    let (xml, guid) = version
        .model_description(&data)
        .context("cannot generate modelDescription.xml")?;
    let library = read(binary)?;
    if library.get(..4) != Some(b"\x7fELF".as_slice()) {
        bail!(
            "{} is not an ELF shared library (build it with `{}`)",
            binary.display(),
            version.build_hint()
        );
    }

    // (name, bytes, mode), sorted by name; directories are added before their contents.
    let mut files: Vec<(String, Vec<u8>, u32)> = vec![
        ("modelDescription.xml".into(), xml.into_bytes(), 0o644),
        (
            format!("binaries/{platform}/{}.so", data.spec.model_identifier()),
            library,
            0o755,
        ),
    ];
    for (rel, path) in resource_files(resources)? {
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

    if let Some(parent) = out.parent() {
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
    let tmp = out.with_extension("fmu.tmp");
    std::fs::write(&tmp, buf.get_ref())
        .with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, out)
        .with_context(|| format!("cannot move {} to {}", tmp.display(), out.display()))?;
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
        let ga = package(&resources, &binary, &a, "linux64", FmiVersion::V2).unwrap();
        let gb = package(&resources, &binary, &b, "linux64", FmiVersion::V2).unwrap();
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
        let v2 = FmiVersion::V2;
        let e = package(&vdpt::bundled_vehicle_dir(), &fake, &out, "linux64", v2).unwrap_err();
        assert!(format!("{e:#}").contains("not an ELF"), "{e:#}");
        let e = package(dir.path(), &fake, &out, "linux64", v2).unwrap_err();
        assert!(format!("{e:#}").contains("vehicle.toml"), "{e:#}");
        assert!(!out.exists());
    }

    #[test]
    fn fmi3_packaging_is_byte_reproducible_and_names_the_3_0_layout() {
        let dir = tempfile::tempdir().unwrap();
        let resources = vdpt::bundled_vehicle_dir();
        let binary = dir.path().join("libvdpt_fmi3.so");
        let mut elf = b"\x7fELF".to_vec();
        elf.extend((0..4096u32).map(|k| (k % 241) as u8));
        std::fs::write(&binary, elf).unwrap();
        let v3 = FmiVersion::V3;
        let platform = v3.default_platform();
        let (a, b) = (dir.path().join("a.fmu"), dir.path().join("b/b.fmu"));
        let ta = package(&resources, &binary, &a, platform, v3).unwrap();
        let tb = package(&resources, &binary, &b, platform, v3).unwrap();
        assert_eq!(ta, tb);
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());

        let mut zip = zip::ZipArchive::new(std::fs::File::open(&a).unwrap()).unwrap();
        let names: Vec<String> = (0..zip.len())
            .map(|i| zip.by_index(i).unwrap().name().to_owned())
            .collect();
        for n in [
            "modelDescription.xml",
            "binaries/x86_64-linux/vdpt.so",
            "resources/vehicle.toml",
        ] {
            assert!(names.iter().any(|x| x == n), "{n} missing in {names:?}");
        }
        assert!(!names.iter().any(|n| n.starts_with("binaries/linux64")));
        let mut xml = String::new();
        zip.by_name("modelDescription.xml")
            .unwrap()
            .read_to_string(&mut xml)
            .unwrap();
        assert!(xml.contains(r#"fmiVersion="3.0""#));
        assert!(xml.contains(&format!("instantiationToken=\"{ta}\"")));
        // The 2.0 package of the same folder has a different description, hence identifier.
        let g2 = package(
            &resources,
            &binary,
            &dir.path().join("c.fmu"),
            "linux64",
            FmiVersion::V2,
        )
        .unwrap();
        assert_ne!(g2, ta);
    }
}
