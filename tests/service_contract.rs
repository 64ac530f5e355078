//! The proto as the contract (issue 13, part 1): a field left unset takes
//! the scenario file's default, field by field; a snapshot with only an
//! area, a cell and sensors works; `snapshot_of` round-trips exactly;
//! Deploy honours sensor modes; errors say what a client can do.

use marcopolo::service::proto::{self, PlanPathRequest, WorldSnapshot};
use marcopolo::service::{scenario_from_snapshot, snapshot_of, Limits, ServiceConfig};
use marcopolo::world::Scenario;
use service_common::{good, start};
use tonic::Code;
use tonic_types::StatusExt;

mod service_common;

fn pt(x: f32, y: f32) -> proto::Point {
    proto::Point { x, y }
}

/// The least a snapshot must say: an area, a cell, sensors.
fn minimal() -> WorldSnapshot {
    let sensor = |kind: proto::SensorKind, x, y, radius, speed| proto::Sensor {
        kind: kind.into(),
        position: Some(pt(x, y)),
        radius,
        speed,
        ..Default::default()
    };
    WorldSnapshot {
        area: Some(proto::Polygon {
            vertices: vec![pt(0.0, 0.0), pt(100.0, 0.0), pt(100.0, 80.0), pt(0.0, 80.0)],
        }),
        grid: Some(proto::Grid {
            cell: 2.0,
            ..Default::default()
        }),
        sensors: vec![
            sensor(proto::SensorKind::Ugv, 20.0, 20.0, 10.0, 1.0),
            sensor(proto::SensorKind::Uav, 70.0, 50.0, 25.0, 3.0),
        ],
        ..Default::default()
    }
}

/// The same world as a scenario file, with `grid` keys added to `[grid]`
/// and `rest` (whole sections) after it. No targets: a snapshot has none.
fn file(grid: &str, rest: &str) -> Scenario {
    let text = format!(
        "[area]\npolygon = [[0.0, 0.0], [100.0, 0.0], [100.0, 80.0], [0.0, 80.0]]\n\
         [grid]\ncell = 2.0\n{grid}\n[targets]\ncount = 0\n{rest}\n\
         [[sensors]]\nkind = \"ugv\"\nposition = [20.0, 20.0]\nradius = 10.0\nspeed = 1.0\n\
         [[sensors]]\nkind = \"uav\"\nposition = [70.0, 50.0]\nradius = 25.0\nspeed = 3.0\n"
    );
    Scenario::from_toml_str(&text, "defaults").unwrap()
}

fn from(snap: &WorldSnapshot) -> Scenario {
    scenario_from_snapshot(snap, &Limits::default()).unwrap()
}

#[test]
fn a_snapshot_with_every_optional_field_unset_is_the_files_defaults() {
    let snap = minimal();
    assert!(snap.coverage.is_none() && snap.reward.is_none());
    assert!(snap.pursuit.is_none() && snap.investigation.is_none());
    // The whole scenario, every section's defaults included.
    assert_eq!(from(&snap), file("", ""));
    // Present but empty messages mean the same as absent ones.
    let mut empty = minimal();
    empty.coverage = Some(proto::Coverage::default());
    empty.reward = Some(proto::RewardWeights::default());
    empty.pursuit = Some(proto::Pursuit::default());
    empty.investigation = Some(proto::Investigation::default());
    assert_eq!(from(&empty), file("", ""));
}

#[test]
fn each_field_set_alone_keeps_every_other_default() {
    type Edit = fn(&mut WorldSnapshot);
    fn cov(s: &mut WorldSnapshot) -> &mut proto::Coverage {
        s.coverage.get_or_insert_with(Default::default)
    }
    fn reward(s: &mut WorldSnapshot) -> &mut proto::RewardWeights {
        s.reward.get_or_insert_with(Default::default)
    }
    fn pursuit(s: &mut WorldSnapshot) -> &mut proto::Pursuit {
        s.pursuit.get_or_insert_with(Default::default)
    }
    fn inv(s: &mut WorldSnapshot) -> &mut proto::Investigation {
        s.investigation.get_or_insert_with(Default::default)
    }
    // Each edit, and the same setting in the file: ([grid] keys, sections).
    let cases: Vec<(Edit, &str, &str)> = vec![
        (
            |s| s.grid.as_mut().unwrap().inflation = 0.5,
            "inflation = 0.5",
            "",
        ),
        (
            |s| s.grid.as_mut().unwrap().max_memory_mib = Some(1024),
            "max_memory_mib = 1024",
            "",
        ),
        (|s| cov(s).k = Some(4), "", "[coverage]\nk = 4"),
        (|s| cov(s).k = Some(1), "", "[coverage]\nk = 1"),
        (
            |s| cov(s).epsilon = Some(0.25),
            "",
            "[coverage]\nepsilon = 0.25",
        ),
        (
            |s| cov(s).n_theta = Some(90),
            "",
            "[coverage]\nn_theta = 90",
        ),
        (|s| cov(s).n_rho = Some(256), "", "[coverage]\nn_rho = 256"),
        (
            |s| cov(s).min_area_coverage = 0.5,
            "",
            "[coverage]\nmin_area_coverage = 0.5",
        ),
        (
            |s| cov(s).ctarget_apex_half_width = Some(1.5),
            "",
            "[coverage]\nctarget_apex_half_width = 1.5",
        ),
        (
            |s| cov(s).ctarget_half_angle_deg = Some(30.0),
            "",
            "[coverage]\nctarget_half_angle_deg = 30.0",
        ),
        (
            |s| cov(s).hypothesis_offsets = Some(5),
            "",
            "[coverage]\nhypotheses = [5, 17]",
        ),
        (
            |s| cov(s).hypothesis_angles = Some(7),
            "",
            "[coverage]\nhypotheses = [9, 7]",
        ),
        (
            |s| {
                cov(s).heading_prior = Some(proto::HeadingPrior {
                    direction_deg: 45.0,
                    spread_deg: 20.0,
                })
            },
            "",
            "[coverage]\nheading_prior = { direction_deg = 45.0, spread_deg = 20.0 }",
        ),
        (|s| reward(s).w_r = Some(2.0), "", "[reward]\nw_r = 2.0"),
        (|s| reward(s).w_r = Some(0.0), "", "[reward]\nw_r = 0.0"),
        (|s| reward(s).w_s = Some(0.5), "", "[reward]\nw_s = 0.5"),
        (|s| reward(s).w_d = Some(0.25), "", "[reward]\nw_d = 0.25"),
        (
            |s| reward(s).w_d_pursuit = Some(1.0),
            "",
            "[reward]\nw_d_pursuit = 1.0",
        ),
        (
            |s| pursuit(s).strategy = proto::PursuitStrategy::Intercept.into(),
            "",
            "[pursuit]\nstrategy = \"intercept\"",
        ),
        (
            |s| pursuit(s).capture_radius = Some(3.0),
            "",
            "[pursuit]\ncapture_radius = 3.0",
        ),
        (
            |s| pursuit(s).capture = proto::CaptureRule::Observed.into(),
            "",
            "[pursuit]\ncapture = \"observed\"",
        ),
        (
            |s| inv(s).sweep_timeout = Some(30.0),
            "",
            "[investigation]\nsweep_timeout = 30.0",
        ),
        (
            |s| inv(s).sweep_spacing = Some(1.5),
            "",
            "[investigation]\nsweep_spacing = 1.5",
        ),
    ];
    let defaults = file("", "");
    for (edit, grid, rest) in cases {
        let mut snap = minimal();
        edit(&mut snap);
        let expected = file(grid, rest);
        assert_ne!(expected, defaults, "{grid}{rest} changes nothing");
        assert_eq!(from(&snap), expected, "{grid}{rest}");
    }
}

#[test]
fn snapshot_of_round_trips_every_setting_exactly() {
    let base = file(
        "inflation = 0.3\nmax_memory_mib = 2048",
        "[coverage]\nk = 4\nepsilon = 0.15\nctarget_apex_half_width = 1.7\n\
         hypotheses = [5, 11]\nmin_area_coverage = 0.1\n\
         [reward]\nw_r = 0.3\nw_d = 0.07\n[pursuit]\nstrategy = \"intercept\"\n\
         capture_radius = 2.5\n[investigation]\nsweep_timeout = 45.5\n",
    );
    let same = |s: &Scenario| {
        let back = from(&snapshot_of(s, &s.world, 0.0));
        assert_eq!(
            (&back.world, &back.grid, &back.coverage, &back.plan),
            (&s.world, &s.grid, &s.coverage, &s.plan)
        );
    };
    same(&base);
    // Angles travel as degrees: every one must come back as the same f32
    // radians, 90° spreads (whose f32 radians exceed 90°) included.
    for i in 1..=179 {
        let deg = i as f64 * 0.5 + 0.0137 * (i % 7) as f64;
        let spread = (deg / 2.0).min(90.0);
        let mut s = base.clone();
        let text = format!(
            "[coverage]\nctarget_half_angle_deg = {}\n\
             heading_prior = {{ direction_deg = {}, spread_deg = {spread} }}",
            deg.min(89.9),
            deg * 3.1 - 200.0
        );
        let c = file("", &text).coverage;
        s.coverage.cone.half_angle = c.cone.half_angle;
        s.coverage.heading_prior = c.heading_prior;
        same(&s);
    }
    let mut s = base;
    s.coverage.heading_prior = file(
        "",
        "[coverage]\nheading_prior = { direction_deg = 0.0, spread_deg = 90.0 }",
    )
    .coverage
    .heading_prior;
    same(&s);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_minimal_snapshot_is_served() {
    let mut server = start(ServiceConfig::default()).await;
    let mut snap = minimal();
    // A small line space keeps this quick; the rest stays unset.
    snap.coverage = Some(proto::Coverage {
        n_theta: Some(36),
        n_rho: Some(64),
        ..Default::default()
    });
    let fields = server
        .client
        .compute_fields(service_common::request(snap.clone()))
        .await
        .unwrap()
        .into_inner();
    assert_eq!((fields.nx, fields.ny), (50, 40));
    assert_eq!(fields.gain.unwrap().shape, vec![2, 40, 50]);
    let path = server
        .client
        .plan_path(PlanPathRequest {
            snapshot: Some(snap),
            sensor: 0,
            goal: Some(pt(80.0, 60.0)),
            ..Default::default()
        })
        .await
        .unwrap()
        .into_inner();
    assert!(path.found);
    server.stop().await;
}

/// Deploy for target 1 of `snap`, the sensors in `modes` set to them.
async fn deploy(
    client: &mut proto::field_service_client::FieldServiceClient<tonic::transport::Channel>,
    snap: &WorldSnapshot,
    modes: &[(u32, proto::SensorMode)],
    busy: Vec<u32>,
) -> proto::DeployResponse {
    let mut snap = snap.clone();
    for &(j, mode) in modes {
        snap.sensors[j as usize].mode = mode.into();
    }
    client
        .deploy(proto::DeployRequest {
            snapshot: Some(snap),
            target: 1,
            busy,
        })
        .await
        .unwrap()
        .into_inner()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn deploy_honours_sensor_modes_as_the_game_does() {
    use proto::SensorMode::{Communicating, Investigating, Pursuing};
    let mut server = start(ServiceConfig::default()).await;
    let c = &mut server.client;
    // Investigation: an investigator or a pursuer is busy, others are not.
    let snap = good();
    let free = deploy(c, &snap, &[], vec![]).await;
    assert_eq!(free.task(), proto::Task::Investigate);
    let j = free.chosen.unwrap();
    for mode in [Investigating, Pursuing] {
        let reply = deploy(c, &snap, &[(j, mode)], vec![]).await;
        assert_ne!(reply.chosen, Some(j), "{mode:?}");
        assert!(!reply.candidates[j as usize].eligible);
        assert_eq!(reply, deploy(c, &snap, &[], vec![j]).await, "as if busy");
    }
    assert_eq!(deploy(c, &snap, &[(j, Communicating)], vec![]).await, free);
    // Pursuit (a third detector makes track 1 fully observed): a pursuer is
    // busy; an investigator is not, pursuit takes over, unless listed busy.
    let mut snap = good();
    snap.time = 20.0;
    snap.tracks[0].detections.push(proto::Detection {
        t: 18.0,
        position: Some(pt(107.0, 52.0)),
        sensor: 2,
    });
    let free = deploy(c, &snap, &[], vec![]).await;
    assert_eq!(free.task(), proto::Task::Pursue);
    let j = free.chosen.unwrap();
    assert_eq!(deploy(c, &snap, &[(j, Investigating)], vec![]).await, free);
    let pursuing = deploy(c, &snap, &[(j, Pursuing)], vec![]).await;
    assert_ne!(pursuing.chosen, Some(j));
    assert_eq!(pursuing.candidates[j as usize].reason, "already pursuing");
    assert_eq!(
        pursuing,
        deploy(c, &snap, &[(j, Investigating)], vec![j]).await
    );
    // A track that needs nothing: TASK_NONE, nobody chosen.
    let mut snap = good();
    snap.coverage.as_mut().unwrap().k = Some(4);
    let none = deploy(c, &snap, &[], vec![]).await;
    assert_eq!(none.task(), proto::Task::None);
    assert_eq!((none.chosen, none.candidates.len()), (None, 0));
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn errors_say_what_a_client_can_do() {
    let mut server = start(ServiceConfig::default()).await;
    let c = &mut server.client;
    let ask = |sensor: u32, goal: proto::Point, nearest_free_goal| PlanPathRequest {
        snapshot: Some(good()),
        sensor,
        goal: Some(goal),
        cost: proto::PathCost::Length.into(),
        nearest_free_goal,
    };
    // An unknown sensor: the valid range, inclusive (figure2 has 10).
    let status = c
        .plan_path(ask(99, pt(10.0, 10.0), false))
        .await
        .unwrap_err();
    assert_eq!(
        status.message(),
        "unknown sensor id 99 (the valid ids are 0 to 9)"
    );
    let status = c
        .deploy(proto::DeployRequest {
            snapshot: Some(good()),
            target: 1,
            busy: vec![10],
        })
        .await
        .unwrap_err();
    assert_eq!(
        status.message(),
        "busy: unknown sensor id 10 (the valid ids are 0 to 9)"
    );
    // A goal off the free cells: its coordinates and the nearest free cell,
    // the one `nearest_free_goal` would go to.
    let s = service_common::figure2();
    let o = s.world.obstacles[0].vertices();
    let blocked = o.iter().sum::<glam::Vec2>() / o.len() as f32;
    for (goal, place) in [
        (pt(blocked.x, blocked.y), "is not on a free cell for a ugv"),
        (pt(500.0, 10.0), "lies outside the grid"),
    ] {
        let status = c.plan_path(ask(0, goal, false)).await.unwrap_err();
        let snapped = c.plan_path(ask(0, goal, true)).await.unwrap().into_inner();
        let end = snapped.path.last().unwrap();
        assert_eq!(
            status.message(),
            format!(
                "goal ({}, {}) {place}; the nearest free cell for a ugv has centre ({}, {})",
                goal.x, goal.y, end.x, end.y
            )
        );
    }
    // RESOURCE_EXHAUSTED names the field and the limit, in the message and
    // in a QuotaFailure.
    let mut snap = good();
    snap.grid.as_mut().unwrap().cell = 0.01;
    let status = c
        .compute_fields(service_common::request(snap))
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::ResourceExhausted);
    // 0.01 in f32 is a little less: 20001 x 15001 cells.
    let expected = "a cell of 0.01 m gives 20001 x 15001 = 300035001 cells, over the limit of \
                    1048576 cells";
    assert_eq!(status.message(), format!("grid.cell: {expected}"));
    let details = status.get_error_details();
    let quota = &details.quota_failure().unwrap().violations[0];
    assert_eq!(
        (quota.subject.as_str(), quota.description.as_str()),
        ("grid.cell", expected)
    );
    server.stop().await;
}
