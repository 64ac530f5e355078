//! Several servers: `batch --server A,B` spreads its calls over both, and
//! when one stops half-way (gracefully, killed outright, or its replies
//! cut off part-way) the batch completes on the other, with the
//! in-process batch's results; the calls that met the lost server were
//! retried, not failed.

use marcopolo::service::ServiceConfig;
use service_common::secure::{sample, scrape};
use service_common::serve::Server;
use service_common::{start_with_metrics, FIGURE2};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};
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
    let (child, stderr) = spawn_batch(&served, &list);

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

    let stderr = finish(child, stderr).await;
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
    assert_is_the_local_batch(&served).await;
}

/// The in-process batch's output, made once for all the tests here.
fn local_batch() -> &'static str {
    static LOCAL: OnceLock<String> = OnceLock::new();
    LOCAL.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let local = dir.path().join("local.jsonl");
        let status = batch_command(&local).status().unwrap();
        assert!(status.success());
        std::fs::read_to_string(&local).unwrap()
    })
}

async fn assert_is_the_local_batch(served: &std::path::Path) {
    let served = std::fs::read_to_string(served).unwrap();
    // It blocks (a batch run): off the runtime's threads.
    let local = tokio::task::spawn_blocking(local_batch).await.unwrap();
    assert_eq!(served.lines().count(), RUNS);
    assert!(
        served == local,
        "the served batch differs:\n{served}\n{local}"
    );
}

/// `batch --server LIST` running, its stderr read as it comes (so that it
/// never blocks on a full pipe).
fn spawn_batch(
    out: &std::path::Path,
    list: &str,
) -> (std::process::Child, std::thread::JoinHandle<String>) {
    let mut child = batch_command(out)
        .args(["--server", list])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut pipe = child.stderr.take().unwrap();
    let stderr = std::thread::spawn(move || {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut pipe, &mut text).unwrap();
        text
    });
    (child, stderr)
}

/// Waits for the batch to finish: its stderr, having asserted success.
async fn finish(mut child: std::process::Child, stderr: std::thread::JoinHandle<String>) -> String {
    let status = tokio::task::spawn_blocking(move || child.wait())
        .await
        .unwrap()
        .unwrap();
    let stderr = stderr.join().unwrap();
    assert!(status.success(), "the batch failed: {stderr}");
    stderr
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_batch_over_two_servers_survives_one_killed_half_way() {
    let a = start_with_metrics(ServiceConfig::default()).await;
    // The real binary, so that SIGKILL takes it down mid-call, sockets and all.
    let b = Server::spawn(&[]);
    let dir = tempfile::tempdir().unwrap();
    let served = dir.path().join("served.jsonl");
    let (child, stderr) = spawn_batch(&served, &format!("http://{},http://{}", a.addr, b.addr));
    let started = Instant::now();
    while lines(&served) < RUNS / 3 {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "the batch made no progress"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    b.kill();
    assert!(
        lines(&served) < RUNS,
        "the batch ended before the server was killed: nothing was tested"
    );
    let stderr = finish(child, stderr).await;
    assert!(
        stderr.contains("trying again"),
        "no call was retried after the kill: {stderr}"
    );
    a.stop().await;
    assert_is_the_local_batch(&served).await;
}

/// A TCP proxy to `upstream` that passes each connection's reply bytes
/// until `budget` of them, then closes both sides: the reply in flight is
/// cut off part-way, after its headers (tonic's decoder, not its
/// transport, sees the failure). Counts the cuts.
async fn cutting_proxy(
    upstream: std::net::SocketAddr,
    budget: usize,
) -> (std::net::SocketAddr, Arc<AtomicUsize>) {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let cuts = Arc::new(AtomicUsize::new(0));
    let counter = cuts.clone();
    tokio::spawn(async move {
        while let Ok((client, _)) = listener.accept().await {
            let counter = counter.clone();
            tokio::spawn(async move {
                let Ok(server) = tokio::net::TcpStream::connect(upstream).await else {
                    return;
                };
                let (mut from_client, mut to_client) = client.into_split();
                let (mut from_server, mut to_server) = server.into_split();
                let requests = tokio::spawn(async move {
                    let _ = tokio::io::copy(&mut from_client, &mut to_server).await;
                });
                let mut left = budget;
                let mut buf = vec![0u8; 16 << 10];
                while let Ok(n @ 1..) = from_server.read(&mut buf).await {
                    if n > left {
                        let _ = to_client.write_all(&buf[..left]).await;
                        counter.fetch_add(1, Ordering::SeqCst);
                        break;
                    }
                    left -= n;
                    if to_client.write_all(&buf[..n]).await.is_err() {
                        break;
                    }
                }
                // Dropping every half closes both connections.
                requests.abort();
            });
        }
    });
    (addr, cuts)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_reply_cut_off_part_way_is_retried_on_the_other_server() {
    let a = start_with_metrics(ServiceConfig::default()).await;
    // Past the HTTP/2 preface and a reply's headers, inside the first
    // field set (megabytes) on each connection.
    let (proxy, cuts) = cutting_proxy(a.addr, 64 << 10).await;
    let dir = tempfile::tempdir().unwrap();
    let served = dir.path().join("served.jsonl");
    let (child, stderr) = spawn_batch(&served, &format!("http://{proxy},http://{}", a.addr));
    let stderr = finish(child, stderr).await;
    assert!(
        cuts.load(Ordering::SeqCst) > 0,
        "no reply was cut: {stderr}"
    );
    assert!(
        stderr.contains("trying again"),
        "no cut call was retried: {stderr}"
    );
    eprintln!(
        "{} replies cut; the batch's stderr:\n{stderr}",
        cuts.load(Ordering::SeqCst)
    );
    a.stop().await;
    assert_is_the_local_batch(&served).await;
}
