//! `multicruise fmu info`: a plain-text listing of an FMU: its interfaces (Co-Simulation, Model
//! Exchange, Scheduled Execution offered or not, and what the runtime will run), platforms, and
//! every variable with causality, variability, type, unit, start value, aliases and
//! description.

use std::fmt::Write;

use crate::fmu::FmuArchive;

/// The listing of `archive`.
pub fn render(archive: &FmuArchive) -> String {
    let md = &archive.description;
    let mut s = String::new();
    let _ = writeln!(s, "file:        {}", archive.path.display());
    let _ = writeln!(s, "FMI version: {}", md.fmi_version_text);
    let _ = writeln!(s, "model name:  {}", md.model_name);
    let _ = writeln!(s, "GUID:        {}", md.guid);
    let iface = |i: &Option<crate::fmu::description::Interface>| {
        i.as_ref().map_or("-".to_owned(), |i| {
            format!("modelIdentifier {}", i.model_identifier)
        })
    };
    let _ = writeln!(s, "CoSimulation:       {}", iface(&md.co_simulation));
    let _ = writeln!(s, "ModelExchange:      {}", iface(&md.model_exchange));
    let _ = writeln!(s, "ScheduledExecution: {}", iface(&md.scheduled_execution));
    if md.model_exchange.is_some() {
        let _ = writeln!(
            s,
            "continuous states: {}, event indicators: {}",
            md.model_structure.continuous_states, md.model_structure.event_indicators
        );
    }
    let _ = writeln!(
        s,
        "runs as:     {}",
        match archive.runnable_interface() {
            Ok(i) => format!(
                "FMI {} {} ({})",
                md.fmi_version_text,
                i.kind.as_str(),
                i.model_identifier
            ),
            Err(e) => format!("not runnable: {e}"),
        }
    );
    let platforms = archive.platforms();
    let _ = writeln!(
        s,
        "platforms:   {}",
        if platforms.is_empty() {
            "none".to_owned()
        } else {
            platforms.join(", ")
        }
    );
    let _ = writeln!(s, "variables:   {}", md.variables.len());
    let rows: Vec<[String; 9]> = md
        .variables
        .iter()
        .map(|v| {
            [
                v.name.clone(),
                v.value_reference.to_string(),
                v.causality.as_str().to_owned(),
                v.variability.as_str().to_owned(),
                v.type_name.clone(),
                v.unit.clone().unwrap_or_else(|| "-".into()),
                v.start.clone().unwrap_or_else(|| "-".into()),
                if v.aliases.is_empty() {
                    "-".into()
                } else {
                    v.aliases.join(", ")
                },
                v.description.clone().unwrap_or_else(|| "-".into()),
            ]
        })
        .collect();
    let head = [
        "name",
        "vr",
        "causality",
        "variability",
        "type",
        "unit",
        "start",
        "aliases",
        "description",
    ];
    let mut width = head.map(str::len);
    for r in &rows {
        for (w, c) in width.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let line = |cells: &[&str]| {
        let mut l = String::from(" ");
        for (c, w) in cells.iter().zip(width) {
            let _ = write!(l, " {c:<w$}");
        }
        l.trim_end().to_owned()
    };
    let _ = writeln!(s, "{}", line(&head));
    for r in &rows {
        let cells: Vec<&str> = r.iter().map(String::as_str).collect();
        let _ = writeln!(s, "{}", line(&cells));
    }
    s
}
