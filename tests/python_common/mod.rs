//! What the Python tests share: the interpreter they run (`MARCOPOLO_PYTHON`,
//! default `python3`) and what a test does on a machine without the
//! package: it says it skipped, or fails when MARCOPOLO_REQUIRE_PYTHON=1
//! (set by CI). Not a runner: each test starts its own processes.
#![allow(dead_code)]

use std::process::Command;

/// The interpreter: `MARCOPOLO_PYTHON`, else `python3`.
pub fn python() -> String {
    std::env::var("MARCOPOLO_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// Ok when `python` imports every module of `modules` ("a, b, c"); else
/// why not, with the command that installs them.
pub fn imports(python: &str, modules: &str) -> Result<(), String> {
    let out = Command::new(python)
        .args(["-c", &format!("import {modules}")])
        .output()
        .map_err(|e| format!("{python}: {e}"))?;
    if out.status.success() {
        return Ok(());
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    let last = stderr.lines().last().unwrap_or_default();
    Err(format!(
        "{python} cannot import {modules} ({last}); \
         python3 -m pip install \"./clients/python[test]\""
    ))
}

/// Whether the test goes on: true when `ready` is Ok; else it prints
/// `SKIPPED: why` and returns false, or panics under MARCOPOLO_REQUIRE_PYTHON=1.
pub fn ready_or_skipped(ready: Result<(), String>) -> bool {
    let Err(why) = ready else { return true };
    if std::env::var("MARCOPOLO_REQUIRE_PYTHON").as_deref() == Ok("1") {
        panic!("MARCOPOLO_REQUIRE_PYTHON=1 but {why}");
    }
    eprintln!("SKIPPED: {why}; set MARCOPOLO_REQUIRE_PYTHON=1 to make this a failure");
    false
}
