//! Drives the pure model over a speed trace with the harness's speed-following driver and prints
//! fuel economy and trace-following figures.
//!
//!   cargo run --release -p vdpt --example drive_cycle -- data/cycles/udds.csv [--vehicle DIR] [--samples OUT.csv]

use std::io::Write;
use std::path::PathBuf;
use vdpt::cycle::{DriverParams, SpeedTrace, drive};
use vdpt::{Parameters, VehicleData, VehicleModel};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let mut trace_path = None;
    let mut vehicle = vdpt::bundled_vehicle_dir();
    let mut samples_out: Option<PathBuf> = None;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--vehicle" => vehicle = PathBuf::from(args.next().ok_or("--vehicle needs a folder")?),
            "--samples" => {
                samples_out = Some(PathBuf::from(args.next().ok_or("--samples needs a file")?))
            }
            _ => trace_path = Some(PathBuf::from(a)),
        }
    }
    let trace_path =
        trace_path.ok_or("usage: drive_cycle TRACE.csv [--vehicle DIR] [--samples OUT.csv]")?;
    let trace = SpeedTrace::read_csv(&trace_path)?;
    let data = VehicleData::load(&vehicle)?;
    let mut params = Parameters::defaults(&data);
    params.initial_speed_m_per_s = trace.speed(trace.start_s());
    let mut model = VehicleModel::new(data, params)?;
    let r = drive(&mut model, &trace, &DriverParams::default());
    println!("trace            {}", trace_path.display());
    println!("duration         {:.1} s", r.duration_s);
    println!(
        "distance         {:.1} m (trace {:.1} m)",
        r.distance_m,
        trace.distance_m()
    );
    println!("fuel             {:.2} g  {:.4} L", r.fuel_g, r.fuel_l);
    println!("consumption      {:.3} L/100km", r.l_per_100km);
    println!("fuel economy     {:.2} mpg", r.mpg);
    println!(
        "speed error      max {:.3} m/s  rms {:.4} m/s",
        r.max_speed_error_m_per_s, r.rms_speed_error_m_per_s
    );
    println!(
        "outside EPA tol. {:.2} s (±2 mph, ±1 s)",
        r.time_outside_tolerance_s
    );
    println!("shifts           {}", r.shifts);
    if let Some(p) = samples_out {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&p)?);
        writeln!(
            f,
            "time_s,speed_m_per_s,fuel_rate_g_per_s,fuel_mass_g,gear,engine_speed_rpm,engine_torque_n_m"
        )?;
        for s in &r.samples {
            writeln!(
                f,
                "{},{:.4},{:.5},{:.3},{},{:.1},{:.2}",
                s.time_s,
                s.speed_m_per_s,
                s.fuel_rate_g_per_s,
                s.fuel_mass_g,
                s.gear,
                s.engine_speed_rpm,
                s.engine_torque_n_m
            )?;
        }
    }
    Ok(())
}
