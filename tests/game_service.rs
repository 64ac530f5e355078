//! The GameService over the wire (issue 15 §1, §3): an all-AUTO episode is
//! `marcopolo sim`'s, the same seed and actions replay the same episode,
//! bad input is INVALID_ARGUMENT naming the field and changes nothing, the
//! games' slots and idle timeout, MOVE and the documented reward.

mod service_common;

use marcopolo::service::proto::game_service_client::GameServiceClient;
use marcopolo::service::proto::{
    self, action::Action as A, CloseGameRequest, CreateGameRequest, StepRequest,
};
use marcopolo::service::{GameLimits, ServiceConfig};
use rand::{Rng, SeedableRng};
use service_common::{start, TestServer, FIGURE2};
use std::time::{Duration, Instant};
use tonic::transport::Channel;
use tonic::Code;
use tonic_types::StatusExt;

const OPEN_FIELD: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/open_field.toml");

fn toml(path: &str) -> String {
    std::fs::read_to_string(path).unwrap()
}

fn create(path: &str, seed: u64, controlled: Vec<u32>, interval: f64) -> CreateGameRequest {
    CreateGameRequest {
        scenario: Some(proto::GameScenario {
            source: Some(proto::game_scenario::Source::ScenarioToml(toml(path))),
        }),
        seed: Some(seed),
        controlled,
        decision_interval: Some(interval),
        ..Default::default()
    }
}

async fn client(server: &TestServer) -> GameServiceClient<Channel> {
    GameServiceClient::new(server.channel().await).max_decoding_message_size(usize::MAX)
}

fn act(sensor: u32, action: A) -> proto::Action {
    proto::Action {
        sensor,
        action: Some(action),
    }
}

fn field_of(status: &tonic::Status) -> String {
    let details = status.get_error_details();
    let bad = details.bad_request().expect("BadRequest details");
    bad.field_violations[0].field.clone()
}

/// `marcopolo sim --json`'s summary, timing keys aside.
fn sim_summary(seed: u64) -> serde_json::Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"))
        .args([
            "sim",
            FIGURE2,
            "--backend",
            "cpu",
            "--json",
            "--seed",
            &seed.to_string(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in ["wall_s", "real_time_factor"] {
        v.as_object_mut()
            .unwrap()
            .remove(key)
            .expect("a timing key");
    }
    v
}

/// Steps game `id` with `actions` for each interval until it is truncated;
/// returns every reply.
async fn play_out(
    c: &mut GameServiceClient<Channel>,
    id: &str,
    mut actions: impl FnMut(usize) -> Vec<proto::Action>,
) -> Vec<proto::StepResponse> {
    let mut replies = Vec::new();
    loop {
        let step = StepRequest {
            game_id: id.to_string(),
            actions: actions(replies.len()),
        };
        let reply = c.step(step).await.unwrap().into_inner();
        let done = reply.truncated;
        replies.push(reply);
        if done {
            return replies;
        }
        assert!(replies.len() < 100_000, "never truncated");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_all_auto_episode_is_sims_for_three_seeds() {
    let server = start(ServiceConfig::default()).await;
    let mut c = client(&server).await;
    let sensors = service_common::figure2().world.sensors.len() as u32;
    for (seed, controlled) in [
        (1, vec![]),
        (2, (0..sensors).collect()),
        (3, (0..sensors).collect::<Vec<_>>()),
    ] {
        let auto: Vec<proto::Action> = controlled
            .iter()
            .map(|&j| act(j, A::Auto(proto::Auto {})))
            .collect();
        // 10 s a decision: 20 steps of dt = 0.5 s.
        let made = c
            .create_game(create(FIGURE2, seed, controlled, 10.0))
            .await
            .unwrap()
            .into_inner();
        let replies = play_out(&mut c, &made.game_id, |_| auto.clone()).await;
        let last = replies.last().unwrap();
        let got: serde_json::Value = serde_json::from_str(&last.summary_json).unwrap();
        assert_eq!(got, sim_summary(seed), "seed {seed}");
        assert!(replies.iter().all(|r| !r.terminated));
        let steps: u64 = replies.iter().map(|r| r.steps).sum();
        assert_eq!(serde_json::json!(steps), got["steps"]);
        // Over: no more steps, and closing gives the same summary.
        let more = c
            .step(StepRequest {
                game_id: made.game_id.clone(),
                actions: auto.clone(),
            })
            .await;
        assert_eq!(more.unwrap_err().code(), Code::FailedPrecondition);
        let closed = c
            .close_game(CloseGameRequest {
                game_id: made.game_id,
            })
            .await
            .unwrap();
        assert_eq!(closed.into_inner().summary_json, last.summary_json);
    }
    server.stop().await;
}

/// Seeded random actions for sensors 0, 1 and 3 of the open field.
fn random_actions(rng: &mut rand_chacha::ChaCha8Rng) -> Vec<proto::Action> {
    [0u32, 1, 3]
        .iter()
        .map(|&j| {
            let action = match rng.random_range(0..4) {
                0 => A::Auto(proto::Auto {}),
                1 => A::Stay(proto::Stay {}),
                2 => A::Move(rng.random_range(1..=8)),
                // Free for both kinds: clear of the obstacle and the zone.
                _ => A::Goto(proto::Point {
                    x: [10.0, 90.0][rng.random_range(0..2)],
                    y: [10.0, 65.0][rng.random_range(0..2)],
                }),
            };
            act(j, action)
        })
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_same_seed_and_actions_replay_the_same_episode() {
    let server = start(ServiceConfig::default()).await;
    let mut c = client(&server).await;
    let mut episodes = Vec::new();
    for _ in 0..2 {
        let mut request = create(OPEN_FIELD, 9, vec![0, 1, 3], 2.0);
        request.observation = Some(proto::ObservationOptions { window: Some(7) });
        let made = c.create_game(request).await.unwrap().into_inner();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let replies = play_out(&mut c, &made.game_id, |_| random_actions(&mut rng)).await;
        episodes.push((made.observation, replies));
    }
    assert!(episodes[0] == episodes[1], "the two episodes differ");
    let moved = episodes[0].1.iter().any(|r| {
        r.observation
            .as_ref()
            .unwrap()
            .sensors
            .iter()
            .any(|s| s.reward != 0.0)
    });
    assert!(moved, "nothing happened in the episode");
    server.stop().await;
}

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
    r.observation = Some(proto::ObservationOptions { window: Some(0) });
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
    for (r, field) in cases {
        let status = c.create_game(r).await.unwrap_err();
        assert_eq!(status.code(), Code::InvalidArgument, "{field}: {status:?}");
        assert_eq!(field_of(&status), field, "{}", status.message());
    }
    server.stop().await;
}

fn with_games(max_games: usize, idle: Duration) -> ServiceConfig {
    ServiceConfig {
        games: GameLimits {
            max_games,
            idle_timeout: idle,
        },
        ..ServiceConfig::default()
    }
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
    let a = c
        .create_game(create(OPEN_FIELD, 1, vec![], 1.0))
        .await
        .unwrap()
        .into_inner();
    // The one slot comes free only when the server closed `a`; asking for
    // it does not touch `a`.
    let started = Instant::now();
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
    assert!(started.elapsed() >= Duration::from_millis(250));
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
async fn move_and_the_reward_follow_the_documented_rules() {
    let server = start(ServiceConfig::default()).await;
    let mut c = client(&server).await;
    let w = 5u32;
    let mut r = create(OPEN_FIELD, 1, vec![0, 1], 2.0);
    r.observation = Some(proto::ObservationOptions { window: Some(w) });
    r.reward = Some(proto::RewardOptions {
        w_d: Some(0.25),
        ..Default::default()
    });
    let made = c.create_game(r).await.unwrap().into_inner();
    let space = made.observation_space.unwrap();
    assert_eq!(space.channels.len(), 5);
    assert_eq!(space.steps_per_decision, (2.0 / space.dt).round() as u64);
    let first = made.observation.unwrap();
    let at = |o: &proto::GameObservation, i: usize| o.sensors[i].position.unwrap();
    for s in &first.sensors {
        assert_eq!(s.window.len(), (w * w * 5) as usize);
    }
    let step = StepRequest {
        game_id: made.game_id.clone(),
        actions: vec![
            act(0, A::Move(proto::Direction::North as i32)),
            act(1, A::Stay(proto::Stay {})),
        ],
    };
    let reply = c.step(step).await.unwrap().into_inner();
    let o = reply.observation.clone().unwrap();
    let (before, after) = (at(&first, 0), at(&o, 0));
    let speed = first.sensors[0].speed;
    let travelled = speed * 2.0;
    assert!(
        (after.x - before.x).abs() < 1e-4 && (after.y - before.y - travelled).abs() < 1e-3,
        "{after:?}"
    );
    assert_eq!(at(&o, 1), at(&first, 1));
    let events_of = |j: u32| {
        let mine = reply.events.iter().filter(|e| e.sensor == Some(j));
        let detections = mine
            .clone()
            .filter(|e| e.kind == proto::GameEventKind::Detection as i32)
            .count();
        let captures = mine
            .filter(|e| e.kind == proto::GameEventKind::Capture as i32)
            .count();
        (detections + captures) as f64
    };
    // No k-th detections in the open field's first seconds (no targets yet).
    assert!(
        (o.sensors[0].reward - (events_of(0) - 0.25 * travelled as f64)).abs() < 1e-4,
        "{:?}",
        o.sensors[0]
    );
    assert_eq!(o.sensors[1].reward, events_of(1));
    server.stop().await;
}
