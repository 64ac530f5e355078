//! `ComputeFields` replies over loopback: both field encodings carry the
//! in-process numbers bit for bit, an unknown encoding is refused by name,
//! the server's grid cache never answers one map with another's grid, and
//! `RemotePlanner` gets the in-process fields it asks for (the gain, and
//! P_R only when asked).

use marcopolo::fields::{cpu::CpuBackend, FieldBackend, FieldProblem, FieldSet};
use marcopolo::grid::CellGrid;
use marcopolo::plan::{LocalPlanner, Planner, Situation};
use marcopolo::service::proto::{self, ComputeFieldsRequest, FieldEncoding, WorldSnapshot};
use marcopolo::service::{scenario_from_snapshot, Limits, RemotePlanner, ServiceConfig};
use service_common::{figure2, good, request, start};
use tonic_types::StatusExt;

mod service_common;

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The fields of `snapshot` computed in this process.
fn local_fields(snapshot: &WorldSnapshot) -> FieldSet {
    let scenario = scenario_from_snapshot(snapshot, &Limits::default()).unwrap();
    let grid = CellGrid::new(&scenario);
    CpuBackend::new()
        .compute(&FieldProblem::new(&scenario, &grid))
        .unwrap()
}

/// A reply's field as f32s, from the member its encoding fills; the other
/// one must be empty.
fn values(field: Option<proto::Field>, encoding: FieldEncoding) -> Vec<f32> {
    let field = field.expect("the field was asked for");
    match encoding {
        FieldEncoding::LittleEndian => {
            assert!(field.values.is_empty(), "little-endian fills values too");
            assert!(field.little_endian_values.len().is_multiple_of(4));
            (field.little_endian_values.chunks_exact(4))
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect()
        }
        _ => {
            assert!(
                field.little_endian_values.is_empty(),
                "floats fill bytes too"
            );
            field.values
        }
    }
}

fn mask(values: &[f32]) -> Vec<u8> {
    values.iter().map(|&v| v as u8).collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_encoding_carries_the_in_process_fields_bit_for_bit() {
    let snapshot = good();
    let local = local_fields(&snapshot);
    assert!(local.n_tracks > 0, "the test needs P_R and C-target planes");
    assert!(local.gain.iter().any(|v| v.is_nan()), "and NaN gains");
    let mut server = start(ServiceConfig::default()).await;
    for encoding in [
        FieldEncoding::Unspecified,
        FieldEncoding::Floats,
        FieldEncoding::LittleEndian,
    ] {
        let reply = server
            .client
            .compute_fields(ComputeFieldsRequest {
                encoding: encoding.into(),
                ..request(snapshot.clone())
            })
            .await
            .unwrap()
            .into_inner();
        let shape = reply.gain.as_ref().unwrap().shape.clone();
        assert_eq!(shape, vec![local.n_sensors as u32, 75, 100]);
        assert_eq!(bits(&values(reply.gain, encoding)), bits(&local.gain));
        assert_eq!(bits(&values(reply.p_r, encoding)), bits(&local.p_r));
        let observation = values(reply.observation, encoding);
        assert_eq!(mask(&observation), local.observation);
        assert_eq!(mask(&values(reply.ctarget, encoding)), local.ctarget);
        assert_eq!(reply.p_track_k.to_bits(), local.p_track_k.to_bits());
    }
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_unknown_encoding_is_refused_naming_it_and_the_server_goes_on() {
    let mut server = start(ServiceConfig::default()).await;
    let status = server
        .client
        .compute_fields(ComputeFieldsRequest {
            encoding: 9,
            ..request(good())
        })
        .await
        .unwrap_err();
    assert_eq!(status.code(), tonic::Code::InvalidArgument);
    assert!(
        status.message().starts_with("encoding: "),
        "{}",
        status.message()
    );
    let details = status.get_error_details();
    let bad = details.bad_request().expect("BadRequest details");
    assert_eq!(bad.field_violations[0].field, "encoding");
    assert!(server.client.compute_fields(request(good())).await.is_ok());
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn maps_that_share_a_grid_shape_get_their_own_grids() {
    let a = good();
    let mut fewer_obstacles = good();
    fewer_obstacles.obstacles.pop();
    let mut fewer_zones = good();
    assert!(!fewer_zones.comm_zones.is_empty(), "the test needs a zone");
    fewer_zones.comm_zones.pop();
    let mut inflated = good();
    inflated.grid.as_mut().unwrap().inflation = 0.5;
    let mut server = start(ServiceConfig::default()).await;
    let mut gains = Vec::new();
    // Back and forth, more maps than the cache holds.
    for snapshot in [&a, &fewer_obstacles, &a, &fewer_zones, &inflated, &a] {
        let reply = server
            .client
            .compute_fields(request(snapshot.clone()))
            .await
            .unwrap()
            .into_inner();
        let gain = reply.gain.unwrap().values;
        assert_eq!(bits(&gain), bits(&local_fields(snapshot).gain));
        gains.push(bits(&gain));
    }
    // The maps really differ: a stale grid would have been caught.
    assert_ne!(gains[0], gains[1]);
    assert_ne!(gains[0], gains[3]);
    assert_ne!(gains[0], gains[4]);
    server.stop().await;
}

#[test]
fn a_remote_planner_gets_the_gain_and_p_r_only_when_asked_bit_for_bit() {
    let scenario = figure2();
    let grid = CellGrid::new(&scenario);
    let situation = Situation {
        scenario: &scenario,
        grid: &grid,
        world: &scenario.world,
        time: 0.0,
        stamp: None,
    };
    let mut local = LocalPlanner::new(CpuBackend::new());
    let local = local.fields(&situation).unwrap().clone();
    assert!(local.n_tracks > 0, "the test needs P_R planes");
    // The planner blocks on its own runtime: the server gets another one.
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let server = runtime.block_on(start(ServiceConfig::default()));
    let address = format!("http://{}", server.addr);
    let mut gain_only = RemotePlanner::connect(&address).unwrap();
    let fields = gain_only.fields(&situation).unwrap();
    assert_eq!(bits(&fields.gain), bits(&local.gain));
    assert_eq!(
        (fields.nx, fields.ny, fields.n_sensors),
        (local.nx, local.ny, local.n_sensors)
    );
    assert_eq!(fields.p_track_k.to_bits(), local.p_track_k.to_bits());
    assert_eq!(
        fields.area_coverage.to_bits(),
        local.area_coverage.to_bits()
    );
    assert!(fields.p_r.is_empty() && fields.n_tracks == 0);
    assert!(fields.ctarget.is_empty() && fields.observation.is_empty());
    let mut with_p_r = RemotePlanner::connect(&address).unwrap().asking_p_r(true);
    let fields = with_p_r.fields(&situation).unwrap();
    assert_eq!(bits(&fields.gain), bits(&local.gain));
    assert_eq!(bits(&fields.p_r), bits(&local.p_r));
    assert_eq!(fields.n_tracks, local.n_tracks);
    assert_eq!(bits(&fields.best_p_r()), bits(&local.best_p_r()));
    drop((gain_only, with_p_r));
    runtime.block_on(server.stop());
}
