//! Several servers: `batch --server A,B` spreads its calls over both, and
//! when one stops half-way the batch completes on the other, with the
//! in-process batch's results; the calls that met the stopped server were
//! retried, not failed.

use marcopolo::service::ServiceConfig;
use service_common::secure::{sample, scrape};
use service_common::{start_with_metrics, FIGURE2};
use std::time::{Duration, Instant};

mod service_common;

/// Calls that `metrics` (a scrape) counts as answered OK, all methods.
fn ok_calls(metrics: &str) -> f64 {
    ["ComputeFields", "PlanPath", "Deploy"]
        .iter()
        .filter_map(|m| {
            sample(
                metrics,
                &format!(r#"marcopolo_requests_total{{code="OK",method="{m}"}}"#),
            )
        })
        .sum()
}

const RUNS: usize = 12;

fn batch_command(out: &std::path::Path) -> std::process::Command {
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"));
    command
        .args([
            "batch",
            FIGURE2,
            "--runs",
            &RUNS.to_string(),
            "--jobs",
            "2",
            "--out",
        ])
        .arg(out);
    command
}

fn lines(path: &std::path::Path) -> usize {
    std::fs::read_to_string(path)
        .map(|t| t.lines().count())
        .unwrap_or(0)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_batch_over_two_servers_survives_one_stopping_half_way() {
    let a = start_with_metrics(ServiceConfig::default()).await;
    let b = start_with_metrics(ServiceConfig::default()).await;
    let dir = tempfile::tempdir().unwrap();
    let served = dir.path().join("served.jsonl");
    let list = format!("http://{},http://{}", a.addr, b.addr);
    let mut child = batch_command(&served)
        .args(["--server", &list])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Read as it comes, so the batch never blocks on a full pipe.
    let mut pipe = child.stderr.take().unwrap();
    let stderr = std::thread::spawn(move || {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut pipe, &mut text).unwrap();
        text
    });

    // A third of the runs done: B goes away while the batch goes on.
    let started = Instant::now();
    while lines(&served) < RUNS / 3 {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "the batch made no progress"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let b_calls = ok_calls(&scrape(b.metrics_addr.unwrap()));
    b.stop().await;
    let done_when_stopped = lines(&served);
    assert!(
        done_when_stopped < RUNS,
        "the batch ended before the server stopped: nothing was tested"
    );
    assert!(b_calls > 0.0, "B got no call before it stopped");

    let status = tokio::task::spawn_blocking(move || child.wait())
        .await
        .unwrap()
        .unwrap();
    let stderr = stderr.join().unwrap();
    assert!(status.success(), "the batch failed: {stderr}");
    assert!(
        stderr.contains("trying again"),
        "no call was retried after the stop: {stderr}"
    );
    let a_calls = ok_calls(&scrape(a.metrics_addr.unwrap()));
    assert!(a_calls > 0.0, "A got no call");
    eprintln!(
        "{done_when_stopped} of {RUNS} runs done when B stopped; \
         OK calls: A {a_calls}, B {b_calls}"
    );
    a.stop().await;

    let local = dir.path().join("local.jsonl");
    let status = batch_command(&local).status().unwrap();
    assert!(status.success());
    let (served, local) = (
        std::fs::read_to_string(&served).unwrap(),
        std::fs::read_to_string(&local).unwrap(),
    );
    assert_eq!(served.lines().count(), RUNS);
    assert!(
        served == local,
        "the served batch differs:\n{served}\n{local}"
    );
}
