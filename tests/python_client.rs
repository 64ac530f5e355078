//! The Python package (`clients/python`, `marcopolo`) by its own pytest
//! suite, `clients/python/tests`, run with this build's binary as
//! `MARCOPOLO_BIN`: the suite starts its servers (`marcopolo serve` on
//! loopback, port 0) and stops them. The interpreter is `MARCOPOLO_PYTHON`
//! (default `python3`), with the package installed
//! (`python3 -m pip install "./clients/python[test]"`). Without it this test
//! says it skipped; MARCOPOLO_REQUIRE_PYTHON=1 (set by CI) makes that a
//! failure. A suite that hangs is interrupted after [`SUITE_LIMIT`] (SIGINT,
//! so that its fixtures still stop their servers) and fails with what it
//! printed so far.

mod python_common;

use python_common::{imports, python, ready_or_skipped};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The most the whole suite may take (it takes about a minute).
const SUITE_LIMIT: Duration = Duration::from_secs(900);

/// What the suite imports: the package and its `[test]` extra (with `[env]`).
const MODULES: &str =
    "marcopolo, numpy, pytest, trustme, prometheus_client, matplotlib, gymnasium, pettingzoo";

#[test]
fn python_package_passes_its_pytest_suite() {
    let python = python();
    if !ready_or_skipped(imports(&python, MODULES)) {
        return;
    }
    // Output to a file, not a pipe: nothing blocks however much it prints.
    let log = tempfile::NamedTempFile::new().unwrap();
    let mut child = Command::new(&python)
        // -rs: each skip's reason in the summary; no cache dir in the tree.
        .args(["-m", "pytest", "clients/python/tests", "-q", "-rs"])
        .args(["-p", "no:cacheprovider"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("MARCOPOLO_BIN", env!("CARGO_BIN_EXE_marcopolo"))
        .env("MPLBACKEND", "Agg")
        .stdout(Stdio::from(log.reopen().unwrap()))
        .stderr(Stdio::from(log.reopen().unwrap()))
        .spawn()
        .unwrap();
    let started = Instant::now();
    let (status, timed_out) = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break (status, false);
        }
        if started.elapsed() > SUITE_LIMIT {
            // SIGINT: pytest stops and runs its fixtures' teardown.
            unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
            let grace = Instant::now();
            while child.try_wait().unwrap().is_none() && grace.elapsed() < Duration::from_secs(20) {
                std::thread::sleep(Duration::from_millis(100));
            }
            let _ = child.kill();
            break (child.wait().unwrap(), true);
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let text = std::fs::read_to_string(log.path()).unwrap_or_default();
    eprintln!("{text}");
    assert!(
        !timed_out,
        "pytest took over {SUITE_LIMIT:?} and was stopped:\n{text}"
    );
    assert!(status.success(), "pytest failed:\n{text}");
    assert!(text.contains(" passed"), "pytest ran no test:\n{text}");
}
