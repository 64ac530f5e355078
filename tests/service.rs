//! The gRPC service over loopback: round trip, a bad-input suite (each
//! followed by a good request), random snapshots, health and shutdown.

use marcopolo::fields::{cpu::CpuBackend, FieldBackend, FieldProblem};
use marcopolo::grid::CellGrid;
use marcopolo::service::proto::field_service_client::FieldServiceClient;
use marcopolo::service::proto::{self, ComputeFieldsRequest, PlanPathRequest, WorldSnapshot};
use marcopolo::service::{serve, snapshot_of, Limits, ServiceConfig};
use marcopolo::world::Scenario;
use tonic::transport::Channel;
use tonic::Code;
use tonic_types::StatusExt;

fn figure2() -> Scenario {
    Scenario::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/figure2.toml"
    )))
    .unwrap()
}

struct TestServer {
    client: FieldServiceClient<Channel>,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<()>,
    addr: std::net::SocketAddr,
}

async fn start(config: ServiceConfig) -> TestServer {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let task = tokio::spawn(async move {
        serve(listener, config, async {
            let _ = stopped.await;
        })
        .await
        .unwrap();
    });
    let client = loop {
        if let Ok(c) = FieldServiceClient::connect(format!("http://{addr}")).await {
            break c.max_decoding_message_size(usize::MAX);
        }
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    };
    TestServer {
        client,
        stop: Some(stop),
        task,
        addr,
    }
}

impl TestServer {
    async fn stop(mut self) {
        let _ = self.stop.take().unwrap().send(());
        self.task.await.unwrap();
    }
}

fn request(snapshot: WorldSnapshot) -> ComputeFieldsRequest {
    ComputeFieldsRequest {
        snapshot: Some(snapshot),
        gain: true,
        p_r: true,
        observation: true,
        ctarget: true,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn compute_fields_over_loopback_equals_in_process() {
    let s = figure2();
    let mut server = start(ServiceConfig::default()).await;
    let reply = server
        .client
        .compute_fields(request(snapshot_of(&s, &s.world, 0.0)))
        .await
        .unwrap()
        .into_inner();
    let grid = CellGrid::new(&s);
    let local = CpuBackend::new()
        .compute(&FieldProblem::new(&s, &grid))
        .unwrap();
    assert_eq!(reply.p_track_k.to_bits(), local.p_track_k.to_bits());
    assert_eq!(reply.area_coverage, local.area_coverage);
    let gain = reply.gain.unwrap();
    assert_eq!(gain.shape, vec![10, 75, 100]);
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&gain.values), bits(&local.gain));
    assert_eq!(bits(&reply.p_r.unwrap().values), bits(&local.p_r));
    let obs: Vec<u8> = reply
        .observation
        .unwrap()
        .values
        .iter()
        .map(|&v| v as u8)
        .collect();
    assert_eq!(obs, local.observation);
    server.stop().await;
}

fn good() -> WorldSnapshot {
    let s = figure2();
    snapshot_of(&s, &s.world, 0.0)
}

/// Applies `edit` to a good snapshot and expects `code` naming `field`.
async fn expect_refusal(
    client: &mut FieldServiceClient<Channel>,
    edit: impl FnOnce(&mut WorldSnapshot),
    code: Code,
    field: &str,
) {
    let mut snap = good();
    edit(&mut snap);
    let status = client
        .compute_fields(request(snap))
        .await
        .expect_err("the bad snapshot was accepted");
    assert_eq!(status.code(), code, "{field}: {}", status.message());
    assert!(
        status.message().contains(field),
        "message {:?} does not name {field}",
        status.message()
    );
    if code == Code::InvalidArgument {
        let details = status.get_error_details();
        let bad = details.bad_request().expect("BadRequest details");
        assert!(
            bad.field_violations.iter().any(|v| v.field.contains(field)),
            "{:?}",
            bad.field_violations
        );
    }
    // The server keeps serving.
    let ok = client
        .compute_fields(ComputeFieldsRequest {
            snapshot: Some(good()),
            ..Default::default()
        })
        .await;
    assert!(ok.is_ok(), "a good request failed after {field}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_bad_input_gets_its_code_and_the_field() {
    let mut server = start(ServiceConfig {
        limits: Limits {
            max_cells: 100_000,
            max_sensors: 20,
            max_tracks: 5,
        },
        ..ServiceConfig::default()
    })
    .await;
    let c = &mut server.client;
    let pt = |x, y| Some(proto::Point { x, y });
    expect_refusal(
        c,
        |s| s.sensors[0].position = pt(f32::NAN, 1.0),
        Code::InvalidArgument,
        "sensors[0].position.x",
    )
    .await;
    expect_refusal(
        c,
        |s| s.area.as_mut().unwrap().vertices[1].y = f32::INFINITY,
        Code::InvalidArgument,
        "area.polygon[1].y",
    )
    .await;
    expect_refusal(
        c,
        |s| s.sensors[2].radius = -1.0,
        Code::InvalidArgument,
        "sensors[2].radius",
    )
    .await;
    expect_refusal(
        c,
        |s| s.sensors[3].radius = 0.0,
        Code::InvalidArgument,
        "sensors[3].radius",
    )
    .await;
    expect_refusal(
        c,
        |s| s.area.as_mut().unwrap().vertices.clear(),
        Code::InvalidArgument,
        "area.polygon",
    )
    .await;
    expect_refusal(
        c,
        |s| s.area.as_mut().unwrap().vertices.swap(1, 2),
        Code::InvalidArgument,
        "area.polygon",
    )
    .await;
    expect_refusal(
        c,
        |s| {
            s.obstacles[0]
                .vertices
                .insert(2, proto::Point { x: 50.0, y: 47.0 })
        },
        Code::InvalidArgument,
        "obstacles[0].polygon",
    )
    .await;
    expect_refusal(
        c,
        |s| s.sensors[0].position = pt(-50.0, 10.0),
        Code::InvalidArgument,
        "sensors[0].position",
    )
    .await;
    expect_refusal(
        c,
        |s| s.tracks[0].detections[1].sensor = 99,
        Code::InvalidArgument,
        "tracks[0].detections[1].sensor",
    )
    .await;
    expect_refusal(
        c,
        |s| s.tracks[0].detections.truncate(1),
        Code::InvalidArgument,
        "tracks[0].detections",
    )
    .await;
    expect_refusal(
        c,
        |s| s.grid.as_mut().unwrap().cell = 0.0,
        Code::InvalidArgument,
        "grid.cell",
    )
    .await;
    expect_refusal(
        c,
        |s| s.grid.as_mut().unwrap().cell = 0.01,
        Code::ResourceExhausted,
        "grid cells",
    )
    .await;
    expect_refusal(
        c,
        |s| s.sensors.extend(std::iter::repeat_n(s.sensors[0], 20)),
        Code::ResourceExhausted,
        "sensors",
    )
    .await;
    expect_refusal(
        c,
        |s| s.sensors[0].kind = 0,
        Code::InvalidArgument,
        "sensors[0].kind",
    )
    .await;
    expect_refusal(
        c,
        |s| s.coverage.as_mut().unwrap().k = 0,
        Code::InvalidArgument,
        "coverage.k",
    )
    .await;
    expect_refusal(c, |s| s.coverage = None, Code::InvalidArgument, "coverage").await;
    // PlanPath: unknown sensor and a goal outside the grid.
    for (sensor, goal, field) in [
        (99u32, (10.0f32, 10.0f32), "sensor"),
        (0, (500.0, 10.0), "goal"),
    ] {
        let status = c
            .plan_path(PlanPathRequest {
                snapshot: Some(good()),
                sensor,
                goal: pt(goal.0, goal.1),
            })
            .await
            .expect_err("accepted");
        assert_eq!(status.code(), Code::InvalidArgument, "{}", status.message());
        let details = status.get_error_details();
        assert_eq!(
            details.bad_request().unwrap().field_violations[0].field,
            field
        );
    }
    let ok = c
        .plan_path(PlanPathRequest {
            snapshot: Some(good()),
            sensor: 0,
            goal: pt(180.0, 140.0),
        })
        .await
        .unwrap();
    assert!(ok.into_inner().found);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_oversized_message_is_refused_and_the_server_goes_on() {
    let mut server = start(ServiceConfig {
        max_message_bytes: 64 * 1024,
        ..ServiceConfig::default()
    })
    .await;
    let mut snap = good();
    snap.obstacles.push(proto::Polygon {
        vertices: vec![proto::Point { x: 1.0, y: 1.0 }; 20_000],
    });
    let status = server
        .client
        .compute_fields(request(snap))
        .await
        .expect_err("accepted");
    assert!(
        matches!(status.code(), Code::ResourceExhausted | Code::OutOfRange),
        "{status:?}"
    );
    // A reply over the limit is refused too, naming the size.
    let status = server
        .client
        .compute_fields(request(good()))
        .await
        .expect_err("a 3 MB reply fitted in 64 KiB");
    assert!(
        matches!(
            status.code(),
            Code::ResourceExhausted | Code::OutOfRange | Code::Internal
        ),
        "{status:?}"
    );
    let ok = server
        .client
        .compute_fields(ComputeFieldsRequest {
            snapshot: Some(good()),
            ..Default::default()
        })
        .await;
    assert!(ok.is_ok());
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn deploy_chooses_an_investigator_that_did_not_detect_the_target() {
    let mut server = start(ServiceConfig::default()).await;
    let reply = server
        .client
        .deploy(proto::DeployRequest {
            snapshot: Some(good()),
            target: 1,
            busy: vec![],
        })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(reply.task, "investigate");
    let chosen = reply.chosen.expect("someone investigates");
    assert!(chosen != 1 && chosen != 7, "a detector was chosen");
    assert_eq!(reply.candidates.len(), 10);
    assert!(!reply.candidates[1].eligible && !reply.candidates[7].eligible);
    let best = reply
        .candidates
        .iter()
        .filter(|c| c.has_path)
        .map(|c| c.reward)
        .fold(f32::MIN, f32::max);
    assert_eq!(reply.reward, best);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_reports_serving() {
    let server = start(ServiceConfig::default()).await;
    let channel = Channel::from_shared(format!("http://{}", server.addr))
        .unwrap()
        .connect()
        .await
        .unwrap();
    let mut health = tonic_health::pb::health_client::HealthClient::new(channel);
    let reply = health
        .check(tonic_health::pb::HealthCheckRequest {
            service: "marcopolo.v1.FieldService".into(),
        })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(
        reply.status,
        tonic_health::pb::health_check_response::ServingStatus::Serving as i32
    );
    server.stop().await;
}

/// The `marcopolo serve` binary on a free port, and its address.
fn spawn_server() -> (std::process::Child, String) {
    use std::io::BufRead;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"))
        .args(["serve", "--addr", "127.0.0.1:0"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let mut lines = std::io::BufReader::new(stderr).lines();
    let addr = loop {
        let line = lines
            .next()
            .expect("the server printed its address")
            .unwrap();
        if let Some(a) = line.strip_prefix("listening on ") {
            break a.to_string();
        }
    };
    // Keep draining stderr so the server never blocks on it.
    std::thread::spawn(move || for _ in lines {});
    (child, format!("http://{addr}"))
}

fn sigterm(child: &std::process::Child) {
    let ok = std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

#[test]
fn sim_through_the_server_equals_the_in_process_run() {
    let (mut child, url) = spawn_server();
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/figure2.toml");
    let summary = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["sim", scenario, "--seed", "6", "--json"];
        args.extend_from_slice(extra);
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"))
            .args(&args)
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
        v
    };
    let via_server = summary(&["--server", &url]);
    let in_process = summary(&[]);
    assert_eq!(via_server, in_process);
    assert!(via_server["mean_p_track_k"].as_f64().unwrap() > 0.0);
    sigterm(&child);
    assert!(child.wait().unwrap().success());
}

#[test]
fn a_request_in_flight_when_sigterm_arrives_completes() {
    let (mut child, url) = spawn_server();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let mut client = runtime
        .block_on(FieldServiceClient::connect(url))
        .unwrap()
        .max_decoding_message_size(usize::MAX);
    // 400 × 300 cells and a fine line space: about a second of work, so the
    // request is surely in flight when the signal comes.
    let mut snap = good();
    snap.grid.as_mut().unwrap().cell = 0.5;
    let cov = snap.coverage.as_mut().unwrap();
    cov.n_theta = 720;
    cov.n_rho = 2048;
    let started = std::time::Instant::now();
    let call = runtime.spawn(async move { client.compute_fields(request(snap)).await });
    std::thread::sleep(std::time::Duration::from_millis(200));
    sigterm(&child);
    let reply = runtime
        .block_on(call)
        .unwrap()
        .expect("the in-flight request failed");
    assert!(
        started.elapsed() > std::time::Duration::from_millis(200),
        "the request ended before the signal"
    );
    assert!(reply.into_inner().p_track_k > 0.0);
    assert!(
        child.wait().unwrap().success(),
        "the server did not exit cleanly"
    );
}

#[test]
fn snapshot_command_writes_the_scenario_as_a_world_snapshot() {
    use prost::Message;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("world.binpb");
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/figure2.toml");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"))
        .args(["snapshot", scenario, "--out", out.to_str().unwrap()])
        .status()
        .unwrap();
    assert!(status.success());
    let decoded = WorldSnapshot::decode(std::fs::read(&out).unwrap().as_slice()).unwrap();
    assert_eq!(decoded, good());
    // And it validates back into the same world.
    let back = marcopolo::service::scenario_from_snapshot(&decoded, &Limits::default()).unwrap();
    assert_eq!(back.world, figure2().world);
}
