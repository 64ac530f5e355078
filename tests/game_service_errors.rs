//! The GameService's refusals: a bad Step names its field and changes
//! nothing, a bad CreateGame names its field, games beyond `max_games`,
//! the idle timeout, and the token guard over the new service.

mod game_common;
mod service_common;

use game_common::*;
use marcopolo::service::proto::game_service_client::GameServiceClient;
use marcopolo::service::proto::{
    self, action::Action as A, CloseGameRequest, CreateGameRequest, StepRequest,
};
use marcopolo::service::ServiceConfig;
use marcopolo::service::{Security, Tokens};
use service_common::start;
use std::time::{Duration, Instant};
use tonic::Code;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bad_step_names_the_field_and_changes_nothing() {
    let server = start(ServiceConfig::default()).await;
    let mut c = client(&server).await;
    let stay = || A::Stay(proto::Stay {});
    let goto = |x: f32, y: f32| A::Goto(proto::Point { x, y });
    let cases: Vec<(Vec<proto::Action>, &str)> = vec![
        (vec![act(0, stay()), act(7, stay())], "actions[1].sensor"),
        (vec![act(0, stay()), act(2, stay())], "actions[1].sensor"),
        (vec![act(0, stay()), act(0, stay())], "actions[1].sensor"),
        (vec![act(0, stay())], "actions"),
        (
            vec![act(0, goto(f32::NAN, 1.0)), act(1, stay())],
            "actions[0].goto.x",
        ),
        (
            vec![act(0, goto(50.0, 50.0)), act(1, stay())],
            "actions[0].goto",
        ),
        (vec![act(0, stay()), act(1, A::Move(0))], "actions[1].move"),
        (vec![act(0, stay()), act(1, A::Move(9))], "actions[1].move"),
        (
            vec![
                proto::Action {
                    sensor: 0,
                    action: None,
                },
                act(1, stay()),
            ],
            "actions[0]",
        ),
    ];
    let good = |i: usize| {
        vec![
            act(0, A::Move(1 + (i % 8) as i32)),
            act(
                1,
                if i.is_multiple_of(2) {
                    goto(80.0, 20.0)
                } else {
                    stay()
                },
            ),
        ]
    };
    // The game that never got a bad step.
    let made = c
        .create_game(create(OPEN_FIELD, 3, vec![0, 1], 1.0))
        .await
        .unwrap()
        .into_inner();
    let mut expected = Vec::new();
    for i in 0..4 {
        let step = StepRequest {
            game_id: made.game_id.clone(),
            actions: good(i),
        };
        expected.push(c.step(step).await.unwrap().into_inner());
    }
    for (bad, field) in cases {
        let made = c
            .create_game(create(OPEN_FIELD, 3, vec![0, 1], 1.0))
            .await
            .unwrap()
            .into_inner();
        let id = made.game_id.clone();
        let mut got = Vec::new();
        for i in 0..4 {
            if i == 2 {
                let status = c
                    .step(StepRequest {
                        game_id: id.clone(),
                        actions: bad.clone(),
                    })
                    .await
                    .unwrap_err();
                assert_eq!(status.code(), Code::InvalidArgument, "{bad:?}: {status:?}");
                assert_eq!(field_of(&status), field, "{bad:?}: {}", status.message());
                assert!(status.message().starts_with(field), "{}", status.message());
            }
            got.push(
                c.step(StepRequest {
                    game_id: id.clone(),
                    actions: good(i),
                })
                .await
                .unwrap()
                .into_inner(),
            );
        }
        assert!(
            got == expected,
            "after the bad step {bad:?} the game went differently"
        );
        c.close_game(CloseGameRequest { game_id: id })
            .await
            .unwrap();
    }
    let status = c
        .step(StepRequest {
            game_id: "g999".into(),
            actions: vec![],
        })
        .await
        .unwrap_err();
    assert_eq!(
        (status.code(), field_of(&status)),
        (Code::NotFound, "game_id".to_string())
    );
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bad_create_names_the_field() {
    let server = start(ServiceConfig::default()).await;
    let mut c = client(&server).await;
    let mut cases: Vec<(CreateGameRequest, &str)> = vec![
        (create(OPEN_FIELD, 1, vec![0, 4], 1.0), "controlled[1]"),
        (create(OPEN_FIELD, 1, vec![2, 2], 1.0), "controlled[1]"),
        (create(OPEN_FIELD, 1, vec![0], 0.75), "decision_interval"),
        (
            create(OPEN_FIELD, 1, vec![0], f64::NAN),
            "decision_interval",
        ),
    ];
    let mut r = create(OPEN_FIELD, 1, vec![0], 1.0);
    r.observation = Some(proto::ObservationOptions {
        window: Some(0),
        ..Default::default()
    });
    cases.push((r, "observation.window"));
    let mut r = create(OPEN_FIELD, 1, vec![0], 1.0);
    r.reward = Some(proto::RewardOptions {
        w_d: Some(f64::INFINITY),
        ..Default::default()
    });
    cases.push((r, "reward.w_d"));
    let mut r = create(OPEN_FIELD, 1, vec![0], 1.0);
    r.scenario = None;
    cases.push((r, "scenario"));
    let mut r = create(OPEN_FIELD, 1, vec![0], 1.0);
    r.scenario = Some(proto::GameScenario {
        source: Some(proto::game_scenario::Source::ScenarioToml("[area]".into())),
    });
    cases.push((r, "scenario.scenario_toml"));
    let snapshot = |settings: &str, radius: f32| {
        let mut game = snapshot_game(OPEN_FIELD);
        let Some(proto::game_scenario::Source::Snapshot(g)) = &mut game.source else {
            unreachable!("snapshot_game makes the snapshot form")
        };
        g.settings_toml = settings.into();
        g.world.as_mut().unwrap().sensors[1].radius = radius;
        let mut r = create(OPEN_FIELD, 1, vec![0], 1.0);
        r.scenario = Some(game);
        r
    };
    cases.push((
        snapshot("[area]\npolygon = []", 8.0),
        "scenario.snapshot.settings_toml",
    ));
    cases.push((
        snapshot("[game]\ndt = -1.0", 8.0),
        "scenario.snapshot.settings_toml",
    ));
    cases.push((
        snapshot("", -1.0),
        "scenario.snapshot.world.sensors[1].radius",
    ));
    // Typed settings: a value, an unknown enum value, and both forms at once.
    let typed = |edit: &dyn Fn(&mut proto::SnapshotGame)| {
        let mut game = typed_snapshot_game(OPEN_FIELD);
        let Some(proto::game_scenario::Source::Snapshot(g)) = &mut game.source else {
            unreachable!("the snapshot form")
        };
        edit(g);
        let mut r = create(OPEN_FIELD, 1, vec![0], 1.0);
        r.scenario = Some(game);
        r
    };
    cases.push((
        typed(&|g| g.settings.as_mut().unwrap().game.as_mut().unwrap().dt = Some(-1.0)),
        "scenario.snapshot.settings.game.dt",
    ));
    cases.push((
        typed(&|g| g.settings.as_mut().unwrap().game.as_mut().unwrap().strategy = 99),
        "scenario.snapshot.settings.game.strategy",
    ));
    cases.push((
        typed(&|g| {
            g.settings.as_mut().unwrap().targets.as_mut().unwrap().speed =
                Some(proto::Range { min: 2.0, max: 1.0 })
        }),
        "scenario.snapshot.settings.targets.speed",
    ));
    cases.push((
        typed(&|g| g.settings_toml = "[game]\ndt = 1.0".into()),
        "scenario.snapshot.settings",
    ));
    for (r, field) in cases {
        let status = c.create_game(r).await.unwrap_err();
        assert_eq!(status.code(), Code::InvalidArgument, "{field}: {status:?}");
        assert_eq!(field_of(&status), field, "{}", status.message());
    }
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn games_beyond_the_limit_are_refused_until_one_is_closed() {
    let server = start(with_games(2, Duration::from_secs(600))).await;
    let mut c = client(&server).await;
    let a = c
        .create_game(create(OPEN_FIELD, 1, vec![], 1.0))
        .await
        .unwrap()
        .into_inner();
    c.create_game(create(OPEN_FIELD, 2, vec![], 1.0))
        .await
        .unwrap();
    let status = c
        .create_game(create(OPEN_FIELD, 3, vec![], 1.0))
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::ResourceExhausted, "{status:?}");
    c.close_game(CloseGameRequest {
        game_id: a.game_id.clone(),
    })
    .await
    .unwrap();
    c.create_game(create(OPEN_FIELD, 3, vec![], 1.0))
        .await
        .unwrap();
    let status = c
        .close_game(CloseGameRequest { game_id: a.game_id })
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::NotFound);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_idle_game_is_closed() {
    let server = start(with_games(1, Duration::from_millis(300))).await;
    let mut c = client(&server).await;
    // Before the call: `a`'s idle clock starts when the server holds it,
    // which is before its reply arrives.
    let started = Instant::now();
    let a = c
        .create_game(create(OPEN_FIELD, 1, vec![], 1.0))
        .await
        .unwrap()
        .into_inner();
    // The one slot comes free only when the server closed `a`; asking for
    // it does not touch `a`.
    loop {
        match c.create_game(create(OPEN_FIELD, 2, vec![], 1.0)).await {
            Ok(_) => break,
            Err(s) => assert_eq!(s.code(), Code::ResourceExhausted, "{s:?}"),
        }
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "the idle game was never closed"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert!(started.elapsed() >= Duration::from_millis(300));
    let status = c
        .step(StepRequest {
            game_id: a.game_id,
            actions: vec![],
        })
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::NotFound);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_token_guard_covers_the_game_service_and_the_metrics_count_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = service_common::secure::write(dir.path(), "tokens", "s3cret\n");
    let security = Security {
        tls: None,
        tokens: Some(Tokens::from_file(&path).unwrap()),
    };
    let server = service_common::secure::start_secured(ServiceConfig::default(), security).await;
    let channel = loop {
        match tonic::transport::Channel::from_shared(format!("http://{}", server.addr))
            .unwrap()
            .connect()
            .await
        {
            Ok(c) => break c,
            Err(_) => tokio::time::sleep(Duration::from_millis(20)).await,
        }
    };
    let mut c = GameServiceClient::new(channel);
    let status = c
        .create_game(create(OPEN_FIELD, 1, vec![], 1.0))
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::Unauthenticated, "{status:?}");
    let mut request = tonic::Request::new(create(OPEN_FIELD, 1, vec![], 1.0));
    request
        .metadata_mut()
        .insert("authorization", "Bearer s3cret".parse().unwrap());
    let made = c.create_game(request).await.unwrap().into_inner();
    let mut request = tonic::Request::new(StepRequest {
        game_id: made.game_id,
        actions: vec![],
    });
    request
        .metadata_mut()
        .insert("authorization", "Bearer s3cret".parse().unwrap());
    c.step(request).await.unwrap();
    let text = service_common::secure::scrape(server.metrics_addr);
    for (method, code) in [
        ("CreateGame", "UNAUTHENTICATED"),
        ("CreateGame", "OK"),
        ("Step", "OK"),
    ] {
        let counted = text.lines().any(|l| {
            l.starts_with("marcopolo_requests_total")
                && l.contains(&format!("method=\"{method}\""))
                && l.contains(&format!("code=\"{code}\""))
                && !l.ends_with(" 0")
        });
        assert!(counted, "{method} {code} not counted in:\n{text}");
    }
    assert!(
        text.contains("marcopolo_request_seconds_count{method=\"CloseGame\"} 0"),
        "{text}"
    );
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn steps_of_one_game_sent_at_once_are_played_one_after_the_other() {
    let server = start(ServiceConfig::default()).await;
    let mut c = client(&server).await;
    let made = c
        .create_game(create(OPEN_FIELD, 1, vec![0], 5.0))
        .await
        .unwrap()
        .into_inner();
    let step = || StepRequest {
        game_id: made.game_id.clone(),
        actions: vec![act(0, A::Move(proto::Direction::East as i32))],
    };
    let (mut a, mut b) = (c.clone(), c.clone());
    let (ra, rb) = tokio::join!(a.step(step()), b.step(step()));
    let mut times: Vec<f64> = [ra, rb]
        .into_iter()
        .map(|r| r.unwrap().into_inner().observation.unwrap().time)
        .collect();
    times.sort_by(f64::total_cmp);
    assert_eq!(times, vec![5.0, 10.0]);
    server.stop().await;
}
