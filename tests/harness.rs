//! The behaviour harness (`scripts/harness/harness.py`) against the golden
//! record in `tests/harness/golden`: this build's `sim` summaries and
//! traces (by digest), the env's observation hash, the bad-request corpus
//! and the Prometheus samples must be those the golden record holds. A
//! change that means to alter behaviour records a new golden record
//! (`harness.py record --golden NAME`) and says what changed.
//!
//! The env, corpus and metrics parts need the Python package
//! (`python3 -m pip install "./clients/python[test]"`); without it this test
//! says it skipped, and MARCOPOLO_REQUIRE_PYTHON=1 (set by CI) makes that a
//! failure.

use std::process::Command;

const MODULES: &str = "marcopolo, numpy, grpc, gymnasium, pettingzoo";

fn python() -> String {
    std::env::var("MARCOPOLO_PYTHON").unwrap_or_else(|_| "python3".into())
}

#[test]
fn this_build_behaves_as_the_golden_record() {
    let python = python();
    let ready = Command::new(&python)
        .args(["-c", &format!("import {MODULES}")])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ready {
        let why = format!("{python} cannot import {MODULES}");
        if std::env::var("MARCOPOLO_REQUIRE_PYTHON").as_deref() == Ok("1") {
            panic!("MARCOPOLO_REQUIRE_PYTHON=1 but {why}");
        }
        eprintln!("SKIPPED: {why}; set MARCOPOLO_REQUIRE_PYTHON=1 to make this a failure");
        return;
    }
    let root = env!("CARGO_MANIFEST_DIR");
    let out = Command::new(&python)
        .arg(format!("{root}/scripts/harness/harness.py"))
        .args(["check", "--bin", env!("CARGO_BIN_EXE_marcopolo")])
        .args(["--golden", &format!("{root}/tests/harness/golden")])
        .output()
        .expect("harness.py runs");
    assert!(
        out.status.success(),
        "this build differs from the golden record:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_harness_names_a_difference() {
    let root = env!("CARGO_MANIFEST_DIR");
    let golden = std::path::Path::new(root).join("tests/harness/golden");
    let copy = tempfile::tempdir().unwrap();
    let digest = std::fs::read_to_string(golden.join("digest.json")).unwrap();
    let name = "sim/figure2/1.summary.json";
    let mut changed: serde_json::Value = serde_json::from_str(&digest).unwrap();
    changed[name] = "0".repeat(64).into();
    std::fs::write(copy.path().join("digest.json"), changed.to_string()).unwrap();
    let out = Command::new(python())
        .arg(format!("{root}/scripts/harness/harness.py"))
        .arg("compare")
        .args([golden.as_os_str(), copy.path().as_os_str()])
        .output()
        .expect("harness.py runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains(&format!("{name}: differs")), "{stdout}");
    assert_eq!(stdout.lines().count(), 1, "only that file: {stdout}");
}
