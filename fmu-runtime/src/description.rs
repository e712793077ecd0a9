//! The parts of `modelDescription.xml` the runtime uses, read the same way for every backend.
//!
//! The runtime reads the model description itself (rather than through one backend's schema
//! types) so that both backends resolve the same value references, `fmu info` can list any
//! FMI 2.0/3.0 FMU, and malformed XML is reported with its line and column.

use std::path::{Path, PathBuf};

/// A model description that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    #[error(
        "{path}: modelDescription.xml is malformed XML at line {line}, column {column}: {message}"
    )]
    MalformedXml {
        path: PathBuf,
        line: u32,
        column: u32,
        message: String,
    },

    #[error("{path}: invalid modelDescription.xml: {message}")]
    InvalidModelDescription { path: PathBuf, message: String },

    #[error(
        "{path}: FMI version {version:?} is not supported (supported: FMI 2.0 and 3.0, \
         Co-Simulation or Model Exchange)"
    )]
    UnsupportedFmiVersion { path: PathBuf, version: String },
}

/// The FMI major version of an FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum FmiVersion {
    #[serde(rename = "2.0")]
    V2,
    #[serde(rename = "3.0")]
    V3,
}

/// `causality` of a model variable (FMI 2.0 names; FMI 3.0 maps onto the same set).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
    StructuralParameter,
}

impl Causality {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "parameter" => Self::Parameter,
            "calculatedParameter" => Self::CalculatedParameter,
            "input" => Self::Input,
            "output" => Self::Output,
            "local" => Self::Local,
            "independent" => Self::Independent,
            "structuralParameter" => Self::StructuralParameter,
            _ => return None,
        })
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Self::Parameter => "parameter",
            Self::CalculatedParameter => "calculatedParameter",
            Self::Input => "input",
            Self::Output => "output",
            Self::Local => "local",
            Self::Independent => "independent",
            Self::StructuralParameter => "structuralParameter",
        }
    }
}

/// `variability` of a model variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "constant" => Self::Constant,
            "fixed" => Self::Fixed,
            "tunable" => Self::Tunable,
            "discrete" => Self::Discrete,
            "continuous" => Self::Continuous,
            _ => return None,
        })
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Self::Constant => "constant",
            Self::Fixed => "fixed",
            Self::Tunable => "tunable",
            Self::Discrete => "discrete",
            Self::Continuous => "continuous",
        }
    }
}

/// The value type of a variable (FMI 3.0 float/int widths are kept in `type_name`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    /// FMI 2.0 `Real`, FMI 3.0 `Float64`/`Float32`.
    Real,
    /// FMI 2.0 `Integer`, FMI 3.0 `Int*`/`UInt*`.
    Integer,
    Boolean,
    String,
    Enumeration,
    /// Anything else (FMI 3.0 `Binary`, `Clock`).
    Other,
}

/// One model variable.
#[derive(Debug, Clone)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub causality: Causality,
    pub variability: Variability,
    pub var_type: VarType,
    /// The element name as written (`Real`, `Float64`, `Int32`, …).
    pub type_name: String,
    /// The unit, directly or through the variable's `declaredType`.
    pub unit: Option<String>,
    /// The start value as written in the XML.
    pub start: Option<String>,
    pub description: Option<String>,
    /// FMI 3.0 `<Alias>` names of this variable (same value reference).
    pub aliases: Vec<String>,
}

/// The Co-Simulation, Model-Exchange or Scheduled-Execution interface element.
#[derive(Debug, Clone)]
pub struct Interface {
    pub model_identifier: String,
    /// Model Exchange: whether the importer must call `completedIntegratorStep` (FMI 2.0:
    /// `completedIntegratorStepNotNeeded` false, the default; FMI 3.0:
    /// `needsCompletedIntegratorStep` true).
    pub needs_completed_integrator_step: bool,
}

/// The `<ModelStructure>` facts the runtime uses.
#[derive(Debug, Clone, Default)]
pub struct ModelStructure {
    /// Whether the element is present at all.
    pub present: bool,
    /// FMI 2.0 `<InitialUnknowns>` present (FMI 3.0 lists `<InitialUnknown>` elements).
    pub has_initial_unknowns: bool,
    /// Number of continuous states: FMI 2.0 `<Derivatives>` entries, FMI 3.0
    /// `<ContinuousStateDerivative>` elements.
    pub continuous_states: usize,
    /// Number of event indicators: FMI 2.0 `numberOfEventIndicators`, FMI 3.0
    /// `<EventIndicator>` elements.
    pub event_indicators: usize,
}

/// What the harness knows of an FMU from its `modelDescription.xml`.
#[derive(Debug, Clone)]
pub struct ModelDescription {
    pub fmi_version: FmiVersion,
    /// The `fmiVersion` attribute as written.
    pub fmi_version_text: String,
    pub model_name: String,
    /// FMI 2.0 `guid`, FMI 3.0 `instantiationToken`.
    pub guid: String,
    pub co_simulation: Option<Interface>,
    pub model_exchange: Option<Interface>,
    /// FMI 3.0 `<ScheduledExecution>` (not supported by the runtime; listed by `fmu info`).
    pub scheduled_execution: Option<Interface>,
    pub variables: Vec<Variable>,
    pub model_structure: ModelStructure,
}

impl ModelDescription {
    /// Parses `xml`; `path` (the FMU file) is only used in error messages.
    pub fn parse(xml: &str, path: &Path) -> Result<Self, DescriptionError> {
        let doc = roxmltree::Document::parse(xml).map_err(|e| {
            let pos = e.pos();
            DescriptionError::MalformedXml {
                path: path.to_owned(),
                line: pos.row,
                column: pos.col,
                message: e.to_string(),
            }
        })?;
        let invalid = |message: String| DescriptionError::InvalidModelDescription {
            path: path.to_owned(),
            message,
        };
        let root = doc.root_element();
        if root.tag_name().name() != "fmiModelDescription" {
            return Err(invalid(format!(
                "root element is <{}>, expected <fmiModelDescription>",
                root.tag_name().name()
            )));
        }
        let version_text = root
            .attribute("fmiVersion")
            .ok_or_else(|| invalid("<fmiModelDescription> has no fmiVersion attribute".into()))?
            .to_owned();
        let fmi_version = if version_text == "2.0" {
            FmiVersion::V2
        } else if version_text.starts_with("3.") {
            FmiVersion::V3
        } else {
            return Err(DescriptionError::UnsupportedFmiVersion {
                path: path.to_owned(),
                version: version_text,
            });
        };
        let required = |name: &str| {
            root.attribute(name)
                .map(str::to_owned)
                .ok_or_else(|| invalid(format!("<fmiModelDescription> has no {name} attribute")))
        };
        let model_name = required("modelName")?;
        let guid = match fmi_version {
            FmiVersion::V2 => required("guid")?,
            FmiVersion::V3 => required("instantiationToken")?,
        };

        let interface = |tag: &str| -> Result<Option<Interface>, DescriptionError> {
            match root.children().find(|n| n.has_tag_name(tag)) {
                None => Ok(None),
                Some(node) => {
                    let id = node.attribute("modelIdentifier").ok_or_else(|| {
                        invalid(format!("<{tag}> has no modelIdentifier attribute"))
                    })?;
                    let needs_completed_integrator_step = match fmi_version {
                        FmiVersion::V2 => {
                            node.attribute("completedIntegratorStepNotNeeded") != Some("true")
                        }
                        FmiVersion::V3 => {
                            node.attribute("needsCompletedIntegratorStep") == Some("true")
                        }
                    };
                    Ok(Some(Interface {
                        model_identifier: id.to_owned(),
                        needs_completed_integrator_step,
                    }))
                }
            }
        };
        let co_simulation = interface("CoSimulation")?;
        let model_exchange = interface("ModelExchange")?;
        let scheduled_execution = interface("ScheduledExecution")?;

        // Units declared through <TypeDefinitions>.
        let mut type_units: Vec<(String, String)> = Vec::new();
        if let Some(defs) = root.children().find(|n| n.has_tag_name("TypeDefinitions")) {
            for def in defs.children().filter(|n| n.is_element()) {
                // FMI 2.0: <SimpleType name=".."><Real unit=".."/></SimpleType>;
                // FMI 3.0: <Float64Type name=".." unit=".."/>.
                let Some(name) = def.attribute("name") else {
                    continue;
                };
                let unit = def.attribute("unit").or_else(|| {
                    def.children()
                        .filter(|n| n.is_element())
                        .find_map(|n| n.attribute("unit"))
                });
                if let Some(unit) = unit {
                    type_units.push((name.to_owned(), unit.to_owned()));
                }
            }
        }
        let declared_unit = |declared: Option<&str>| {
            declared.and_then(|d| {
                type_units
                    .iter()
                    .find(|(n, _)| n == d)
                    .map(|(_, u)| u.clone())
            })
        };

        let vars_node = root
            .children()
            .find(|n| n.has_tag_name("ModelVariables"))
            .ok_or_else(|| invalid("no <ModelVariables> element".into()))?;
        let mut variables = Vec::new();
        for node in vars_node.children().filter(|n| n.is_element()) {
            let pos = doc.text_pos_at(node.range().start);
            let at = format!("line {}", pos.row);
            // FMI 2.0 wraps the typed element in <ScalarVariable>; FMI 3.0 uses it directly.
            let (typed, attrs) = match fmi_version {
                FmiVersion::V2 => {
                    if !node.has_tag_name("ScalarVariable") {
                        continue;
                    }
                    let typed = node.children().find(|n| n.is_element()).ok_or_else(|| {
                        invalid(format!("<ScalarVariable> at {at} has no type element"))
                    })?;
                    (typed, node)
                }
                FmiVersion::V3 => (node, node),
            };
            let name = attrs
                .attribute("name")
                .ok_or_else(|| invalid(format!("variable at {at} has no name")))?
                .to_owned();
            let vr_text = attrs.attribute("valueReference").ok_or_else(|| {
                invalid(format!("variable {name:?} ({at}) has no valueReference"))
            })?;
            let value_reference = vr_text.trim().parse::<u32>().map_err(|_| {
                invalid(format!(
                    "variable {name:?} ({at}) has valueReference {vr_text:?}, not an unsigned integer"
                ))
            })?;
            let causality_text = attrs.attribute("causality").unwrap_or("local");
            let causality = Causality::parse(causality_text).ok_or_else(|| {
                invalid(format!(
                    "variable {name:?} ({at}) has unknown causality {causality_text:?}"
                ))
            })?;
            let type_name = typed.tag_name().name().to_owned();
            let var_type = match type_name.as_str() {
                "Real" | "Float64" | "Float32" => VarType::Real,
                "Integer" | "Int8" | "Int16" | "Int32" | "Int64" | "UInt8" | "UInt16"
                | "UInt32" | "UInt64" => VarType::Integer,
                "Boolean" => VarType::Boolean,
                "String" => VarType::String,
                "Enumeration" => VarType::Enumeration,
                _ => VarType::Other,
            };
            let default_variability = if var_type == VarType::Real {
                "continuous"
            } else {
                "discrete"
            };
            let variability_text = attrs
                .attribute("variability")
                .unwrap_or(default_variability);
            let variability = Variability::parse(variability_text).ok_or_else(|| {
                invalid(format!(
                    "variable {name:?} ({at}) has unknown variability {variability_text:?}"
                ))
            })?;
            let unit = typed
                .attribute("unit")
                .map(str::to_owned)
                .or_else(|| declared_unit(typed.attribute("declaredType")));
            variables.push(Variable {
                name,
                value_reference,
                causality,
                variability,
                var_type,
                type_name,
                unit,
                start: typed.attribute("start").map(str::to_owned),
                description: attrs.attribute("description").map(str::to_owned),
                aliases: node
                    .children()
                    .filter(|n| n.has_tag_name("Alias"))
                    .filter_map(|n| n.attribute("name").map(str::to_owned))
                    .collect(),
            });
        }

        let model_structure = match root.children().find(|n| n.has_tag_name("ModelStructure")) {
            None => ModelStructure {
                event_indicators: Self::fmi2_event_indicators(&root, fmi_version),
                ..ModelStructure::default()
            },
            Some(ms) => {
                let count = |tag: &str| ms.children().filter(|n| n.has_tag_name(tag)).count();
                match fmi_version {
                    FmiVersion::V2 => ModelStructure {
                        present: true,
                        has_initial_unknowns: count("InitialUnknowns") > 0,
                        continuous_states: ms
                            .children()
                            .find(|n| n.has_tag_name("Derivatives"))
                            .map_or(0, |d| {
                                d.children().filter(|n| n.has_tag_name("Unknown")).count()
                            }),
                        event_indicators: Self::fmi2_event_indicators(&root, fmi_version),
                    },
                    FmiVersion::V3 => ModelStructure {
                        present: true,
                        has_initial_unknowns: count("InitialUnknown") > 0,
                        continuous_states: count("ContinuousStateDerivative"),
                        event_indicators: count("EventIndicator"),
                    },
                }
            }
        };

        Ok(Self {
            fmi_version,
            fmi_version_text: version_text,
            model_name,
            guid,
            co_simulation,
            model_exchange,
            scheduled_execution,
            variables,
            model_structure,
        })
    }

    fn fmi2_event_indicators(root: &roxmltree::Node<'_, '_>, version: FmiVersion) -> usize {
        match version {
            FmiVersion::V2 => root
                .attribute("numberOfEventIndicators")
                .and_then(|n| n.trim().parse().ok())
                .unwrap_or(0),
            FmiVersion::V3 => 0,
        }
    }

    /// The variables of value type Clock (FMI 3.0), which the runtime does not support.
    pub fn clocks(&self) -> Vec<&str> {
        self.variables
            .iter()
            .filter(|v| v.type_name == "Clock")
            .map(|v| v.name.as_str())
            .collect()
    }

    /// The variable called `name`, or whose FMI 3.0 alias is `name`.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name).or_else(|| {
            self.variables
                .iter()
                .find(|v| v.aliases.iter().any(|a| a == name))
        })
    }

    /// Up to `n` variable names nearest to `name` by edit distance (ties by name), for
    /// "did you mean" messages.
    pub fn near_names(&self, name: &str, n: usize) -> Vec<String> {
        let lower = name.to_lowercase();
        let mut scored: Vec<(usize, &str)> = self
            .variables
            .iter()
            .map(|v| {
                let d = strsim::levenshtein(&lower, &v.name.to_lowercase());
                // A name that contains the wanted one (or vice versa) is near whatever its length.
                let d = if v.name.to_lowercase().contains(&lower)
                    || lower.contains(&v.name.to_lowercase())
                {
                    d.min(2)
                } else {
                    d
                };
                (d, v.name.as_str())
            })
            .collect();
        scored.sort();
        scored
            .into_iter()
            .take(n)
            .map(|(_, s)| s.to_owned())
            .collect()
    }

    /// What interfaces the FMU offers, for messages ("ModelExchange", "CoSimulation", …).
    pub fn interfaces_text(&self) -> String {
        let mut v = Vec::new();
        if self.co_simulation.is_some() {
            v.push("CoSimulation");
        }
        if self.model_exchange.is_some() {
            v.push("ModelExchange");
        }
        if self.scheduled_execution.is_some() {
            v.push("ScheduledExecution");
        }
        if v.is_empty() {
            "no interface".to_owned()
        } else {
            format!("{} only", v.join(" and "))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}">
  <CoSimulation modelIdentifier="m"/>
  <TypeDefinitions><SimpleType name="Speed"><Real unit="m/s"/></SimpleType></TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="vehicle_speed" valueReference="1" causality="output"><Real declaredType="Speed"/></ScalarVariable>
    <ScalarVariable name="gear" valueReference="2" causality="output"><Integer/></ScalarVariable>
    <ScalarVariable name="mass" valueReference="3" causality="parameter" variability="fixed"><Real unit="kg" start="1500"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;

    #[test]
    fn reads_variables_units_through_declared_types() {
        let md = ModelDescription::parse(XML, Path::new("x.fmu")).unwrap();
        assert_eq!(md.fmi_version, FmiVersion::V2);
        assert_eq!(md.guid, "{g}");
        let v = md.variable("vehicle_speed").unwrap();
        assert_eq!(v.unit.as_deref(), Some("m/s"));
        assert_eq!(v.variability, Variability::Continuous);
        assert_eq!(md.variable("gear").unwrap().var_type, VarType::Integer);
        assert_eq!(md.variable("mass").unwrap().start.as_deref(), Some("1500"));
        assert_eq!(md.near_names("vehicle_sped", 1), vec!["vehicle_speed"]);
    }

    #[test]
    fn malformed_xml_reports_line_and_column() {
        let err = ModelDescription::parse("<a>\n  <b></a>", Path::new("bad.fmu")).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("bad.fmu") && msg.contains("line 2"), "{msg}");
    }

    #[test]
    fn fmi1_is_unsupported() {
        let err = ModelDescription::parse(
            r#"<fmiModelDescription fmiVersion="1.0" modelName="m" guid="g"/>"#,
            Path::new("old.fmu"),
        )
        .unwrap_err();
        assert!(
            err.to_string().contains("\"1.0\" is not supported"),
            "{err}"
        );
    }
}
