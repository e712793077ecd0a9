//! Variable mapping: binds signals to an FMU's variables (TOML file, format in
//! `harness/data/README.md`), and resolves the binding against a model description.
//!
//! ```toml
//! interface = "acceleration"          # or "pedal"
//! [signals]
//! accel_demand  = { variable = "accel_demand", unit = "m/s2" }
//! fuel_rate     = { variable = "FuelFlow", unit = "L/h", scale = 0.2069444444 }  # SI = v·scale + offset
//! [parameters]                          # start values by FMU variable name
//! mass = 1600.0
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::description::{Causality, FmiVersion, ModelDescription, VarType, Variability};
use super::signal::{Direction, Signal};
use super::units;

/// How the harness drives the model's longitudinal motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum InterfaceKind {
    /// The FMU takes an acceleration demand (m/s²) and has its own controller.
    #[default]
    Acceleration,
    /// The FMU takes accelerator and brake pedals (0..1); the harness closes the loop with its
    /// pedal driver.
    Pedal,
}

/// Errors in a mapping file or in its binding to an FMU.
#[derive(Debug, thiserror::Error)]
pub enum MappingError {
    #[error("cannot read mapping {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("mapping {origin}: {message}")]
    Parse { origin: String, message: String },
    #[error("mapping {origin}: unknown signal {name:?} (known: {known})")]
    UnknownSignal {
        origin: String,
        name: String,
        known: String,
    },
    #[error(
        "mapping {origin}: {what} maps to FMU variable {variable:?}, which {fmu} does not have \
         (nearest names: {near})"
    )]
    UnknownVariable {
        origin: String,
        what: String,
        variable: String,
        fmu: PathBuf,
        near: String,
    },
    #[error(
        "mapping {origin}: signal {signal} gives unit {mapping_unit:?} for FMU variable \
         {variable:?}, but {fmu} declares unit {fmu_unit:?}"
    )]
    UnitMismatch {
        origin: String,
        signal: Signal,
        variable: String,
        mapping_unit: String,
        fmu_unit: String,
        fmu: PathBuf,
    },
    #[error(
        "mapping {origin}: signal {signal} (harness unit {si}) has FMU unit {unit:?} with no known \
         conversion (known: {known}); give `scale` (and `offset`) explicitly"
    )]
    UnknownUnit {
        origin: String,
        signal: Signal,
        si: &'static str,
        unit: String,
        known: String,
    },
    #[error(
        "mapping {origin}: signal {signal} gives unit {unit:?} and scale {scale}, but {unit:?} \
         converts to the harness unit {si} with scale {unit_scale}; give only the unit, or a \
         scale without a unit"
    )]
    ScaleContradictsUnit {
        origin: String,
        signal: Signal,
        unit: String,
        scale: f64,
        si: &'static str,
        unit_scale: f64,
    },
    #[error(
        "mapping {origin}: parameter {name:?} maps to {variable:?}, which has causality \
         {causality}, variability {variability}; expected causality parameter, variability \
         fixed or tunable"
    )]
    NotAParameter {
        origin: String,
        name: String,
        variable: String,
        causality: &'static str,
        variability: &'static str,
    },
    #[error("mapping {origin}: signal {signal} has scale {scale}; it must be finite and non-zero")]
    BadScale {
        origin: String,
        signal: Signal,
        scale: f64,
    },
    #[error(
        "mapping {origin}: signal {signal} maps to {variable:?}, whose causality is {causality}; \
         expected {expected}"
    )]
    WrongCausality {
        origin: String,
        signal: Signal,
        variable: String,
        causality: &'static str,
        expected: &'static str,
    },
    #[error("mapping {origin}: {what} maps to {variable:?} of type {found}; expected {expected}")]
    WrongType {
        origin: String,
        what: String,
        variable: String,
        found: String,
        expected: &'static str,
    },
    #[error("mapping {origin}: the {interface:?} interface needs signal {signal} mapped")]
    Missing {
        origin: String,
        signal: Signal,
        interface: InterfaceKind,
    },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SignalEntry {
    variable: String,
    unit: Option<String>,
    scale: Option<f64>,
    offset: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct MappingFile {
    #[serde(default)]
    interface: InterfaceKind,
    #[serde(default)]
    signals: BTreeMap<String, SignalEntry>,
    #[serde(default)]
    parameters: BTreeMap<String, toml::Value>,
}

/// One signal's binding as written in the mapping.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalBinding {
    pub variable: String,
    pub unit: Option<String>,
    pub scale: Option<f64>,
    pub offset: Option<f64>,
}

/// A parameter start value from the mapping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// A parsed (not yet resolved) mapping.
#[derive(Debug, Clone)]
pub struct Mapping {
    /// The file it came from, or a name for the built-in one.
    pub origin: String,
    pub interface: InterfaceKind,
    pub signals: BTreeMap<Signal, SignalBinding>,
    /// Raw TOML values by FMU variable name; typed on resolution.
    parameters: BTreeMap<String, toml::Value>,
}

/// A signal bound to a variable of a particular FMU.
#[derive(Debug, Clone)]
pub struct ResolvedSignal {
    pub signal: Signal,
    pub variable: String,
    pub value_reference: u32,
    pub var_type: VarType,
    /// SI = fmu · scale + offset.
    pub scale: f64,
    pub offset: f64,
    /// The FMU-side unit, if known.
    pub unit: Option<String>,
}

impl ResolvedSignal {
    pub fn to_si(&self, fmu_value: f64) -> f64 {
        fmu_value * self.scale + self.offset
    }
    pub fn from_si(&self, si: f64) -> f64 {
        (si - self.offset) / self.scale
    }
}

/// A parameter start value bound to a variable.
#[derive(Debug, Clone)]
pub struct ResolvedParameter {
    pub variable: String,
    pub value_reference: u32,
    pub value: ParamValue,
}

/// A mapping resolved against one FMU's model description.
#[derive(Debug, Clone)]
pub struct ResolvedMapping {
    pub origin: String,
    pub interface: InterfaceKind,
    /// Input, output and parameter signals, in [`Signal::ALL`] order.
    pub signals: Vec<ResolvedSignal>,
    pub parameters: Vec<ResolvedParameter>,
}

impl ResolvedMapping {
    pub fn get(&self, signal: Signal) -> Option<&ResolvedSignal> {
        self.signals.iter().find(|s| s.signal == signal)
    }
    pub fn of_direction(&self, d: Direction) -> impl Iterator<Item = &ResolvedSignal> {
        self.signals
            .iter()
            .filter(move |s| s.signal.direction() == d)
    }
}

impl Mapping {
    /// Reads a mapping file.
    pub fn load(path: &Path) -> Result<Self, MappingError> {
        let text = std::fs::read_to_string(path).map_err(|source| MappingError::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parses mapping TOML; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, MappingError> {
        let file: MappingFile = toml::from_str(text).map_err(|e| MappingError::Parse {
            origin: origin.to_owned(),
            message: e.to_string().trim().replace('\n', " "),
        })?;
        let mut signals = BTreeMap::new();
        for (name, entry) in file.signals {
            let signal = Signal::from_name(&name).ok_or_else(|| MappingError::UnknownSignal {
                origin: origin.to_owned(),
                name: name.clone(),
                known: Signal::ALL.map(Signal::name).join(", "),
            })?;
            if let Some(scale) = entry.scale
                && (!scale.is_finite() || scale == 0.0)
            {
                return Err(MappingError::BadScale {
                    origin: origin.to_owned(),
                    signal,
                    scale,
                });
            }
            if let (Some(scale), Some(unit)) = (entry.scale, &entry.unit)
                && let Some(unit_scale) = units::scale_to(signal.si_unit(), unit)
                && !scale_agrees(scale, unit_scale)
            {
                return Err(MappingError::ScaleContradictsUnit {
                    origin: origin.to_owned(),
                    signal,
                    unit: unit.clone(),
                    scale,
                    si: signal.si_unit(),
                    unit_scale,
                });
            }
            signals.insert(
                signal,
                SignalBinding {
                    variable: entry.variable,
                    unit: entry.unit,
                    scale: entry.scale,
                    offset: entry.offset,
                },
            );
        }
        Ok(Self {
            origin: origin.to_owned(),
            interface: file.interface,
            signals,
            parameters: file.parameters,
        })
    }

    /// Signals the interface cannot work without.
    pub fn required(interface: InterfaceKind) -> &'static [Signal] {
        match interface {
            InterfaceKind::Acceleration => {
                &[Signal::AccelDemand, Signal::VehicleSpeed, Signal::FuelRate]
            }
            InterfaceKind::Pedal => &[
                Signal::AcceleratorPedal,
                Signal::BrakePedal,
                Signal::VehicleSpeed,
                Signal::FuelRate,
            ],
        }
    }

    /// Binds the mapping to `md` (the model description of the FMU at `fmu`): every variable must
    /// exist with a fitting causality and type, and every unit must agree with the model's.
    pub fn resolve(
        &self,
        md: &ModelDescription,
        fmu: &Path,
    ) -> Result<ResolvedMapping, MappingError> {
        let origin = || self.origin.clone();
        for &signal in Self::required(self.interface) {
            if !self.signals.contains_key(&signal) {
                return Err(MappingError::Missing {
                    origin: origin(),
                    signal,
                    interface: self.interface,
                });
            }
        }
        let find = |what: String, name: &str| {
            md.variable(name)
                .ok_or_else(|| MappingError::UnknownVariable {
                    origin: origin(),
                    what,
                    variable: name.to_owned(),
                    fmu: fmu.to_owned(),
                    near: md.near_names(name, 5).join(", "),
                })
        };
        let mut signals = Vec::new();
        for signal in Signal::ALL {
            let Some(b) = self.signals.get(&signal) else {
                continue;
            };
            let var = find(format!("signal {signal}"), &b.variable)?;
            let (ok_causality, expected): (&[Causality], &str) = match signal.direction() {
                Direction::Input => (&[Causality::Input], "input"),
                Direction::Output => (&[Causality::Output, Causality::Local], "output (or local)"),
                Direction::Parameter => (&[Causality::Parameter], "parameter"),
            };
            if !ok_causality.contains(&var.causality) {
                return Err(MappingError::WrongCausality {
                    origin: origin(),
                    signal,
                    variable: var.name.clone(),
                    causality: var.causality.as_str(),
                    expected,
                });
            }
            let type_ok = match (md.fmi_version, signal.direction()) {
                (FmiVersion::V2, Direction::Output) => matches!(
                    var.var_type,
                    VarType::Real | VarType::Integer | VarType::Enumeration
                ),
                (FmiVersion::V3, Direction::Output) => {
                    matches!(var.type_name.as_str(), "Float64" | "Int32")
                }
                (FmiVersion::V2, _) => var.var_type == VarType::Real,
                (FmiVersion::V3, _) => var.type_name == "Float64",
            };
            if !type_ok {
                return Err(MappingError::WrongType {
                    origin: origin(),
                    what: format!("signal {signal}"),
                    variable: var.name.clone(),
                    found: var.type_name.clone(),
                    expected: match (md.fmi_version, signal.direction()) {
                        (FmiVersion::V2, Direction::Output) => "Real or Integer",
                        (FmiVersion::V2, _) => "Real",
                        (FmiVersion::V3, Direction::Output) => "Float64 or Int32",
                        (FmiVersion::V3, _) => "Float64",
                    },
                });
            }
            if let (Some(mu), Some(fu)) = (&b.unit, &var.unit)
                && mu != fu
            {
                return Err(MappingError::UnitMismatch {
                    origin: origin(),
                    signal,
                    variable: var.name.clone(),
                    mapping_unit: mu.clone(),
                    fmu_unit: fu.clone(),
                    fmu: fmu.to_owned(),
                });
            }
            let unit = b.unit.clone().or_else(|| var.unit.clone());
            let scale = match (b.scale, &unit) {
                (Some(s), _) => s,
                (None, None) => 1.0,
                (None, Some(u)) => units::scale_to(signal.si_unit(), u).ok_or_else(|| {
                    MappingError::UnknownUnit {
                        origin: origin(),
                        signal,
                        si: signal.si_unit(),
                        unit: u.clone(),
                        known: units::known_units(signal.si_unit()).join(", "),
                    }
                })?,
            };
            signals.push(ResolvedSignal {
                signal,
                variable: var.name.clone(),
                value_reference: var.value_reference,
                var_type: var.var_type,
                scale,
                offset: b.offset.unwrap_or(0.0),
                unit,
            });
        }
        let mut parameters = Vec::new();
        for (name, value) in &self.parameters {
            let var = find(format!("parameter {name:?}"), name)?;
            let wrong = |expected| MappingError::WrongType {
                origin: origin(),
                what: format!("parameter {name:?} = {value}"),
                variable: var.name.clone(),
                found: var.type_name.clone(),
                expected,
            };
            if !matches!(var.causality, Causality::Parameter)
                || var.variability == Variability::Constant
            {
                return Err(MappingError::NotAParameter {
                    origin: origin(),
                    name: name.clone(),
                    variable: var.name.clone(),
                    causality: var.causality.as_str(),
                    variability: var.variability.as_str(),
                });
            }
            if md.fmi_version == FmiVersion::V3
                && !matches!(var.type_name.as_str(), "Float64" | "Int32" | "Boolean")
            {
                return Err(wrong("Float64, Int32 or Boolean"));
            }
            let value = match (var.var_type, value) {
                (VarType::Real, toml::Value::Float(f)) => ParamValue::Real(*f),
                (VarType::Real, toml::Value::Integer(i)) => ParamValue::Real(*i as f64),
                (VarType::Integer | VarType::Enumeration, toml::Value::Integer(i)) => {
                    ParamValue::Integer(i32::try_from(*i).map_err(|_| wrong("a 32-bit integer"))?)
                }
                (VarType::Boolean, toml::Value::Boolean(b)) => ParamValue::Boolean(*b),
                (VarType::Real, _) => return Err(wrong("a number (Real)")),
                (VarType::Integer | VarType::Enumeration, _) => return Err(wrong("an integer")),
                (VarType::Boolean, _) => return Err(wrong("true or false")),
                _ => return Err(wrong("Real, Integer or Boolean")),
            };
            parameters.push(ResolvedParameter {
                variable: var.name.clone(),
                value_reference: var.value_reference,
                value,
            });
        }
        Ok(ResolvedMapping {
            origin: self.origin.clone(),
            interface: self.interface,
            signals,
            parameters,
        })
    }
}

/// Whether a mapping's explicit `scale` is the unit's conversion (to 1e-12 relative: a
/// scale written with 12+ significant digits of 1/3.6 passes).
fn scale_agrees(scale: f64, unit_scale: f64) -> bool {
    (scale - unit_scale).abs() <= 1e-12 * unit_scale.abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scale_contradicting_the_unit_is_refused() {
        let err = Mapping::parse(
            "[signals]\nvehicle_speed = { variable = \"v\", unit = \"km/h\", scale = 1.0 }",
            "m.toml",
        )
        .unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("gives unit \"km/h\" and scale 1"), "{msg}");
        assert!(msg.contains("with scale 0.2777"), "{msg}");
        // The unit's own conversion, written out, is accepted.
        Mapping::parse(
            "[signals]\nvehicle_speed = { variable = \"v\", unit = \"km/h\", scale = 0.2777777777777778 }",
            "m.toml",
        )
        .unwrap();
    }

    #[test]
    fn unknown_signal_is_named() {
        let err = Mapping::parse("[signals]\nspeed = { variable = \"v\" }", "m.toml").unwrap_err();
        assert!(
            err.to_string().contains("unknown signal \"speed\""),
            "{err}"
        );
    }

    #[test]
    fn parse_error_names_origin_and_line() {
        let err = Mapping::parse("interface = \n", "m.toml").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("m.toml") && msg.contains("line 1"), "{msg}");
    }

    #[test]
    fn zero_scale_is_refused() {
        let err = Mapping::parse(
            "[signals]\nfuel_rate = { variable = \"f\", scale = 0.0 }",
            "m.toml",
        )
        .unwrap_err();
        assert!(err.to_string().contains("finite and non-zero"), "{err}");
    }
}
