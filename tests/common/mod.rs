//! Helpers shared by the end-to-end tests of the `sain` binary.

use std::process::{Command, Output};

/// Runs the `sain` binary with `args`.
pub fn sain(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sain"))
        .args(args)
        .output()
        .expect("run sain")
}

/// Standard output and standard error of a run, concatenated.
pub fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}
