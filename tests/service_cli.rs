//! The `marcopolo serve` binary: the simulator as its client (the same run
//! as in process, with every field, route and deployment served), graceful
//! shutdown, deadlines and clients that go away, and the snapshot command.

use marcopolo::service::proto::field_service_client::FieldServiceClient;
use marcopolo::service::proto::{ComputeFieldsRequest, WorldSnapshot};
use marcopolo::service::Limits;
use service_common::{figure2, good, request, FIGURE2};
use std::io::BufRead;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tonic::Code;

mod service_common;

/// A running `marcopolo serve` on a free port, with its log lines.
struct Server {
    child: std::process::Child,
    url: String,
    log: Arc<Mutex<Vec<String>>>,
    drain: Option<std::thread::JoinHandle<()>>,
}

impl Server {
    fn spawn(extra: &[&str]) -> Server {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"))
            .args(["serve", "--addr", "127.0.0.1:0"])
            .args(extra)
            .env("RUST_LOG", "info")
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut lines = std::io::BufReader::new(child.stderr.take().unwrap()).lines();
        let addr = loop {
            let line = lines
                .next()
                .expect("the server printed its address")
                .unwrap();
            if let Some(a) = line.strip_prefix("listening on ") {
                break a.to_string();
            }
        };
        // Keep draining stderr, so the server never blocks on it, and keep the lines.
        let log = Arc::new(Mutex::new(Vec::new()));
        let sink = log.clone();
        let drain = std::thread::spawn(move || {
            for line in lines.map_while(Result::ok) {
                sink.lock().unwrap().push(line);
            }
        });
        Server {
            child,
            url: format!("http://{addr}"),
            log,
            drain: Some(drain),
        }
    }

    /// SIGTERM, a clean exit, and every log line.
    fn stop(mut self) -> Vec<String> {
        self.drain
            .take()
            .map(|d| self.finish(d))
            .unwrap_or_default()
    }

    fn finish(&mut self, drain: std::thread::JoinHandle<()>) -> Vec<String> {
        let ok = std::process::Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(ok.success());
        assert!(
            self.child.wait().unwrap().success(),
            "the server did not exit cleanly"
        );
        drain.join().unwrap();
        self.log.lock().unwrap().clone()
    }
}

impl Drop for Server {
    /// A failed test must not leave its server running.
    fn drop(&mut self) {
        if self.drain.is_some() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Request log lines of `method`.
fn requests<'a>(log: &'a [String], method: &str) -> Vec<&'a String> {
    let tag = format!("method=\"{method}\"");
    log.iter().filter(|l| l.contains(&tag)).collect()
}

/// `sim SCENARIO --seed 6` with `extra` flags: its summary (without timings) and trace.
fn sim(scenario: &std::path::Path, extra: &[&str]) -> (serde_json::Value, String) {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.jsonl");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"))
        .arg("sim")
        .arg(scenario)
        .args(["--seed", "6", "--json", "--trace"])
        .arg(&trace)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for volatile in ["wall_s", "real_time_factor", "backend"] {
        v.as_object_mut().unwrap().remove(volatile);
    }
    (v, std::fs::read_to_string(&trace).unwrap())
}

#[test]
fn sim_through_the_server_is_the_in_process_run_with_every_plan_served() {
    let server = Server::spawn(&[]);
    // The bundled scenario, and a variant with the intercept pursuit and
    // another sweep spacing: those must travel in the snapshot too.
    let dir = tempfile::tempdir().unwrap();
    let variant = dir.path().join("intercept.toml");
    let text = std::fs::read_to_string(FIGURE2).unwrap();
    let text = text
        .replace("strategy = \"paper\"", "strategy = \"intercept\"")
        .replace("sweep_spacing = 1.0", "sweep_spacing = 1.5");
    assert!(text.contains("intercept") && text.contains("sweep_spacing = 1.5"));
    std::fs::write(&variant, text).unwrap();
    // And one whose sensors are first placed, through ComputeFields too
    // (with seed 6 it deploys a sensor whose path is a single cell).
    let placed = dir.path().join("placed.toml");
    let text = std::fs::read_to_string(FIGURE2).unwrap();
    let text = text.replace("initial_placement = false", "initial_placement = true");
    assert!(text.contains("initial_placement = true"));
    std::fs::write(&placed, text).unwrap();
    // And one whose idle sensors climb: the moves read P_R, which travels.
    let climbing = dir.path().join("climb.toml");
    let text = std::fs::read_to_string(FIGURE2).unwrap();
    let text = text.replace(
        "strategy = \"reward\"",
        "strategy = \"reward\"\nidle = \"climb\"",
    );
    assert!(text.contains("idle = \"climb\""));
    std::fs::write(&climbing, text).unwrap();
    for scenario in [
        std::path::Path::new(FIGURE2),
        variant.as_path(),
        placed.as_path(),
        climbing.as_path(),
    ] {
        let (served, served_trace) = sim(scenario, &["--server", &server.url]);
        let (local, local_trace) = sim(scenario, &[]);
        assert_eq!(served, local, "{}", scenario.display());
        assert!(
            served_trace == local_trace,
            "{}: the traces differ",
            scenario.display()
        );
        assert!(served["pursuits"].as_u64().unwrap() > 0);
        assert!(served["mean_p_track_k"].as_f64().unwrap() > 0.0);
    }
    // With the fields in the trace, P_R travels too: the heat maps match.
    let figure2 = std::path::Path::new(FIGURE2);
    let (served, served_trace) = sim(figure2, &["--server", &server.url, "--trace-fields"]);
    let (local, local_trace) = sim(figure2, &["--trace-fields"]);
    assert_eq!(served, local);
    assert!(
        served_trace.contains("\"type\":\"fields\""),
        "no field records"
    );
    assert!(
        served_trace == local_trace,
        "with --trace-fields the traces differ"
    );
    // So it does for a rendering of P_R.
    let svg = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let (served_svg, local_svg) = (svg("served.svg"), svg("local.svg"));
    let p_r = ["--render-field", "p_r", "--render"];
    sim(
        figure2,
        &["--server", &server.url, p_r[0], p_r[1], p_r[2], &served_svg],
    );
    sim(figure2, &[p_r[0], p_r[1], p_r[2], &local_svg]);
    let (served_svg, local_svg) = (
        std::fs::read_to_string(served_svg).unwrap(),
        std::fs::read_to_string(local_svg).unwrap(),
    );
    assert!(served_svg == local_svg, "the P_R renderings differ");
    let log = server.stop();
    // Every deployment and route was planned by the server.
    for method in ["ComputeFields", "PlanPath", "Deploy"] {
        assert!(
            !requests(&log, method).is_empty(),
            "no {method} request reached the server"
        );
    }
    assert!(
        log.iter().all(|l| !l.contains("refused")),
        "a request was refused"
    );
}

#[test]
fn batch_through_the_server_writes_the_in_process_lines() {
    let server = Server::spawn(&[]);
    let dir = tempfile::tempdir().unwrap();
    // Seed 12 has two sensors detect one target in one step: a track with
    // two detections of one instant, which snapshots once refused.
    let batch = |out: &std::path::Path, extra: &[&str]| {
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"))
            .args([
                "batch", FIGURE2, "--seeds", "10..13", "--jobs", "2", "--out",
            ])
            .arg(out)
            .args(extra)
            .status()
            .unwrap();
        assert!(status.success(), "batch {extra:?}");
        std::fs::read_to_string(out).unwrap()
    };
    let served = batch(&dir.path().join("served.jsonl"), &["--server", &server.url]);
    let local = batch(&dir.path().join("local.jsonl"), &[]);
    assert_eq!(served.lines().count(), 3);
    assert!(
        served == local,
        "the served batch differs:\n{served}\n{local}"
    );
    let log = server.stop();
    assert!(
        !requests(&log, "Deploy").is_empty(),
        "no Deploy reached the server"
    );
}

#[test]
fn a_request_in_flight_when_sigterm_arrives_completes() {
    let server = Server::spawn(&[]);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let mut client = runtime
        .block_on(FieldServiceClient::connect(server.url.clone()))
        .unwrap()
        .max_decoding_message_size(usize::MAX);
    // 400 × 300 cells and a fine line space: about a second of work, so the
    // request is surely in flight when the signal comes.
    let mut snap = good();
    snap.grid.as_mut().unwrap().cell = 0.5;
    let cov = snap.coverage.as_mut().unwrap();
    cov.n_theta = Some(720);
    cov.n_rho = Some(2048);
    let started = Instant::now();
    let call = runtime.spawn(async move { client.compute_fields(request(snap)).await });
    std::thread::sleep(Duration::from_millis(200));
    let log = server.stop();
    let reply = runtime
        .block_on(call)
        .unwrap()
        .expect("the in-flight request failed");
    assert!(
        started.elapsed() > Duration::from_millis(200),
        "the request ended before the signal"
    );
    assert!(reply.into_inner().p_track_k > 0.0);
    assert!(log.iter().any(|l| l.contains("NOT_SERVING")));
}

/// Several seconds of work uncancelled: 1000 × 750 cells, 10 sensors, 720 × 2048 lines.
fn huge() -> ComputeFieldsRequest {
    let mut snap = good();
    snap.grid.as_mut().unwrap().cell = 0.2;
    let cov = snap.coverage.as_mut().unwrap();
    cov.n_theta = Some(720);
    cov.n_rho = Some(2048);
    request(snap)
}

#[test]
fn work_is_abandoned_when_the_deadline_passes_or_the_client_goes_away() {
    // One request computes at a time: a later request can only run once
    // the earlier computation has really stopped.
    let server = Server::spawn(&["--max-concurrent", "1", "--max-cells", "2000000"]);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let client = runtime
        .block_on(FieldServiceClient::connect(server.url.clone()))
        .unwrap()
        .max_decoding_message_size(usize::MAX);

    // A deadline (grpc-timeout) of 300 ms.
    let started = Instant::now();
    let mut c = client.clone();
    let status = runtime
        .block_on(async move {
            let mut req = tonic::Request::new(huge());
            req.set_timeout(Duration::from_millis(300));
            c.compute_fields(req).await
        })
        .expect_err("the deadline passed, yet an answer came");
    assert!(
        matches!(status.code(), Code::Cancelled | Code::DeadlineExceeded),
        "{status:?}"
    );
    assert!(started.elapsed() < Duration::from_secs(20));
    let small = |c: &mut FieldServiceClient<_>| {
        let mut c = c.clone();
        runtime.block_on(async move { c.compute_fields(request(good())).await })
    };
    let mut c = client.clone();
    assert!(small(&mut c).is_ok());

    // A client that goes away: the call is dropped mid-computation.
    let mut c = client.clone();
    let call = runtime.spawn(async move { c.compute_fields(huge()).await });
    std::thread::sleep(Duration::from_millis(500));
    call.abort();
    let mut c = client.clone();
    assert!(small(&mut c).is_ok());
    drop(client);

    let log = server.stop();
    let lines = requests(&log, "ComputeFields");
    let abandoned: Vec<usize> = (0..lines.len())
        .filter(|&i| lines[i].contains("abandoned (stopped part-way)"))
        .collect();
    let ok: Vec<usize> = (0..lines.len())
        .filter(|&i| lines[i].contains(" ok "))
        .collect();
    assert_eq!(abandoned.len(), 2, "{lines:#?}");
    assert_eq!(ok.len(), 2, "{lines:#?}");
    // Each small request ran after the huge one before it had stopped.
    assert!(abandoned[0] < ok[0] && ok[0] < abandoned[1] && abandoned[1] < ok[1]);
}

#[test]
fn snapshot_command_writes_the_scenario_as_a_world_snapshot() {
    use prost::Message;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("world.binpb");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"))
        .args(["snapshot", FIGURE2, "--out", out.to_str().unwrap()])
        .status()
        .unwrap();
    assert!(status.success());
    let decoded = WorldSnapshot::decode(std::fs::read(&out).unwrap().as_slice()).unwrap();
    assert_eq!(decoded, good());
    // And it validates back into the same world and plan settings.
    let back = marcopolo::service::scenario_from_snapshot(&decoded, &Limits::default()).unwrap();
    assert_eq!(back.world, figure2().world);
    assert_eq!(back.plan, figure2().plan);
}

#[test]
fn bad_serve_flags_name_the_flag_and_exit_2() {
    for (flag, value, says) in [
        ("--request-timeout", "0", "must be > 0"),
        ("--request-timeout", "soon", "not a number"),
        ("--max-concurrent", "0", "max-concurrent"),
        ("--max-message-mib", "99999", "max-message-mib"),
        ("--metrics-addr", "nowhere", "invalid socket address"),
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"))
            .args(["serve", "--addr", "127.0.0.1:0", flag, value])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag} {value}: {err}");
        assert!(
            err.contains(flag) && err.contains(says),
            "{flag} {value}: {err}"
        );
    }
}

/// `sim --server` and `batch --server` at a port where nothing listens
/// (bound, then released) say that there is no server there, name the
/// address, why and what to do, and exit 2; nothing panics. (A server that is
/// there but refuses the handshake stays a connection failure naming why:
/// `tests/service_tls.rs`.)
#[test]
fn a_server_that_is_not_there_is_named_as_no_marcopolo_server() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a loopback port")
        .port();
    let url = format!("http://127.0.0.1:{port}");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.jsonl");
    let out = out.to_str().unwrap();
    for args in [
        vec!["sim", FIGURE2, "--server", &url],
        vec![
            "batch", FIGURE2, "--seeds", "1..2", "--out", out, "--server", &url,
        ],
    ] {
        let done = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&done.stderr);
        assert_eq!(done.status.code(), Some(2), "{args:?}: {err}");
        // batch says which seeds it did first.
        assert!(
            err.starts_with("error: ") && err.contains(&format!("no marcopolo server at {url} (")),
            "{args:?}: {err}"
        );
        assert!(
            err.to_lowercase().contains("connection refused")
                && err.contains("start `marcopolo serve` there"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

/// `--stop-when-stdin-closes`: the server serves while the pipe it has as
/// stdin is open, and stops cleanly by itself once it closes (its parent
/// exited, however it exited).
#[test]
fn a_server_stops_when_its_stdin_closes_if_told_to() {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"))
        .args(["serve", "--addr", "127.0.0.1:0", "--stop-when-stdin-closes"])
        .stdin(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stderr.take().unwrap()).lines();
    let listening = lines
        .by_ref()
        .map_while(Result::ok)
        .find(|l| l.starts_with("listening on "));
    assert!(listening.is_some(), "the server printed no address");
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        child.try_wait().unwrap().is_none(),
        "it stopped with its stdin open"
    );
    drop(child.stdin.take());
    let end = Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > end {
            let _ = child.kill();
            panic!("the server still runs 20 s after its stdin closed");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "{status}");
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    assert!(rest.iter().any(|l| l == "stopped"), "{rest:?}");
}
