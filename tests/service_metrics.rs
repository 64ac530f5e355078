//! `serve --metrics-addr`: a known set of calls, then a scrape of
//! `GET /metrics` whose counts must be exact, read by a line check here and
//! by a real parser (Python's `prometheus_client.parser`). Without
//! prometheus_client the Python half says it skipped;
//! MARCOPOLO_REQUIRE_PYTHON=1 (set by CI) makes that a failure.

use marcopolo::service::proto::{self, ComputeFieldsRequest, PlanPathRequest};
use marcopolo::service::ServiceConfig;
use prost::Message;
use service_common::{good, request, start_with_metrics};
use std::collections::BTreeMap;
use std::io::{BufRead, Read, Write};
use std::net::SocketAddr;
use std::process::{Command, Stdio};
use tonic::Code;

mod service_common;

/// The body of `GET path` on `addr`, over a plain TCP connection, and the
/// status line.
fn get(addr: SocketAddr, path: &str) -> (String, String) {
    let mut stream = std::net::TcpStream::connect(addr).unwrap();
    write!(
        stream,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut reply = String::new();
    stream.read_to_string(&mut reply).unwrap();
    let (head, body) = reply.split_once("\r\n\r\n").expect("an HTTP reply");
    let status = head.lines().next().unwrap_or_default().to_string();
    (status, body.to_string())
}

/// The value of the sample line `name` (labels included, as the encoder
/// writes them: sorted) in `text`.
fn sample(text: &str, name: &str) -> Option<f64> {
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .find_map(|l| l.strip_prefix(name)?.strip_prefix(' ')?.parse().ok())
}

/// A sample's name and its labels, sorted.
type Key = (String, Vec<(String, String)>);

/// Every sample as Python's parser reads it: (name, labels) → value; `Err`
/// says why Python could not run it.
fn parse_with_python(text: &str) -> Result<BTreeMap<Key, f64>, String> {
    const SCRIPT: &str = "import sys, json\n\
        from prometheus_client.parser import text_string_to_metric_families\n\
        out = [[s.name, s.labels, s.value]\n\
               for f in text_string_to_metric_families(sys.stdin.read()) for s in f.samples]\n\
        json.dump(out, sys.stdout)\n";
    let ready = Command::new("python3")
        .args(["-c", "import prometheus_client.parser"])
        .output()
        .map_err(|e| format!("python3: {e}"))?;
    if !ready.status.success() {
        return Err(
            "prometheus_client is not installed (python3 -m pip install \"./clients/python[test]\")"
                .into(),
        );
    }
    let mut child = Command::new("python3")
        .args(["-c", SCRIPT])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    // Installed but failing is a finding, never a skip.
    assert!(
        out.status.success(),
        "the parser refused the text: {}\n{text}",
        String::from_utf8_lossy(&out.stderr)
    );
    let samples: Vec<(String, BTreeMap<String, String>, f64)> =
        serde_json::from_slice(&out.stdout).unwrap();
    Ok(samples
        .into_iter()
        .map(|(name, labels, value)| ((name, labels.into_iter().collect()), value))
        .collect())
}

fn key(name: &str, labels: &[(&str, &str)]) -> Key {
    let mut labels: Vec<(String, String)> = labels
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    labels.sort();
    (name.to_string(), labels)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_scrape_after_known_calls_counts_them_exactly() {
    let mut server = start_with_metrics(ServiceConfig::default()).await;
    let metrics = server.metrics_addr.unwrap();
    let c = &mut server.client;
    let (mut up, mut down) = (
        BTreeMap::<&str, usize>::new(),
        BTreeMap::<&str, usize>::new(),
    );

    // 3 ComputeFields answered, each a 100 × 75 grid for 10 sensors.
    for _ in 0..3 {
        let req = request(good());
        *up.entry("ComputeFields").or_default() += req.encoded_len();
        let reply = c.compute_fields(req).await.unwrap().into_inner();
        *down.entry("ComputeFields").or_default() += reply.encoded_len();
    }
    // 2 refused: one before any work (no snapshot), one by the validation.
    let mut bad = good();
    bad.sensors[2].radius = -1.0;
    for req in [ComputeFieldsRequest::default(), request(bad)] {
        *up.entry("ComputeFields").or_default() += req.encoded_len();
        let status = c.compute_fields(req).await.unwrap_err();
        assert_eq!(status.code(), Code::InvalidArgument, "{status:?}");
    }
    // 1 PlanPath answered (by reward: one more field evaluation), 1 without a goal.
    let path = PlanPathRequest {
        snapshot: Some(good()),
        sensor: 0,
        goal: Some(proto::Point { x: 180.0, y: 140.0 }),
        ..Default::default()
    };
    let no_goal = PlanPathRequest {
        goal: None,
        ..path.clone()
    };
    *up.entry("PlanPath").or_default() += path.encoded_len() + no_goal.encoded_len();
    let reply = c.plan_path(path).await.unwrap().into_inner();
    assert!(reply.found);
    *down.entry("PlanPath").or_default() += reply.encoded_len();
    let status = c.plan_path(no_goal).await.unwrap_err();
    assert_eq!(status.code(), Code::InvalidArgument);

    let (status, text) = tokio::task::spawn_blocking(move || get(metrics, "/metrics"))
        .await
        .unwrap();
    let (missing, _) = tokio::task::spawn_blocking(move || get(metrics, "/"))
        .await
        .unwrap();
    server.stop().await;
    assert!(status.contains(" 200 "), "{status}");
    assert!(missing.contains(" 404 "), "{missing}");
    eprintln!("{text}");

    // The line check: exact counts, and nothing computing or waiting once
    // every reply is in.
    let line = |name: &str| sample(&text, name).unwrap_or_else(|| panic!("no {name} in\n{text}"));
    assert_eq!(line("marcopolo_requests_in_flight"), 0.0);
    assert_eq!(line("marcopolo_requests_waiting"), 0.0);
    assert_eq!(
        line(r#"marcopolo_requests_total{code="OK",method="ComputeFields"}"#),
        3.0
    );
    assert_eq!(
        line(r#"marcopolo_requests_total{code="INVALID_ARGUMENT",method="ComputeFields"}"#),
        2.0
    );

    let samples = match parse_with_python(&text) {
        Ok(samples) => samples,
        Err(why) => {
            if std::env::var("MARCOPOLO_REQUIRE_PYTHON").as_deref() == Ok("1") {
                panic!("MARCOPOLO_REQUIRE_PYTHON=1 but {why}");
            }
            eprintln!("SKIPPED: the parser check: {why}; set MARCOPOLO_REQUIRE_PYTHON=1 to make this a failure");
            return;
        }
    };
    let value = |name: &str, labels: &[(&str, &str)]| {
        *samples
            .get(&key(name, labels))
            .unwrap_or_else(|| panic!("no {name} {labels:?} among {samples:#?}"))
    };
    let requests: BTreeMap<_, _> = samples
        .iter()
        .filter(|((name, _), _)| name == "marcopolo_requests_total")
        .map(|((_, labels), v)| (labels.clone(), *v))
        .collect();
    let expected: BTreeMap<_, _> = [
        ("ComputeFields", "OK", 3.0),
        ("ComputeFields", "INVALID_ARGUMENT", 2.0),
        ("PlanPath", "OK", 1.0),
        ("PlanPath", "INVALID_ARGUMENT", 1.0),
    ]
    .into_iter()
    .map(|(m, c, n)| (key("", &[("method", m), ("code", c)]).1, n))
    .collect();
    assert_eq!(requests, expected);
    for (method, calls) in [
        ("ComputeFields", 5.0),
        ("PlanPath", 2.0),
        ("Deploy", 0.0),
        ("Associate", 0.0),
    ] {
        let m = [("method", method)];
        assert_eq!(
            value("marcopolo_request_seconds_count", &m),
            calls,
            "{method}"
        );
        assert_eq!(
            value(
                "marcopolo_request_seconds_bucket",
                &[("method", method), ("le", "+Inf")]
            ),
            calls,
            "{method}"
        );
        let bytes = |books: &BTreeMap<&str, usize>| books.get(method).copied().unwrap_or(0) as f64;
        assert_eq!(
            value("marcopolo_request_bytes_total", &m),
            bytes(&up),
            "{method}"
        );
        assert_eq!(
            value("marcopolo_response_bytes_total", &m),
            bytes(&down),
            "{method}"
        );
    }
    // 3 ComputeFields and 1 PlanPath evaluated 100 × 75 cells for 10 sensors.
    assert_eq!(
        value("marcopolo_cells_sensors_computed_total", &[]),
        4.0 * 100.0 * 75.0 * 10.0
    );
    assert_eq!(value("marcopolo_requests_in_flight", &[]), 0.0);
    assert_eq!(value("marcopolo_requests_waiting", &[]), 0.0);
}

#[test]
fn serve_prints_the_metrics_address_and_answers_there() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_marcopolo"))
        .args([
            "serve",
            "--addr",
            "127.0.0.1:0",
            "--metrics-addr",
            "127.0.0.1:0",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stderr.take().unwrap()).lines();
    let metrics: SocketAddr = loop {
        let line = lines
            .next()
            .expect("the server printed its addresses")
            .unwrap();
        if let Some(a) = line.strip_prefix("metrics on ") {
            break a.parse().unwrap();
        }
    };
    let (status, text) = get(metrics, "/metrics");
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(status.contains(" 200 "), "{status}");
    assert_eq!(
        sample(&text, "marcopolo_requests_in_flight"),
        Some(0.0),
        "{text}"
    );
}

#[test]
fn a_metrics_address_in_use_is_an_error_naming_the_flag() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let out = Command::new(env!("CARGO_BIN_EXE_marcopolo"))
        .args(["serve", "--addr", "127.0.0.1:0", "--metrics-addr", &addr])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains(&format!("--metrics-addr {addr}: cannot listen")),
        "{err}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_call_the_server_abandons_is_booked_as_cancelled() {
    let mut server = start_with_metrics(ServiceConfig {
        request_timeout: Some(std::time::Duration::from_millis(300)),
        ..ServiceConfig::default()
    })
    .await;
    let metrics = server.metrics_addr.unwrap();
    // About ten seconds of work, cut off at 300 ms.
    let mut huge = good();
    huge.grid.as_mut().unwrap().cell = 0.2;
    let cov = huge.coverage.as_mut().unwrap();
    (cov.n_theta, cov.n_rho) = (Some(1440), Some(2048));
    let req = request(huge);
    let sent = req.encoded_len();
    let status = server.client.compute_fields(req).await.unwrap_err();
    assert_eq!(status.code(), Code::Cancelled, "{status:?}");
    let (_, text) = tokio::task::spawn_blocking(move || get(metrics, "/metrics"))
        .await
        .unwrap();
    let count = |name: &str| sample(&text, name).unwrap_or_else(|| panic!("{name} in\n{text}"));
    assert_eq!(
        count(r#"marcopolo_requests_total{code="CANCELLED",method="ComputeFields"}"#),
        1.0
    );
    assert_eq!(
        count(r#"marcopolo_request_bytes_total{method="ComputeFields"}"#),
        sent as f64
    );
    assert_eq!(
        count(r#"marcopolo_response_bytes_total{method="ComputeFields"}"#),
        0.0
    );
    server.stop().await;
}
