//! One-line error reports for the binaries of both crates.

/// `e` and its causes as one line, `outer: cause: …`, leaving out a cause whose text the message
/// before it already ends with (errors that print their `source` in their own message).
pub fn error_chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut line = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !line.ends_with(&text) {
            line.push_str(": ");
            line.push_str(&text);
        }
        cause = c.source();
    }
    line
}

#[cfg(test)]
mod tests {
    use super::error_chain;

    #[derive(Debug, thiserror::Error)]
    #[error("{path}: {source}")]
    struct WithSource {
        path: String,
        source: std::io::Error,
    }

    #[derive(Debug, thiserror::Error)]
    #[error("export failed")]
    struct Outer(#[source] WithSource);

    #[test]
    fn a_cause_already_printed_by_its_parent_is_not_repeated() {
        let e = Outer(WithSource {
            path: "README.md".into(),
            source: std::io::Error::other("exists and is not a bundle"),
        });
        assert_eq!(
            error_chain(&e),
            "export failed: README.md: exists and is not a bundle"
        );
    }
}
