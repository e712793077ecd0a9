//! The `multicruise` binary: parses the command line, runs it, prints an error once.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = multicruise::cli::Cli::parse();
    match multicruise::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("multicruise: error: {}", multicruise::cli::error_chain(&e));
            ExitCode::FAILURE
        }
    }
}
