//! `modelDescription.xml`, generated from the variable table ([`crate::variables::VARIABLES`]) and
//! the vehicle folder's defaults. The GUID is a SHA-256 digest of the XML body (with the GUID left
//! out) and of every resource file, so that identical sources give a byte-identical FMU and the
//! binary can check, at instantiation, that its resources are the ones described.

use crate::error::VehicleDataError;
use crate::parameters::Parameters;
use crate::variables::{Causality, UNITS, VARIABLES, Value, VarType, start_value};
use crate::vehicle_data::VehicleData;
use sha2::{Digest, Sha256};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// FMI log categories of the FMU: (name, description).
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Model events: gear shifts, lock-up, fuel cut-off",
    ),
    ("logStatusWarning", "Calls that returned fmi2Warning"),
    (
        "logStatusError",
        "Calls that returned fmi2Error or fmi2Fatal",
    ),
    ("logCalls", "Every FMI function call"),
];

const GUID_PLACEHOLDER: &str = "@GUID@";

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The XML with the GUID placeholder, for the vehicle `data`.
fn body(data: &VehicleData) -> String {
    let p = Parameters::defaults(data);
    let id = data.spec.model_identifier();
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{id}" guid="{GUID_PLACEHOLDER}" description="{}" author="MultiCruise project" version="{}" generationTool="vdpt {}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        escape(&format!(
            "VD&PT vehicle '{}': {}",
            data.spec.name, data.spec.description
        )),
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{id}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#
    );
    x.push_str("  <UnitDefinitions>\n");
    for u in UNITS {
        let mut base = String::new();
        for (k, e) in [("kg", u.kg), ("m", u.m), ("s", u.s), ("rad", u.rad)] {
            if e != 0 {
                let _ = write!(base, r#" {k}="{e}""#);
            }
        }
        if u.factor != 1.0 {
            let _ = write!(base, r#" factor="{}""#, u.factor);
        }
        let _ = writeln!(
            x,
            r#"    <Unit name="{}"><BaseUnit{base}/></Unit>"#,
            escape(u.name)
        );
    }
    x.push_str("  </UnitDefinitions>\n  <LogCategories>\n");
    for (name, d) in LOG_CATEGORIES {
        let _ = writeln!(
            x,
            r#"    <Category name="{name}" description="{}"/>"#,
            escape(d)
        );
    }
    x.push_str("  </LogCategories>\n");
    x.push_str(r#"  <DefaultExperiment startTime="0" stopTime="100" stepSize="0.01"/>"#);
    x.push_str("\n  <ModelVariables>\n");
    for (k, v) in VARIABLES.iter().enumerate() {
        let (causality, variability, initial) = match (v.causality, v.ty) {
            (Causality::Input, _) => ("input", "continuous", None),
            (Causality::Output, VarType::Real) => ("output", "continuous", Some("calculated")),
            (Causality::Output, _) => ("output", "discrete", Some("calculated")),
            (Causality::Parameter, _) => ("parameter", "fixed", Some("exact")),
        };
        let _ = writeln!(x, "    <!-- index {} -->", k + 1);
        let _ = write!(
            x,
            r#"    <ScalarVariable name="{}" valueReference="{}" description="{}" causality="{causality}" variability="{variability}""#,
            v.name,
            v.value_reference,
            escape(v.description)
        );
        if let Some(i) = initial {
            let _ = write!(x, r#" initial="{i}""#);
        }
        x.push_str(">\n      <");
        x.push_str(match v.ty {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
        });
        if let Some(u) = v.unit {
            let _ = write!(x, r#" unit="{}""#, escape(u));
        }
        if let Some(m) = v.min {
            let _ = write!(x, r#" min="{m}""#);
        }
        if let Some(m) = v.max {
            let _ = write!(x, r#" max="{m}""#);
        }
        match start_value(v.id, &p) {
            Some(Value::Real(s)) => {
                let _ = write!(x, r#" start="{s}""#);
            }
            Some(Value::Integer(s)) => {
                let _ = write!(x, r#" start="{s}""#);
            }
            Some(Value::Boolean(s)) => {
                let _ = write!(x, r#" start="{s}""#);
            }
            None => {}
        }
        x.push_str("/>\n    </ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    let outputs: Vec<usize> = VARIABLES
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(k, _)| k + 1)
        .collect();
    for k in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{k}"/>"#);
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for k in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{k}"/>"#);
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// Every regular file under `dir`, as (path relative to `dir` with `/` separators, full path),
/// sorted by relative path.
pub fn resource_files(dir: &Path) -> Result<Vec<(String, PathBuf)>, VehicleDataError> {
    fn walk(
        root: &Path,
        dir: &Path,
        out: &mut Vec<(String, PathBuf)>,
    ) -> Result<(), VehicleDataError> {
        let io = |source| VehicleDataError::Io {
            path: dir.to_path_buf(),
            source,
        };
        for entry in std::fs::read_dir(dir).map_err(io)? {
            let path = entry.map_err(io)?.path();
            if path.is_dir() {
                walk(root, &path, out)?;
            } else if path.is_file() {
                let rel = path
                    .strip_prefix(root)
                    .unwrap_or(&path)
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect::<Vec<_>>()
                    .join("/");
                out.push((rel, path));
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out)?;
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// The GUID for an XML body and the resource folder `resources`.
fn guid(body: &str, resources: &Path) -> Result<String, VehicleDataError> {
    let mut h = Sha256::new();
    h.update(body.as_bytes());
    for (rel, path) in resource_files(resources)? {
        let bytes = std::fs::read(&path).map_err(|source| VehicleDataError::Io {
            path: path.clone(),
            source,
        })?;
        h.update((rel.len() as u64).to_le_bytes());
        h.update(rel.as_bytes());
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
    }
    let d = h.finalize();
    let hex: String = d.iter().take(16).map(|b| format!("{b:02x}")).collect();
    Ok(format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    ))
}

/// `modelDescription.xml` and its GUID for the vehicle loaded from `data.folder`.
pub fn generate(data: &VehicleData) -> Result<(String, String), VehicleDataError> {
    let b = body(data);
    let g = guid(&b, &data.folder)?;
    Ok((b.replace(GUID_PLACEHOLDER, &g), g))
}
