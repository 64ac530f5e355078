//! The gRPC service in process over loopback: round trip, a bad-input suite
//! (each followed by a good request), random snapshots, Deploy and PlanPath,
//! health and reflection. `service_cli.rs` drives the `serve` binary.

use marcopolo::fields::{cpu::CpuBackend, FieldBackend, FieldProblem};
use marcopolo::grid::CellGrid;
use marcopolo::plan::deploy::PlanContext;
use marcopolo::plan::task::plan_task;
use marcopolo::plan::{shortest_route, GridSearch};
use marcopolo::service::proto::field_service_client::FieldServiceClient;
use marcopolo::service::proto::{self, ComputeFieldsRequest, PlanPathRequest, WorldSnapshot};
use marcopolo::service::{snapshot_of, Limits, ServiceConfig};
use service_common::{figure2, good, request, start};
use tonic::transport::Channel;
use tonic::Code;
use tonic_types::StatusExt;

mod service_common;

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

/// The field a status's `BadRequest` detail names first.
fn violated_field(status: &tonic::Status) -> String {
    let details = status.get_error_details();
    let bad = details.bad_request().expect("BadRequest details");
    bad.field_violations[0].field.clone()
}

fn point(x: f32, y: f32) -> Option<proto::Point> {
    Some(proto::Point { x, y })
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
    let details = status.get_error_details();
    if code == Code::InvalidArgument {
        let bad = details.bad_request().expect("BadRequest details");
        assert!(
            bad.field_violations.iter().any(|v| v.field.contains(field)),
            "{:?}",
            bad.field_violations
        );
    }
    if code == Code::ResourceExhausted {
        // The field to change and the limit, for a client to act on.
        let quota = details.quota_failure().expect("QuotaFailure details");
        assert_eq!(quota.violations.len(), 1, "{quota:?}");
        assert_eq!(quota.violations[0].subject, field);
        assert!(
            quota.violations[0]
                .description
                .contains("over the limit of"),
            "{quota:?}"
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
            max_lines: 1 << 20,
            ..Limits::default()
        },
        ..ServiceConfig::default()
    })
    .await;
    let c = &mut server.client;
    // Each edit of the good snapshot, the code it gets and the field named.
    type Edit = fn(&mut WorldSnapshot);
    let cases: Vec<(Edit, Code, &str)> = vec![
        (
            |s| s.sensors[0].position = point(f32::NAN, 1.0),
            Code::InvalidArgument,
            "sensors[0].position.x",
        ),
        (
            |s| s.area.as_mut().unwrap().vertices[1].y = f32::INFINITY,
            Code::InvalidArgument,
            "area.vertices[1].y",
        ),
        (
            |s| s.sensors[2].radius = -1.0,
            Code::InvalidArgument,
            "sensors[2].radius",
        ),
        (
            |s| s.sensors[3].radius = 0.0,
            Code::InvalidArgument,
            "sensors[3].radius",
        ),
        (
            |s| s.area.as_mut().unwrap().vertices.clear(),
            Code::InvalidArgument,
            "area.vertices",
        ),
        (
            |s| s.area.as_mut().unwrap().vertices.swap(1, 2),
            Code::InvalidArgument,
            "area.vertices",
        ),
        (
            |s| {
                s.obstacles[0]
                    .vertices
                    .insert(2, proto::Point { x: 50.0, y: 47.0 })
            },
            Code::InvalidArgument,
            "obstacles[0].vertices",
        ),
        (
            |s| s.sensors[0].position = point(-50.0, 10.0),
            Code::InvalidArgument,
            "sensors[0].position",
        ),
        (
            |s| s.tracks[0].detections[1].sensor = 99,
            Code::InvalidArgument,
            "tracks[0].detections[1].sensor",
        ),
        (
            |s| s.tracks[0].detections.truncate(1),
            Code::InvalidArgument,
            "tracks[0].detections",
        ),
        (
            |s| s.grid.as_mut().unwrap().cell = 0.0,
            Code::InvalidArgument,
            "grid.cell",
        ),
        (
            |s| s.grid.as_mut().unwrap().cell = 0.01,
            Code::ResourceExhausted,
            "grid.cell",
        ),
        (
            |s| s.sensors.extend(std::iter::repeat_n(s.sensors[0], 20)),
            Code::ResourceExhausted,
            "sensors",
        ),
        (
            |s| s.sensors[0].kind = 0,
            Code::InvalidArgument,
            "sensors[0].kind",
        ),
        (
            |s| s.coverage.as_mut().unwrap().k = Some(0),
            Code::InvalidArgument,
            "coverage.k",
        ),
        (|s| s.grid = None, Code::InvalidArgument, "grid"),
        (
            |s| {
                let cov = s.coverage.as_mut().unwrap();
                (cov.n_theta, cov.n_rho) = (Some(4096), Some(4096));
            },
            Code::ResourceExhausted,
            "coverage.n_theta x coverage.n_rho",
        ),
        (
            |s| s.pursuit.as_mut().unwrap().strategy = 9,
            Code::InvalidArgument,
            "pursuit.strategy",
        ),
        (
            |s| s.investigation.as_mut().unwrap().sweep_spacing = Some(f32::NAN),
            Code::InvalidArgument,
            "investigation.sweep_spacing",
        ),
        (
            |s| s.pursuit.as_mut().unwrap().capture = 7,
            Code::InvalidArgument,
            "pursuit.capture",
        ),
        (|s| s.time = f64::NAN, Code::InvalidArgument, "time"),
        (|s| s.time = f64::INFINITY, Code::InvalidArgument, "time"),
        (
            |s| s.time = f64::NEG_INFINITY,
            Code::InvalidArgument,
            "time",
        ),
        // figure2's track was last seen at t = 12.
        (|s| s.time = 11.5, Code::InvalidArgument, "time"),
        (|s| s.time = -1.0, Code::InvalidArgument, "time"),
        (
            |s| s.coverage.as_mut().unwrap().epsilon = Some(0.99999999),
            Code::InvalidArgument,
            "coverage.epsilon",
        ),
        (
            |s| s.coverage.as_mut().unwrap().ctarget_half_angle_deg = Some(89.99999999),
            Code::InvalidArgument,
            "coverage.ctarget_half_angle_deg",
        ),
        (
            |s| s.sensors[1].speed = 1e-40,
            Code::InvalidArgument,
            "sensors[1].speed",
        ),
        (
            |s| s.sensors[4].mode = 42,
            Code::InvalidArgument,
            "sensors[4].mode",
        ),
        (
            |s| s.coverage.as_mut().unwrap().hypothesis_angles = Some(0),
            Code::InvalidArgument,
            "coverage.hypothesis_angles",
        ),
        (
            |s| s.grid.as_mut().unwrap().max_memory_mib = Some(0),
            Code::InvalidArgument,
            "grid.max_memory_mib",
        ),
        (
            |s| s.grid.as_mut().unwrap().max_memory_mib = Some(1 << 20),
            Code::ResourceExhausted,
            "grid.max_memory_mib",
        ),
        (
            |s| s.tracks.extend(std::iter::repeat_n(s.tracks[0].clone(), 5)),
            Code::ResourceExhausted,
            "tracks",
        ),
        (
            |s| {
                s.coverage.as_mut().unwrap().heading_prior = Some(proto::HeadingPrior {
                    direction_deg: 30.0,
                    spread_deg: 0.0,
                })
            },
            Code::InvalidArgument,
            "coverage.heading_prior.spread_deg",
        ),
        (
            |s| s.reward.as_mut().unwrap().w_d = Some(0.0),
            Code::InvalidArgument,
            "reward.w_d",
        ),
    ];
    for (edit, code, field) in cases {
        expect_refusal(c, edit, code, field).await;
    }
    // A bad time is refused by every RPC, not only ComputeFields: Deploy
    // would otherwise plan an investigation against a clock in the past.
    for time in [f64::NAN, f64::INFINITY, 5.0] {
        let mut snap = good();
        snap.time = time;
        let deploy = c
            .deploy(proto::DeployRequest {
                snapshot: Some(snap.clone()),
                target: 1,
                busy: vec![],
            })
            .await
            .expect_err("Deploy took a bad time");
        let plan = c
            .plan_path(PlanPathRequest {
                snapshot: Some(snap),
                sensor: 0,
                goal: point(180.0, 140.0),
                cost: proto::PathCost::Length.into(),
                ..Default::default()
            })
            .await
            .expect_err("PlanPath took a bad time");
        for status in [deploy, plan] {
            assert_eq!(status.code(), Code::InvalidArgument, "{}", status.message());
            assert_eq!(violated_field(&status), "time", "{}", status.message());
            assert!(
                status.message().starts_with("time: "),
                "{}",
                status.message()
            );
        }
    }
    let pt = |x, y| Some(proto::Point { x, y });
    // Deploy: a busy id that is no sensor.
    let status = c
        .deploy(proto::DeployRequest {
            snapshot: Some(good()),
            target: 1,
            busy: vec![42],
        })
        .await
        .expect_err("busy 42 accepted");
    assert_eq!(status.code(), Code::InvalidArgument);
    assert_eq!(violated_field(&status), "busy");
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
                ..Default::default()
            })
            .await
            .expect_err("accepted");
        assert_eq!(status.code(), Code::InvalidArgument, "{}", status.message());
        assert_eq!(violated_field(&status), field);
    }
    let ok = c
        .plan_path(PlanPathRequest {
            snapshot: Some(good()),
            sensor: 0,
            goal: pt(180.0, 140.0),
            ..Default::default()
        })
        .await
        .unwrap();
    assert!(ok.into_inner().found);
    server.stop().await;
}

/// Regression: the message read `field: field: problem` once the field was
/// prefixed again, and the `BadRequest` violation's description repeated
/// the field its `field` already gives.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_refusal_names_its_field_exactly_once() {
    let mut server = start(ServiceConfig::default()).await;
    type Edit = fn(&mut WorldSnapshot);
    let cases: Vec<(Edit, &str)> = vec![
        (
            |s| s.sensors[1].position = point(f32::NAN, 1.0),
            "sensors[1].position.x",
        ),
        (
            |s| s.area.as_mut().unwrap().vertices[1].y = f32::INFINITY,
            "area.vertices[1].y",
        ),
        (|s| s.grid.as_mut().unwrap().cell = 0.0, "grid.cell"),
        (|s| s.sensors[0].kind = 0, "sensors[0].kind"),
        (
            |s| s.tracks[0].detections[1].sensor = 99,
            "tracks[0].detections[1].sensor",
        ),
        (
            |s| s.investigation.as_mut().unwrap().sweep_spacing = Some(f32::NAN),
            "investigation.sweep_spacing",
        ),
        (|s| s.time = f64::NAN, "time"),
    ];
    for (edit, field) in cases {
        let mut snap = good();
        edit(&mut snap);
        let status = server
            .client
            .compute_fields(request(snap))
            .await
            .expect_err("the bad snapshot was accepted");
        assert_eq!(status.code(), Code::InvalidArgument, "{}", status.message());
        let message = status.message();
        assert_eq!(message.matches(field).count(), 1, "{message}");
        let details = status.get_error_details();
        let violations = &details
            .bad_request()
            .expect("BadRequest details")
            .field_violations;
        assert_eq!(violations.len(), 1, "{violations:?}");
        assert_eq!(violations[0].field, field);
        let description = &violations[0].description;
        assert!(!description.contains(field), "{description}");
        assert_eq!(message, format!("{field}: {description}"));
    }
    server.stop().await;
}

/// A target id beyond TOML's i64 was refused when snapshots went through
/// scenario text; the typed conversion refuses it too, by name.
#[test]
fn a_target_id_no_scenario_file_can_hold_is_refused() {
    let mut snap = good();
    snap.tracks[0].target = u64::MAX;
    let e = marcopolo::service::scenario_from_snapshot(&snap, &Limits::default()).unwrap_err();
    match e {
        marcopolo::service::SnapshotError::Invalid { field, .. } => {
            assert_eq!(field, "tracks[0].target")
        }
        other => panic!("{other:?}"),
    }
    snap.tracks[0].target = i64::MAX as u64;
    assert!(marcopolo::service::scenario_from_snapshot(&snap, &Limits::default()).is_ok());
}

#[test]
fn the_capture_rule_round_trips_through_a_snapshot() {
    use marcopolo::service::scenario_from_snapshot;
    use marcopolo::world::CaptureRule;
    let mut s = figure2();
    for rule in [CaptureRule::Observed, CaptureRule::Any] {
        s.plan.pursuit.capture = rule;
        let snap = snapshot_of(&s, &s.world, 30.0);
        let expected = match rule {
            CaptureRule::Any => proto::CaptureRule::Any,
            CaptureRule::Observed => proto::CaptureRule::Observed,
        };
        assert_eq!(snap.pursuit.as_ref().unwrap().capture, expected as i32);
        let back = scenario_from_snapshot(&snap, &Limits::default()).unwrap();
        assert_eq!(back.plan, s.plan, "{rule:?}");
        // And back again, byte for byte.
        assert_eq!(snapshot_of(&back, &back.world, 30.0), snap);
    }
    // Unset (0) is the scenario format's default, "any".
    let mut snap = snapshot_of(&s, &s.world, 30.0);
    snap.pursuit.as_mut().unwrap().capture = 0;
    let back = scenario_from_snapshot(&snap, &Limits::default()).unwrap();
    assert_eq!(back.plan.pursuit.capture, CaptureRule::Any);
    // A scenario file's "observed" reaches the snapshot.
    let text = std::fs::read_to_string(service_common::FIGURE2)
        .unwrap()
        .replace(
            "capture_radius = 3.0",
            "capture_radius = 3.0\ncapture = \"observed\"",
        );
    let file = marcopolo::world::Scenario::from_toml_str(&text, "observed").unwrap();
    let snap = snapshot_of(&file, &file.world, 0.0);
    assert_eq!(
        snap.pursuit.unwrap().capture,
        proto::CaptureRule::Observed as i32
    );
}

#[test]
fn a_snapshot_time_before_the_tracks_is_raised_to_the_last_detection() {
    let s = figure2();
    // figure2's track 1 was last seen at t = 12.
    assert_eq!(snapshot_of(&s, &s.world, 0.0).time, 12.0);
    assert_eq!(snapshot_of(&s, &s.world, 40.0).time, 40.0);
    let mut bare = s.world.clone();
    bare.tracks.clear();
    assert_eq!(snapshot_of(&s, &bare, 0.0).time, 0.0);
    // At exactly the last detection the snapshot is valid.
    assert!(marcopolo::service::scenario_from_snapshot(&good(), &Limits::default()).is_ok());
}

#[test]
fn a_snapshot_whose_boundary_no_target_could_enter_is_still_valid() {
    // The service simulates no targets: an obstacle over the whole area is
    // no reason to refuse a snapshot (a scenario file with targets is refused).
    let mut snap = good();
    snap.sensors
        .retain(|x| x.kind == proto::SensorKind::Uav as i32);
    snap.tracks.clear();
    // A convex area (figure2's is not) and an obstacle equal to it.
    let hull = proto::Polygon {
        vertices: [(0.0, 0.0), (200.0, 0.0), (200.0, 150.0), (0.0, 150.0)]
            .iter()
            .map(|&(x, y)| proto::Point { x, y })
            .collect(),
    };
    snap.area = Some(hull.clone());
    snap.obstacles = vec![hull];
    let s = marcopolo::service::scenario_from_snapshot(&snap, &Limits::default()).unwrap();
    assert_eq!(s.targets.count, 0);
    assert!(s.targets.entry.is_empty());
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
    assert_eq!(reply.task(), proto::Task::Investigate);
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
    let channel = server.channel().await;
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

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn deploy_pursues_a_fully_observed_track_as_plan_task_does() {
    let mut server = start(ServiceConfig::default()).await;
    let mut snap = good();
    snap.time = 20.0;
    // A third distinct detector makes track 1 fully observed (k = 3).
    snap.tracks[0].detections.push(proto::Detection {
        t: 18.0,
        position: Some(proto::Point { x: 107.0, y: 52.0 }),
        sensor: 2,
    });
    let reply = server
        .client
        .deploy(proto::DeployRequest {
            snapshot: Some(snap.clone()),
            target: 1,
            busy: vec![0],
        })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(reply.task(), proto::Task::Pursue);
    // In process, on the same snapshot.
    let s = marcopolo::service::scenario_from_snapshot(&snap, &Limits::default()).unwrap();
    let grid = CellGrid::new(&s);
    let problem = FieldProblem::new(&s, &grid);
    let fields = CpuBackend::new().compute(&problem).unwrap();
    let ctx = PlanContext::for_scenario(&s, &grid, &problem, &fields);
    let mut busy = vec![false; s.world.sensors.len()];
    busy[0] = true;
    let plan = plan_task(&ctx, &mut GridSearch::new(grid.shape.len()), 1, &busy, 20.0)
        .unwrap()
        .expect("the track needs a pursuer");
    let a = plan.assignment().expect("a UGV can pursue");
    assert_eq!(reply.chosen, Some(a.sensor as u32));
    assert_ne!(a.sensor, 0, "a busy sensor was chosen");
    assert_eq!(
        s.world.sensors[a.sensor].kind,
        marcopolo::world::SensorKind::Ugv
    );
    let xy = |p: &[proto::Point]| p.iter().map(|p| (p.x, p.y)).collect::<Vec<_>>();
    let exact = |p: &[glam::Vec2]| p.iter().map(|p| (p.x, p.y)).collect::<Vec<_>>();
    assert_eq!(xy(&reply.path), exact(&a.path));
    assert_eq!(xy(&reply.waypoints), exact(&a.waypoints));
    assert_eq!((reply.reward, reply.length), (a.reward, a.length));
    assert!(!reply.waypoints.is_empty());
    for c in &reply.candidates {
        let ugv = s.world.sensors[c.sensor as usize].kind == marcopolo::world::SensorKind::Ugv;
        assert_eq!(c.eligible, ugv && c.sensor != 0, "{c:?}");
    }
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_path_by_length_is_the_shortest_route_and_can_snap_its_goal() {
    let mut server = start(ServiceConfig::default()).await;
    let s = figure2();
    let grid = CellGrid::new(&s);
    // A goal inside an obstacle: refused as it is, accepted when snapped.
    let blocked = s.world.obstacles[0].vertices().iter().sum::<glam::Vec2>()
        / s.world.obstacles[0].vertices().len() as f32;
    let ask = |cost: proto::PathCost, snap: bool| PlanPathRequest {
        snapshot: Some(good()),
        sensor: 0,
        goal: Some(proto::Point {
            x: blocked.x,
            y: blocked.y,
        }),
        cost: cost.into(),
        nearest_free_goal: snap,
    };
    let status = server
        .client
        .plan_path(ask(proto::PathCost::Length, false))
        .await
        .expect_err("a goal in an obstacle was accepted");
    assert_eq!(status.code(), Code::InvalidArgument);
    assert_eq!(violated_field(&status), "goal");
    let reply = server
        .client
        .plan_path(ask(proto::PathCost::Length, true))
        .await
        .unwrap()
        .into_inner();
    assert!(reply.found);
    assert_eq!(reply.reward, 0.0);
    let sensor = &s.world.sensors[0];
    let local = shortest_route(
        &grid,
        &mut GridSearch::new(grid.shape.len()),
        sensor.kind,
        sensor.position,
        blocked,
    )
    .unwrap()
    .expect("a route exists");
    let xy: Vec<(f32, f32)> = reply.path.iter().map(|p| (p.x, p.y)).collect();
    let expected: Vec<(f32, f32)> = local.points.iter().map(|p| (p.x, p.y)).collect();
    assert_eq!(xy, expected);
    assert_eq!(reply.length, local.length);
    // The reward cost prices the same snapped goal differently, and an
    // unknown cost is named.
    let by_reward = server
        .client
        .plan_path(ask(proto::PathCost::Reward, true))
        .await
        .unwrap()
        .into_inner();
    assert!(by_reward.found && by_reward.reward != 0.0);
    let mut bad = ask(proto::PathCost::Length, true);
    bad.cost = 7;
    let status = server.client.plan_path(bad).await.expect_err("cost 7");
    assert_eq!(violated_field(&status), "cost");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reflection_lists_the_services_and_describes_field_service() {
    use prost::Message;
    let server = start(ServiceConfig::default()).await;
    let channel = server.channel().await;
    // v1 and v1alpha answer the same questions; both are in use by tools.
    macro_rules! ask {
        ($v:ident, $request:expr) => {{
            use tonic_reflection::pb::$v::{
                server_reflection_client::ServerReflectionClient,
                server_reflection_response::MessageResponse, ServerReflectionRequest,
            };
            let mut client = ServerReflectionClient::new(channel.clone());
            let request = ServerReflectionRequest {
                host: String::new(),
                message_request: Some($request),
            };
            let mut replies = client
                .server_reflection_info(tokio_stream::iter(vec![request]))
                .await
                .unwrap()
                .into_inner();
            match replies.message().await.unwrap().unwrap().message_response {
                Some(MessageResponse::ListServicesResponse(list)) => {
                    (list.service.into_iter().map(|s| s.name).collect(), vec![])
                }
                Some(MessageResponse::FileDescriptorResponse(files)) => {
                    (vec![], files.file_descriptor_proto)
                }
                other => panic!("unexpected reflection reply {other:?}"),
            }
        }};
    }
    use tonic_reflection::pb::v1::server_reflection_request::MessageRequest as V1;
    use tonic_reflection::pb::v1alpha::server_reflection_request::MessageRequest as V1a;
    let (v1, _): (Vec<String>, Vec<Vec<u8>>) = ask!(v1, V1::ListServices(String::new()));
    let (v1a, _): (Vec<String>, Vec<Vec<u8>>) = ask!(v1alpha, V1a::ListServices(String::new()));
    for list in [&v1, &v1a] {
        for name in ["marcopolo.v1.FieldService", "grpc.health.v1.Health"] {
            assert!(
                list.iter().any(|s| s == name),
                "{name} missing from {list:?}"
            );
        }
    }
    let (_, files): (Vec<String>, Vec<Vec<u8>>) = ask!(
        v1,
        V1::FileContainingSymbol("marcopolo.v1.FieldService".into())
    );
    let file = files
        .iter()
        .map(|b| prost_types::FileDescriptorProto::decode(b.as_slice()).unwrap())
        .find(|f| f.package() == "marcopolo.v1")
        .expect("the marcopolo.v1 file");
    let service = file
        .service
        .iter()
        .find(|s| s.name() == "FieldService")
        .unwrap();
    let methods: Vec<&str> = service.method.iter().map(|m| m.name()).collect();
    assert_eq!(
        methods,
        ["ComputeFields", "PlanPath", "Deploy", "Associate"]
    );
    let (_, files): (Vec<String>, Vec<Vec<u8>>) = ask!(
        v1alpha,
        V1a::FileContainingSymbol("marcopolo.v1.WorldSnapshot".into())
    );
    assert!(!files.is_empty());
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_server_timeout_ends_a_request_without_a_deadline_and_the_server_goes_on() {
    let mut server = start(ServiceConfig {
        request_timeout: Some(std::time::Duration::from_millis(300)),
        max_concurrent: 1,
        ..ServiceConfig::default()
    })
    .await;
    // About ten seconds of work: 1000 × 750 cells and 1440 × 2048 lines.
    let mut huge = good();
    huge.grid.as_mut().unwrap().cell = 0.2;
    let cov = huge.coverage.as_mut().unwrap();
    (cov.n_theta, cov.n_rho) = (Some(1440), Some(2048));
    let started = std::time::Instant::now();
    let status = server
        .client
        .compute_fields(request(huge))
        .await
        .expect_err("the server's timeout passed, yet an answer came");
    assert_eq!(status.code(), Code::Cancelled, "{status:?}");
    // The abandoned computation gives its only slot back when it stops; the
    // next request runs then, long before the huge one could have finished.
    let ok = server
        .client
        .compute_fields(ComputeFieldsRequest {
            snapshot: Some(good()),
            ..Default::default()
        })
        .await;
    assert!(ok.is_ok(), "{ok:?}");
    assert!(
        started.elapsed() < std::time::Duration::from_secs(3),
        "{:?}",
        started.elapsed()
    );
    server.stop().await;
}
