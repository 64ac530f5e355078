//! The prepared GPU run, end to end on whatever adapter this machine has
//! (lavapipe in CI): `scripts/gpu-run.sh --prepare` builds the stripped binary
//! and downloads the Vulkan loader into a kit, then `scripts/gpu-run.sh OUT
//! --quick` runs from that kit alone and writes every result under OUT.
//!
//! It builds a whole release binary and needs apt, the network and an
//! adapter, so it runs when `MARCOPOLO_REQUIRE_GPU_RUN=1` (CI sets it) and
//! says it skipped otherwise.

use std::path::Path;
use std::process::Command;

fn skip_or_fail(why: &str) {
    if std::env::var("MARCOPOLO_REQUIRE_GPU_RUN").as_deref() == Ok("1") {
        panic!("MARCOPOLO_REQUIRE_GPU_RUN=1 but {why}");
    }
    eprintln!("SKIPPED: {why}; set MARCOPOLO_REQUIRE_GPU_RUN=1 to run the prepared GPU run");
}

fn json_lines(path: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{}: {e}: {l}", path.display())))
        .collect()
}

#[test]
fn the_prepared_gpu_run_works_from_its_kit_alone() {
    if std::env::var("MARCOPOLO_REQUIRE_GPU_RUN").as_deref() != Ok("1") {
        skip_or_fail("the prepared run builds a release binary and downloads a package");
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let script = root.join("scripts/gpu-run.sh");
    let dir = tempfile::tempdir().unwrap();
    let kit = dir.path().join("kit");
    let prepare = Command::new("bash")
        .arg(&script)
        .arg("--prepare")
        .env("MARCOPOLO_GPU_KIT", &kit)
        .output()
        .expect("bash runs");
    assert!(
        prepare.status.success(),
        "--prepare failed:\n{}{}",
        String::from_utf8_lossy(&prepare.stdout),
        String::from_utf8_lossy(&prepare.stderr)
    );
    let binary = std::fs::metadata(kit.join("marcopolo")).unwrap().len();
    assert!(binary < 64 << 20, "the kit's binary is {binary} bytes");

    // The run sees only the kit: no cargo, no target dir on its PATH.
    let out = dir.path().join("out");
    let run = Command::new("bash")
        .arg(&script)
        .arg(&out)
        .arg("--quick")
        .env("MARCOPOLO_GPU_KIT", &kit)
        .env("PATH", "/usr/bin:/bin")
        .output()
        .expect("bash runs");
    let log = std::fs::read_to_string(out.join("run.log")).unwrap_or_default();
    assert!(
        run.status.success(),
        "the run failed:\n{}{}\n{log}",
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(log.contains("loader: "), "{log}");

    let adapters = json_lines(&out.join("adapters.json"));
    assert!(
        adapters[0]["chosen"]["name"].is_string(),
        "{:?}",
        adapters[0]
    );
    let rows = json_lines(&out.join("bench-fields.jsonl"));
    let gpu_rows: Vec<_> = rows.iter().filter(|r| r["backend"] == "gpu").collect();
    assert_eq!(
        gpu_rows.len(),
        rows.len() / 2,
        "a GPU row beside every CPU row"
    );
    for r in &gpu_rows {
        let kernels = r["gpu"]["kernels"].as_array().expect("the cost model");
        assert!(kernels.iter().any(|k| k["name"] == "gain"), "{r}");
    }
    let parity = json_lines(&out.join("parity.json"));
    assert_eq!(parity[0]["ok"], true, "{}", parity[0]);
    let load = json_lines(&out.join("load.json"));
    assert!(
        load.iter()
            .all(|r| r["errors"] == 0 && r["ok"].as_u64() > Some(0)),
        "{load:?}"
    );
}
