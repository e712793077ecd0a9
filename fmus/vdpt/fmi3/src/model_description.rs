//! The FMI 3.0 `modelDescription.xml`, generated from the SAME variable table as the 2.0 one
//! ([`vdpt::variables::VARIABLES`]: names, value references, units, causalities, ranges) and the
//! vehicle folder's defaults. The `instantiationToken` is a SHA-256 digest of the XML body (token
//! left out) and of every resource file, computed the way the 2.0 GUID is, so that identical
//! sources give a byte-identical FMU and the binary can check its resources at instantiation.
//!
//! Units: the `UnitDefinitions` are the 2.0 ones (plus `s` for `time`); each Float64 variable
//! names its unit through `declaredType` → a `<Float64Type unit=…>` in `TypeDefinitions` (one per
//! unit) rather than a `unit` attribute on the variable: both are FMI 3.0, and the declared type is
//! what the `fmi` crate's 3.0 schema (the harness's native importer) accepts.

use sha2::{Digest, Sha256};
use std::fmt::Write as _;
use std::path::Path;
use vdpt::Parameters;
use vdpt::VehicleData;
use vdpt::error::VehicleDataError;
use vdpt::model_description::resource_files;
use vdpt::variables::{Causality, UNITS, VARIABLES, Value, VarType, Variable, start_value};

/// FMI log categories of the 3.0 FMU: (name, description). The names are the 2.0 FMU's.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Model events: gear shifts, lock-up, fuel cut-off",
    ),
    ("logStatusWarning", "Calls that returned fmi3Warning"),
    (
        "logStatusError",
        "Calls that returned fmi3Error or fmi3Fatal",
    ),
    ("logCalls", "Every FMI function call"),
];

/// Value reference of the independent variable `time` [s], which FMI 3.0 requires (exactly one
/// variable of causality `independent`). It is not in the 2.0 table (2.0 has no such variable);
/// 0 is unused there.
pub const TIME_VALUE_REFERENCE: u32 = 0;

/// The FMI 3.0 platform tuple of the binary (binaries/<tuple>/<modelIdentifier>.so).
pub const PLATFORM_TUPLE: &str = "x86_64-linux";

const TOKEN_PLACEHOLDER: &str = "@INSTANTIATION_TOKEN@";

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Unit of the independent variable `time`.
pub const TIME_UNIT: &str = "s";

/// Name of the `<Float64Type>` that carries `unit` (FMI 3.0 gives a variable its unit through a
/// declared type here: the variable table's unit, spelt `Float64.<unit>`).
pub fn declared_type(unit: &str) -> String {
    format!("Float64.{unit}")
}

/// The units of the Float64 variables ([`UNITS`] order, then `s` for `time`), one type each.
fn float64_units() -> Vec<&'static str> {
    let mut v: Vec<&'static str> = UNITS
        .iter()
        .map(|u| u.name)
        .filter(|n| VARIABLES.iter().any(|v| v.unit == Some(*n)))
        .collect();
    v.push(TIME_UNIT);
    v
}

/// The FMI 3.0 element name of a variable's type.
pub fn type_element(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "Float64",
        VarType::Integer => "Int32",
        VarType::Boolean => "Boolean",
    }
}

/// (causality, variability, initial) attributes of a variable, as in the 2.0 description.
fn causality_attributes(v: &Variable) -> (&'static str, &'static str, Option<&'static str>) {
    match (v.causality, v.ty) {
        (Causality::Input, _) => ("input", "continuous", None),
        (Causality::Output, VarType::Real) => ("output", "continuous", Some("calculated")),
        (Causality::Output, _) => ("output", "discrete", Some("calculated")),
        (Causality::Parameter, _) => ("parameter", "fixed", Some("exact")),
    }
}

/// The XML with the token placeholder, for the vehicle `data`.
fn body(data: &VehicleData) -> String {
    let p = Parameters::defaults(data);
    let id = data.spec.model_identifier();
    let version = env!("CARGO_PKG_VERSION");
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{id}" instantiationToken="{TOKEN_PLACEHOLDER}" description="{}" author="MultiCruise project" version="{version}" generationTool="vdpt-fmi3 {version}" variableNamingConvention="flat">"#,
        escape(&format!(
            "VD&PT vehicle '{}': {}",
            data.spec.name, data.spec.description
        )),
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{id}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="false" canSerializeFMUState="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="true" providesEvaluateDiscreteStates="false"/>"#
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
    // The unit of the independent variable `time` (only in 3.0: see TIME_VALUE_REFERENCE).
    x.push_str("    <Unit name=\"s\"><BaseUnit s=\"1\"/></Unit>\n");
    x.push_str("  </UnitDefinitions>\n  <TypeDefinitions>\n");
    for u in float64_units() {
        let _ = writeln!(
            x,
            r#"    <Float64Type name="{}" unit="{}"/>"#,
            escape(&declared_type(u)),
            escape(u)
        );
    }
    x.push_str("  </TypeDefinitions>\n  <LogCategories>\n");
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
    let _ = writeln!(
        x,
        r#"    <Float64 name="time" valueReference="{TIME_VALUE_REFERENCE}" description="Simulation time" causality="independent" variability="continuous" declaredType="{}"/>"#,
        escape(&declared_type(TIME_UNIT))
    );
    for v in VARIABLES {
        let (causality, variability, initial) = causality_attributes(v);
        let _ = write!(
            x,
            r#"    <{} name="{}" valueReference="{}" description="{}" causality="{causality}" variability="{variability}""#,
            type_element(v.ty),
            v.name,
            v.value_reference,
            escape(v.description)
        );
        if let Some(i) = initial {
            let _ = write!(x, r#" initial="{i}""#);
        }
        if let Some(u) = v.unit {
            let _ = write!(x, r#" declaredType="{}""#, escape(&declared_type(u)));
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
        x.push_str("/>\n");
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    let outputs: Vec<u32> = VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.value_reference)
        .collect();
    for vr in &outputs {
        let _ = writeln!(x, r#"    <Output valueReference="{vr}"/>"#);
    }
    for vr in &outputs {
        let _ = writeln!(x, r#"    <InitialUnknown valueReference="{vr}"/>"#);
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// The instantiation token for an XML body and the resource folder `resources`
/// (the same digest construction as the 2.0 GUID).
fn token(body: &str, resources: &Path) -> Result<String, VehicleDataError> {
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

/// The FMI 3.0 `modelDescription.xml` and its instantiation token for the vehicle loaded from
/// `data.folder`.
pub fn generate(data: &VehicleData) -> Result<(String, String), VehicleDataError> {
    let b = body(data);
    let t = token(&b, &data.folder)?;
    Ok((b.replace(TOKEN_PLACEHOLDER, &t), t))
}
