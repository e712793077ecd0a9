//! The `multicruise` binary: the command layer does everything (parse, run, print an error once).

fn main() -> std::process::ExitCode {
    multicruise::commands::main()
}
