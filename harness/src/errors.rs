//! Errors as one line of text, for summaries, results and the command line's single message.

/// `e` and its sources on one line, each once.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        let m = c.to_string();
        if !s.contains(&m) {
            s.push_str(": ");
            s.push_str(&m);
        }
        cur = c.source();
    }
    s.replace('\n', " ")
}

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
