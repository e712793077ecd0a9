//! `multicruise cycle`: a speed trace through the vehicle FMU.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::args::FmuArgs;
use super::{CliError, progress};
use crate::cycle::{CycleParams, SpeedTrace, run_cycle};
use crate::fmu::{self, ModelStart, Signal};

#[derive(Debug, Args)]
pub struct CycleArgs {
    /// Speed trace CSV with header `time_s,speed_mps` (s, m/s), e.g. data/cycles/udds.csv.
    #[arg(long, value_name = "T.csv")]
    pub trace: PathBuf,
    #[command(flatten)]
    pub fmu: FmuArgs,
    /// Output folder (created): summary.json and trace.csv.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Runs `multicruise cycle`.
pub fn run(args: CycleArgs) -> Result<ExitCode, CliError> {
    let trace = SpeedTrace::read(&args.trace)?;
    let path = args.fmu.fmu_path()?;
    let mapping = args.fmu.mapping()?;
    let start = ModelStart {
        start_time_s: trace.start_s(),
        parameter_signals: vec![(Signal::InitialSpeed, trace.speed(trace.start_s()))],
    };
    let mut model = fmu::open(&path, &mapping, args.fmu.backend, &start)?;
    let params = CycleParams::default();
    let duration_s = trace.end_s() - trace.start_s();
    let name = args
        .trace
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let bar = progress::permille("cycle", name);
    let result = run_cycle(&mut model, &trace, &params, &mut |t| {
        progress::set_fraction(&bar, t - trace.start_s(), duration_s)
    });
    progress::finish(bar);
    let run = result?;
    run.write(&args.out)?;
    let s = &run.summary;
    println!(
        "{}: {:.2} mpg ({:.2} L/100 km), {:.1} g fuel over {:.0} m; speed error max {:.3} m/s, \
         rms {:.3} m/s, {:.2} s outside the EPA band; backend {} → {}",
        args.trace.display(),
        s.mpg,
        s.l_per_100km,
        s.fuel_g,
        s.distance_m,
        s.max_speed_error_mps,
        s.rms_speed_error_mps,
        s.time_outside_tolerance_s,
        s.backend.as_str(),
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
