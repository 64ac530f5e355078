//! The Python client (clients/python, grpcio with stubs generated from proto/)
//! against a server this test starts on loopback. Skips, saying so, without
//! grpcio; MARCOPOLO_REQUIRE_PYTHON=1 (set by CI) makes that a failure.

use marcopolo::service::ServiceConfig;
use prost::Message;
use service_common::{good, start};
use std::process::Command;

mod service_common;

fn python_ready() -> Result<(), String> {
    let out = Command::new("python3")
        .args(["-c", "import grpc, grpc_tools"])
        .output()
        .map_err(|e| format!("python3: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err("grpcio / grpcio-tools are not installed (pip install -r clients/python/requirements.txt)".into())
    }
}

#[test]
fn python_client_computes_fields_and_plans_a_path() {
    if let Err(why) = python_ready() {
        if std::env::var("MARCOPOLO_REQUIRE_PYTHON").as_deref() == Ok("1") {
            panic!("MARCOPOLO_REQUIRE_PYTHON=1 but {why}");
        }
        eprintln!("SKIPPED: {why}; set MARCOPOLO_REQUIRE_PYTHON=1 to make this a failure");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let snapshot = dir.path().join("world.binpb");
    std::fs::write(&snapshot, good().encode_to_vec()).unwrap();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let server = runtime.block_on(start(ServiceConfig::default()));
    let addr = server.addr;
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/clients/python/marcopolo_client.py"
    );
    let out = Command::new("python3")
        .args([
            script,
            "--addr",
            &addr.to_string(),
            "--snapshot",
            snapshot.to_str().unwrap(),
            "--sensor",
            "0",
            "--to",
            "180,140",
        ])
        .output()
        .unwrap();
    runtime.block_on(server.stop());
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains("P_S^k = 0.") && text.contains("gain shape [10, 75, 100]"),
        "{text}"
    );
    assert!(
        text.contains("path of ") && text.contains("(181.0,141.0)"),
        "{text}"
    );
}
