//! Naming why a worker ended without writing its summary.

use super::beacon::Phase;
use super::signals;
use super::worker::{STOP_GRACE, WorkerEnd};

/// Status and error text for a worker that ended without a summary.
pub fn describe(
    end: &WorkerEnd,
    at: Option<(Phase, f64)>,
    timeout_s: Option<f64>,
) -> (&'static str, String) {
    let fmu_phase = matches!(
        at,
        Some((
            Phase::Instantiate | Phase::Exchange | Phase::DoStep | Phase::Terminate,
            _
        ))
    );
    let place = match at {
        Some((Phase::Setup, _)) => format!(" {}", Phase::Setup.describe()),
        Some((p, t)) => format!(" {} at t = {t:.2} s", p.describe()),
        None => " before it started".to_owned(),
    };
    if end.timed_out {
        let limit = timeout_s.unwrap_or(0.0);
        let what = if fmu_phase { "FMU hung" } else { "run hung" };
        return (
            "failed",
            format!(
                "{what}: no result within the time limit of {limit} s (--timeout-s); \
                 killed{place}"
            ),
        );
    }
    if let Some(sig) = end.interrupted {
        let how = if end.killed {
            format!(
                "; the worker did not stop within {:.0} s and was killed{place}",
                STOP_GRACE.as_secs_f64()
            )
        } else {
            format!("; the worker ended{place}")
        };
        return (
            crate::scenario::STATUS_INTERRUPTED,
            format!("interrupted by {}{how}", signals::name(sig)),
        );
    }
    let who = if fmu_phase { "FMU" } else { "the run" };
    match (end.signal(), end.status.code()) {
        (Some(sig), _) => (
            "failed",
            format!("{who} crashed: {}{place}", signals::describe(sig)),
        ),
        (None, Some(code)) => (
            "failed",
            format!("{who} ended the process with exit code {code}{place} without writing results"),
        ),
        _ => (
            "failed",
            format!("{who} ended{place} without writing results"),
        ),
    }
}
