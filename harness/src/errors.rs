//! Errors as one line of text, for summaries, results and the command line's single message.
//!
//! The function lives in the FMU runtime (the lowest crate that needs it, for its own
//! messages); the harness uses that one implementation.

pub use fmu_runtime::error_chain;

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("outer")]
    struct Outer(#[source] std::io::Error);

    #[test]
    fn sources_are_joined_once_on_one_line() {
        let e = Outer(std::io::Error::other("inner\nline"));
        assert_eq!(error_chain(&e), "outer: inner line");
    }
}
