//! What the command-line tests share: running the `marcopolo` binary and
//! finding the bundled scenarios.
#![allow(dead_code)]

use std::process::{Command, Output};

/// Runs `marcopolo ARGS` to completion.
pub fn marcopolo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_marcopolo"))
        .args(args)
        .output()
        .expect("binary runs")
}

/// Runs `marcopolo ARGS` and requires success, showing its stderr otherwise.
pub fn marcopolo_ok(args: &[&str]) -> Output {
    let out = marcopolo(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The path of a bundled scenario, e.g. `figure2.toml`.
pub fn scenario_path(name: &str) -> String {
    format!("{}/scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}
