//! Regenerates a vehicle folder's engine fuel map and motoring curve from its
//! `[engine_map_construction]` (Willans line over mean effective pressures).
//!
//!   cargo run -p vdpt --example build_engine_map -- fmus/vdpt/vehicles/sedan
//!   cargo run -p vdpt --example build_engine_map -- fmus/vdpt/vehicles/suv "3.5 L 2GR-FKS-class V6"
//!
//! The optional second argument names the engine in the tables' headers (the library's header
//! names the sedan's engine; the library is left unchanged so that the sedan's binary — and hence
//! its FMU — stays byte-identical).

use std::path::PathBuf;
use vdpt::csv_table::CsvTable;
use vdpt::engine_map_construction::{EngineFacts, brake_efficiency, fuel_map_csv, motoring_csv};
use vdpt::table::Curve;
use vdpt::vehicle_data::read_spec;

/// The engine named by the library's table headers.
const LIBRARY_ENGINE_LABEL: &str = "2.5 L A25A-FKS-class engine";

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .ok_or("usage: build_engine_map <vehicle folder>")?,
    );
    let label = std::env::args().nth(2);
    let relabel = |text: String| match &label {
        Some(l) => text.replacen(LIBRARY_ENGINE_LABEL, &format!("{l} engine"), 1),
        None => text,
    };
    let spec = read_spec(&dir)?;
    let c = spec
        .engine_map_construction
        .as_ref()
        .ok_or("vehicle.toml has no [engine_map_construction]")?;
    let fl_path = dir.join(&spec.tables.full_load);
    let fl = CsvTable::read(&fl_path)?;
    let full_load = Curve::new(
        fl.column("speed_rpm", &fl_path)?.to_vec(),
        fl.column("full_load_torque_n_m", &fl_path)?.to_vec(),
    )?;
    let facts = EngineFacts {
        displacement_l: spec.engine.displacement_l,
        max_speed_rpm: spec.engine.max_speed_rpm,
        fuel_lhv_j_per_g: spec.engine.fuel_lhv_j_per_g,
        full_load: &full_load,
    };
    std::fs::write(
        dir.join(&spec.tables.fuel_map),
        relabel(fuel_map_csv(c, &facts)),
    )?;
    std::fs::write(
        dir.join(&spec.tables.motoring),
        relabel(motoring_csv(c, &facts)),
    )?;
    // Peak brake efficiency over the full-load-limited map, for the README.
    let mut best = (0.0, 0.0, 0.0);
    for n in (1000..=6000).step_by(100) {
        let n = n as f64;
        let tmax = full_load.eval(n);
        for t in (10..=tmax.floor() as i64).step_by(5) {
            let t = t as f64;
            {
                let e = brake_efficiency(c, &facts, n, t);
                if e > best.0 {
                    best = (e, n, t);
                }
            }
        }
    }
    println!(
        "wrote {} and {}; peak brake efficiency {:.1} % at {} rpm, {} N.m",
        spec.tables.fuel_map,
        spec.tables.motoring,
        best.0 * 100.0,
        best.1,
        best.2
    );
    Ok(())
}
