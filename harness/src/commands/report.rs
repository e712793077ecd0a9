//! `multicruise report`: the self-contained validation report of a suite folder.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::CliError;
use crate::report::{ReportParams, write_report};

/// Command-line arguments of `multicruise report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Suite output folder: DIR/runs/<map>_<traffic>_<protocol>_s<seed>/summary.json (+ run.mcap),
    /// optionally DIR/results.json.
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// The paper's figures (JSON as data/paper_results.json). Default: the built-in copy.
    #[arg(long, value_name = "P.json")]
    pub paper: Option<PathBuf>,
    /// Output file. Default: DIR/report.html.
    #[arg(long, value_name = "FILE.html")]
    pub out: Option<PathBuf>,
    /// Sample rate of the simple scenario's plotted curves [Hz] (the MCAP has 100 Hz).
    #[arg(long, default_value_t = ReportParams::default().sample_rate_hz, value_name = "HZ")]
    pub plot_rate_hz: f64,
}

/// Runs `multicruise report`.
pub fn run(args: ReportArgs) -> Result<ExitCode, CliError> {
    let params = ReportParams {
        sample_rate_hz: args.plot_rate_hz,
        ..ReportParams::default()
    };
    let done = write_report(&args.dir, args.paper.as_deref(), args.out, &params)?;
    println!(
        "report of {} runs ({} failed) written to {}",
        done.runs,
        done.failed_runs,
        done.file.display()
    );
    Ok(ExitCode::SUCCESS)
}
