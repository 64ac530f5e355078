//! Thousands of random snapshots, valid and not, sent to an in-process
//! server through all three RPCs: every answer is OK or a client error
//! (INVALID_ARGUMENT, RESOURCE_EXHAUSTED), never INTERNAL or a dropped
//! connection, and the server answers a good request at the end.

use marcopolo::service::proto::{self, WorldSnapshot};
use marcopolo::service::ServiceConfig;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use service_common::{good, start};
use tonic::Code;

mod service_common;

/// figure2 on a coarse grid and line space: a valid request costs about a millisecond.
fn base() -> WorldSnapshot {
    let mut snap = good();
    snap.time = 30.0;
    snap.grid.as_mut().unwrap().cell = 8.0;
    let cov = snap.coverage.as_mut().unwrap();
    cov.n_theta = Some(24);
    cov.n_rho = Some(48);
    snap
}

/// One edit of one field: which field (`what`), and a float and an integer
/// to put there.
#[derive(Debug, Clone)]
struct Edit {
    what: u8,
    x: f32,
    n: u32,
}

fn float() -> impl Strategy<Value = f32> {
    prop_oneof![
        6 => -20.0f32..220.0,
        1 => any::<f32>(),
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(0.0f32),
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    (0u8..26, float(), any::<u32>()).prop_map(|(what, x, n)| Edit { what, x, n })
}

fn vertex(vs: &mut [proto::Point], n: u32) -> Option<&mut proto::Point> {
    let len = vs.len();
    (len > 0).then(|| &mut vs[n as usize % len])
}

fn apply(snap: &mut WorldSnapshot, e: &Edit) {
    let Edit { what, x, n } = *e;
    let small = n % 16;
    let sensors = snap.sensors.len().max(1);
    let s = n as usize % sensors;
    match what {
        0 => {
            if let Some(v) = vertex(&mut snap.area.as_mut().unwrap().vertices, n) {
                v.x = x;
            }
        }
        1 => snap
            .area
            .as_mut()
            .unwrap()
            .vertices
            .truncate(small as usize % 5),
        2 => {
            if let Some(o) = snap.obstacles.first_mut() {
                if let Some(v) = vertex(&mut o.vertices, n) {
                    v.y = x;
                }
            }
        }
        3 => {
            if let Some(z) = snap.comm_zones.first_mut() {
                z.vertices.reverse();
                if let Some(v) = vertex(&mut z.vertices, n) {
                    v.x = x;
                }
            }
        }
        4 => {
            if let Some(p) = snap.sensors.get_mut(s).and_then(|s| s.position.as_mut()) {
                p.x = x;
            }
        }
        5 => {
            if let Some(sensor) = snap.sensors.get_mut(s) {
                sensor.radius = x;
            }
        }
        6 => {
            if let Some(sensor) = snap.sensors.get_mut(s) {
                sensor.speed = x;
            }
        }
        7 => {
            if let Some(sensor) = snap.sensors.get_mut(s) {
                sensor.kind = (n % 4) as i32;
            }
        }
        8 => snap.grid.as_mut().unwrap().cell = x / 10.0,
        9 => snap.grid.as_mut().unwrap().inflation = x / 10.0,
        10 => snap.coverage.as_mut().unwrap().k = Some(small),
        11 => snap.coverage.as_mut().unwrap().epsilon = Some(x / 100.0),
        12 => snap.coverage.as_mut().unwrap().n_theta = Some(n % 100_000),
        13 => snap.coverage.as_mut().unwrap().n_rho = Some(n),
        14 => {
            if let Some(d) = snap
                .tracks
                .first_mut()
                .and_then(|t| t.detections.first_mut())
            {
                d.t = x as f64;
            }
        }
        15 => {
            if let Some(d) = snap
                .tracks
                .first_mut()
                .and_then(|t| t.detections.last_mut())
            {
                d.sensor = small;
            }
        }
        16 => {
            if let Some(p) = snap
                .tracks
                .first_mut()
                .and_then(|t| t.detections.first_mut())
                .and_then(|d| d.position.as_mut())
            {
                p.y = x;
            }
        }
        17 => {
            if let Some(t) = snap.tracks.first_mut() {
                t.detections.truncate(small as usize % 3);
            }
        }
        18 => {
            if let Some(mut extra) = snap.sensors.first().cloned() {
                extra.position = Some(proto::Point { x, y: x * 0.5 });
                snap.sensors.push(extra);
            }
        }
        19 => snap.sensors.truncate(small as usize % 3),
        20 => snap.reward.as_mut().unwrap().w_d = Some(x),
        21 => {
            let p = snap.pursuit.as_mut().unwrap();
            p.capture_radius = Some(x);
            p.strategy = (n % 4) as i32;
        }
        22 => snap.investigation.as_mut().unwrap().sweep_spacing = Some(x / 10.0),
        23 => {
            let c = snap.coverage.as_mut().unwrap();
            c.hypothesis_offsets = Some(n % 64);
            c.ctarget_half_angle_deg = Some(x as f64);
        }
        24 => snap.time = x as f64,
        _ => snap.tracks.push(proto::Track {
            target: n as u64 % 4,
            detections: snap
                .tracks
                .first()
                .map(|t| t.detections.clone())
                .unwrap_or_default(),
        }),
    }
}

#[test]
fn random_snapshots_get_ok_or_a_client_error_and_the_server_goes_on() {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let server = runtime.block_on(start(ServiceConfig::default()));
    let client = server.client.clone();
    let base = base();
    let codes = std::cell::RefCell::new(std::collections::BTreeMap::<String, u32>::new());
    let mut runner = TestRunner::new(Config {
        cases: 2000,
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = (prop::collection::vec(edit(), 0..4), 0u8..3, any::<u32>());
    runner
        .run(&strategy, |(edits, rpc, n)| {
            let mut snap = base.clone();
            for e in &edits {
                apply(&mut snap, e);
            }
            let mut c = client.clone();
            let answer = runtime.block_on(async move {
                match rpc {
                    0 => c
                        .compute_fields(proto::ComputeFieldsRequest {
                            snapshot: Some(snap),
                            gain: true,
                            p_r: true,
                            ..Default::default()
                        })
                        .await
                        .map(|_| ()),
                    1 => c
                        .plan_path(proto::PlanPathRequest {
                            snapshot: Some(snap),
                            sensor: n % 12,
                            goal: Some(proto::Point {
                                x: (n % 230) as f32,
                                y: (n / 230 % 170) as f32,
                            }),
                            cost: (n % 3) as i32,
                            nearest_free_goal: n % 2 == 0,
                        })
                        .await
                        .map(|_| ()),
                    _ => c
                        .deploy(proto::DeployRequest {
                            snapshot: Some(snap),
                            target: (n % 3) as u64,
                            busy: vec![n % 14],
                        })
                        .await
                        .map(|_| ()),
                }
            });
            let code = answer.err().map_or(Code::Ok, |s| s.code());
            *codes.borrow_mut().entry(format!("{code:?}")).or_default() += 1;
            prop_assert!(
                matches!(
                    code,
                    Code::Ok | Code::InvalidArgument | Code::ResourceExhausted
                ),
                "{code:?} for edits {edits:?}, rpc {rpc}"
            );
            Ok(())
        })
        .unwrap();
    let codes = codes.into_inner();
    println!("answers: {codes:?}");
    // Both kinds of answer occurred: the generator makes valid and invalid requests.
    assert!(codes.get("Ok").copied().unwrap_or(0) > 100, "{codes:?}");
    assert!(
        codes.get("InvalidArgument").copied().unwrap_or(0) > 100,
        "{codes:?}"
    );
    let mut c = client.clone();
    let good = base.clone();
    let last = runtime.block_on(async move {
        c.compute_fields(proto::ComputeFieldsRequest {
            snapshot: Some(good),
            ..Default::default()
        })
        .await
    });
    assert!(last.is_ok());
    runtime.block_on(server.stop());
}
