//! The `Associate` RPC over loopback: the game's rule on a client's
//! detections, its defaults, and bad input named by field (the server goes
//! on serving).

use marcopolo::service::proto::{self, AssociateRequest, AssociationGate as GateMsg};
use marcopolo::service::{ServiceConfig, MAX_ASSOCIATION_DETECTIONS};
use marcopolo::tracking::{AssociationGate, Detection};
use rand::{Rng, SeedableRng};
use service_common::start;
use tonic::Code;
use tonic_types::StatusExt;

mod service_common;

fn det(t: f64, x: f32, y: f32, sensor: u32) -> proto::Detection {
    proto::Detection {
        t,
        position: Some(proto::Point { x, y }),
        sensor,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn crossing_targets_come_back_as_two_tracks() {
    let mut server = start(ServiceConfig::default()).await;
    // Two targets crossing at (50, 50) at t = 50 (the rule's own test case),
    // one earlier track given as track 4, detections out of time order.
    let existing = proto::Track {
        target: 4,
        detections: vec![det(0.0, 0.0, 50.0, 0), det(20.0, 20.0, 50.0, 1)],
    };
    let detections = vec![
        det(60.0, 50.0, 60.0, 5),
        det(0.0, 50.0, 0.0, 3),
        det(20.0, 50.0, 20.0, 4),
        det(60.0, 60.0, 50.0, 2),
    ];
    let reply = server
        .client
        .associate(AssociateRequest {
            tracks: vec![existing],
            detections,
            gate: None,
        })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(reply.track, vec![5, 5, 5, 4]);
    assert_eq!(reply.started, vec![false, true, false, false]);
    let sensors: Vec<Vec<u32>> = reply
        .tracks
        .iter()
        .map(|t| t.detections.iter().map(|d| d.sensor).collect())
        .collect();
    assert_eq!(sensors, vec![vec![0, 1, 2], vec![3, 4, 5]]);
    assert_eq!(reply.tracks[0].target, 4);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_rpc_is_the_libraries_rule_on_random_detections() {
    let mut server = start(ServiceConfig::default()).await;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(18);
    let gate_msg = GateMsg {
        target_speed_min: Some(0.5),
        target_speed_max: Some(2.0),
        detection_sigma: Some(0.5),
        gate_probability: Some(0.95),
        max_coast: Some(120.0),
    };
    let gate = AssociationGate::new([0.5, 2.0], 0.5, 0.95).with_max_coast(120.0);
    for _ in 0..5 {
        let detections: Vec<proto::Detection> = (0..200)
            .map(|_| {
                det(
                    rng.random_range(0.0..600.0),
                    rng.random_range(0.0..200.0),
                    rng.random_range(0.0..150.0),
                    rng.random_range(0..10),
                )
            })
            .collect();
        let local: Vec<Detection> = detections
            .iter()
            .map(|d| {
                let p = d.position.unwrap();
                Detection {
                    t: d.t,
                    position: glam::Vec2::new(p.x, p.y),
                    sensor: d.sensor as usize,
                }
            })
            .collect();
        let (tracks, outcome) = gate.associate_all(Vec::new(), &local);
        let reply = server
            .client
            .associate(AssociateRequest {
                tracks: vec![],
                detections,
                gate: Some(gate_msg),
            })
            .await
            .unwrap()
            .into_inner();
        let ids: Vec<u64> = outcome.iter().map(|a| a.track()).collect();
        assert_eq!(reply.track, ids);
        assert_eq!(reply.tracks.len(), tracks.len());
        assert!(
            tracks.len() > 1 && tracks.len() < 200,
            "{} tracks",
            tracks.len()
        );
    }
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_association_requests_name_their_field_and_the_server_goes_on() {
    let mut server = start(ServiceConfig::default()).await;
    let good = || AssociateRequest {
        tracks: vec![proto::Track {
            target: 1,
            detections: vec![det(0.0, 0.0, 0.0, 0), det(5.0, 5.0, 0.0, 1)],
        }],
        detections: vec![det(10.0, 10.0, 0.0, 2)],
        gate: None,
    };
    type Edit = fn(&mut AssociateRequest);
    let cases: Vec<(Edit, Code, &str)> = vec![
        (
            |r| r.detections[0].position.as_mut().unwrap().x = f32::NAN,
            Code::InvalidArgument,
            "detections[0].position.x",
        ),
        (
            |r| r.detections[0].t = f64::INFINITY,
            Code::InvalidArgument,
            "detections[0].t",
        ),
        (
            |r| r.detections[0].position = None,
            Code::InvalidArgument,
            "detections[0].position",
        ),
        (
            |r| r.tracks[0].detections[1].t = -1.0,
            Code::InvalidArgument,
            "tracks[0].detections[1].t",
        ),
        (
            |r| r.tracks[0].detections[1].sensor = 0,
            Code::InvalidArgument,
            "tracks[0].detections[1].sensor",
        ),
        (
            |r| r.tracks[0].target = u64::MAX,
            Code::InvalidArgument,
            "tracks[0].target",
        ),
        (
            |r| r.tracks[0].detections.clear(),
            Code::InvalidArgument,
            "tracks[0].detections",
        ),
        (
            |r| {
                let again = r.tracks[0].clone();
                r.tracks.push(again);
            },
            Code::InvalidArgument,
            "tracks[1].target",
        ),
        (
            |r| {
                r.gate = Some(GateMsg {
                    target_speed_min: Some(2.0),
                    target_speed_max: Some(1.0),
                    ..Default::default()
                })
            },
            Code::InvalidArgument,
            "gate.target_speed_max",
        ),
        (
            |r| {
                r.gate = Some(GateMsg {
                    gate_probability: Some(1.0),
                    ..Default::default()
                })
            },
            Code::InvalidArgument,
            "gate.gate_probability",
        ),
        (
            |r| {
                r.gate = Some(GateMsg {
                    detection_sigma: Some(-0.1),
                    ..Default::default()
                })
            },
            Code::InvalidArgument,
            "gate.detection_sigma",
        ),
        (
            |r| {
                r.gate = Some(GateMsg {
                    max_coast: Some(0.0),
                    ..Default::default()
                })
            },
            Code::InvalidArgument,
            "gate.max_coast",
        ),
        (
            |r| r.detections = vec![det(0.0, 0.0, 0.0, 0); MAX_ASSOCIATION_DETECTIONS as usize],
            Code::ResourceExhausted,
            "detections",
        ),
    ];
    for (edit, code, field) in cases {
        let mut req = good();
        edit(&mut req);
        let status = server.client.associate(req).await.unwrap_err();
        assert_eq!(status.code(), code, "{field}: {}", status.message());
        assert!(status.message().contains(field), "{}", status.message());
        if code == Code::InvalidArgument {
            let details = status.get_error_details();
            let violation = &details.bad_request().unwrap().field_violations[0];
            assert_eq!(violation.field, field);
        }
        // The server goes on: a good request right after is answered.
        let reply = server.client.associate(good()).await.unwrap().into_inner();
        assert_eq!(reply.track, vec![1]);
    }
    server.stop().await;
}
