//! Output that fails cleanly: writes to standard output report a failure (a full disk, a
//! closed file) as an error instead of panicking like `println!`, and error chains are printed
//! without repeating a cause.

/// `println!` that returns `Err` from the enclosing function when standard output fails.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*).map_err(crate::output::stdout_failed)?
    }};
}

/// `print!` that returns `Err` from the enclosing function when standard output fails.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*).map_err(crate::output::stdout_failed)?
    }};
}

/// The error of a failed write to standard output.
pub fn stdout_failed(error: std::io::Error) -> anyhow::Error {
    anyhow::anyhow!("cannot write to standard output: {error}")
}

/// Flushes standard output, reporting a failure.
pub fn flush_stdout() -> anyhow::Result<()> {
    use std::io::Write as _;
    std::io::stdout().lock().flush().map_err(stdout_failed)
}

/// An error and its causes joined by ": ", leaving out a cause whose text the message before
/// it already holds (errors that print their source, like `"{path}: {source}"`).
pub fn error_chain_text(error: &anyhow::Error) -> String {
    let mut text = String::new();
    let mut previous = String::new();
    for cause in error.chain() {
        let message = cause.to_string();
        if message.is_empty() || previous.contains(&message) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&message);
        previous = message;
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cause_is_printed_once() {
        let io = std::io::Error::other("Is a directory (os error 21)");
        #[derive(Debug, thiserror::Error)]
        #[error("out/x: {source}")]
        struct Named {
            source: std::io::Error,
        }
        let error = anyhow::Error::new(Named { source: io }).context("cannot read the file");
        assert_eq!(
            error_chain_text(&error),
            "cannot read the file: out/x: Is a directory (os error 21)"
        );
        let plain = anyhow::anyhow!("root").context("outer");
        assert_eq!(error_chain_text(&plain), "outer: root");
    }
}
