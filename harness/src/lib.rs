//! `multicruise`: the MultiCruise vehicle-in-the-loop co-simulation harness.
//!
//! Libraries, bottom up (ARCHITECTURE.md has the map and the data flow of one run):
//! - [`fmu`]: the FMU runtime (archive checks, model description, variable mapping, the
//!   `native` and `fmpy` backends behind one `VehicleModel` trait, the pedal driver);
//! - [`stats`]: every figure computed from results (relative fuel, spread, KE correction,
//!   unit conversions), one home each;
//! - [`sim`]: the co-simulation master over FMU, planner and traffic, and its MCAP channels;
//!   [`recorder`]: the MCAP writer;
//! - [`scenario`]: one run (`run`) with its `summary.json`; [`cycle`]: a drive cycle;
//!   [`calibrate`]: the planner's fuel table of an FMU;
//! - [`suite`]: many runs in child processes and `results.json`; [`report`]: the HTML
//!   report; [`regress`]: the fuel-regression gate;
//! - [`lead_amplitude`]: the unsteady lead's amplitude of a sweep; [`traffic_window`]: the
//!   `--traffic-window` option;
//! - [`info`], [`check`]: `fmu info` and `fmu check`; [`errors`]: errors as one line.
//!
//! On top, imported by nothing: [`commands`], the command line (every argument struct, progress
//! display, the single error message and the exit status); the binary is `commands::main`.

pub mod calibrate;
pub mod check;
pub mod commands;
pub mod cycle;
pub mod digest;
pub mod errors;
pub mod fmu;
pub mod info;
pub mod lead_amplitude;
pub mod recorder;
pub mod regress;
pub mod report;
pub mod scenario;
pub mod sim;
pub mod stats;
pub mod suite;
pub mod supervise;
pub mod traffic_window;
