//! The GameService over the wire (issue 15 §1, §3): an all-AUTO episode is
//! `marcopolo sim`'s for three seeds, the same seed and actions replay the
//! same episode, MOVE and the documented reward; refusals, slots and the
//! idle timeout are `game_service_errors.rs`'s.

mod game_common;
mod service_common;

use game_common::*;
use marcopolo::service::proto::{self, action::Action as A, CloseGameRequest, StepRequest};
use marcopolo::service::ServiceConfig;
use rand::{Rng, SeedableRng};
use service_common::{start, FIGURE2};
use tonic::Code;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_all_auto_episode_is_sims_for_three_seeds() {
    let server = start(ServiceConfig::default()).await;
    let mut c = client(&server).await;
    let sensors = service_common::figure2().world.sensors.len() as u32;
    // Every sensor on AUTO for three seeds, and a game controlling none.
    for (seed, controlled) in [
        (1, (0..sensors).collect()),
        (2, (0..sensors).collect()),
        (3, (0..sensors).collect()),
        (4, Vec::<u32>::new()),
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
        let got = summary_value(last.summary.as_ref().expect("a summary once truncated"));
        assert_eq!(got, sim_summary(seed), "seed {seed}");
        // The deprecated JSON still says the same.
        #[allow(deprecated)]
        let json: serde_json::Value = serde_json::from_str(&last.summary_json).unwrap();
        assert_eq!(json, got);
        let typed_events = replies.iter().flat_map(|r| &r.events);
        for e in typed_events {
            use proto::game_event::Detail;
            let kind = proto::GameEventKind::try_from(e.kind).unwrap();
            let matches = matches!(
                (kind, &e.detail),
                (proto::GameEventKind::Detection, Some(Detail::Detection(_)))
                    | (
                        proto::GameEventKind::Deployment,
                        Some(Detail::Deployment(_))
                    )
                    | (proto::GameEventKind::Capture, Some(Detail::Capture(_)))
                    | (proto::GameEventKind::Escape, Some(Detail::Escape(_)))
            );
            assert!(matches, "{kind:?} with {:?}", e.detail);
        }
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
        assert_eq!(closed.into_inner().summary, last.summary);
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
async fn a_snapshot_with_the_files_game_sections_is_the_same_game() {
    let server = start(ServiceConfig::default()).await;
    let mut c = client(&server).await;
    let mut request = create(FIGURE2, 4, vec![0, 5], 20.0);
    request.scenario = Some(snapshot_game(FIGURE2));
    let made = c.create_game(request).await.unwrap().into_inner();
    let auto = vec![
        act(0, A::Auto(proto::Auto {})),
        act(5, A::Auto(proto::Auto {})),
    ];
    let replies = play_out(&mut c, &made.game_id, |_| auto.clone()).await;
    let got = summary_value(replies.last().unwrap().summary.as_ref().unwrap());
    assert_eq!(got, sim_summary(4));
    // The same sections as typed settings: the same game again.
    let mut request = create(FIGURE2, 4, vec![0, 5], 20.0);
    request.scenario = Some(typed_snapshot_game(FIGURE2));
    let made = c.create_game(request).await.unwrap().into_inner();
    let replies = play_out(&mut c, &made.game_id, |_| auto.clone()).await;
    let typed = summary_value(replies.last().unwrap().summary.as_ref().unwrap());
    assert_eq!(typed, sim_summary(4));
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_detections_typed_event_says_what_its_trace_record_says() {
    let server = start(ServiceConfig::default()).await;
    let mut c = client(&server).await;
    let made = c
        .create_game(create(FIGURE2, 1, vec![0], 10.0))
        .await
        .unwrap()
        .into_inner();
    let auto = vec![act(0, A::Auto(proto::Auto {}))];
    let replies = play_out(&mut c, &made.game_id, |_| auto.clone()).await;
    let mut seen = 0;
    for e in replies.iter().flat_map(|r| &r.events) {
        #[allow(deprecated)]
        let record: serde_json::Value = serde_json::from_str(&e.record_json).unwrap();
        use proto::game_event::Detail;
        match &e.detail {
            Some(Detail::Detection(d)) => {
                let p = d.position.as_ref().unwrap();
                let xy = |i: usize| record["position"][i].as_f64().unwrap() as f32;
                assert_eq!((xy(0), xy(1)), (p.x, p.y));
                assert_eq!(record["distinct"], serde_json::json!(d.distinct));
                let name = proto::Observation::try_from(d.observation)
                    .unwrap()
                    .as_str_name();
                let word = record["observation"].as_str().unwrap().to_uppercase();
                assert_eq!(name, format!("OBSERVATION_{word}"));
                seen += 1;
            }
            Some(Detail::Deployment(d)) => {
                let task = proto::Task::try_from(d.task).unwrap().as_str_name();
                let word = record["task"].as_str().unwrap().to_uppercase();
                assert_eq!(task, format!("TASK_{word}"));
                assert!((record["until"].as_f64().unwrap() - d.until).abs() <= 1e-9 * d.until);
                assert_eq!(
                    record["waypoints"].as_array().unwrap().len(),
                    d.waypoints.len()
                );
                seen += 1;
            }
            Some(Detail::Capture(d)) => {
                assert_eq!(record["by_pursuer"], serde_json::json!(d.by_pursuer));
                let t = record["time_to_capture"].as_f64().unwrap();
                assert!((t - d.time_to_capture).abs() <= 1e-9 * t);
                seen += 1;
            }
            Some(Detail::Escape(_)) => assert_eq!(record["type"], "escape"),
            None => panic!("an event without detail: {record}"),
        }
    }
    assert!(
        seen > 3,
        "the episode has detections, deployments and captures"
    );
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_same_seed_and_actions_replay_the_same_episode() {
    let server = start(ServiceConfig::default()).await;
    let mut c = client(&server).await;
    let mut episodes = Vec::new();
    for _ in 0..2 {
        let mut request = create(OPEN_FIELD, 9, vec![0, 1, 3], 2.0);
        request.observation = Some(proto::ObservationOptions {
            window: Some(7),
            ..Default::default()
        });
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
async fn move_and_the_reward_follow_the_documented_rules() {
    let server = start(ServiceConfig::default()).await;
    let mut c = client(&server).await;
    let w = 5u32;
    let mut r = create(OPEN_FIELD, 1, vec![0, 1], 2.0);
    r.observation = Some(proto::ObservationOptions {
        window: Some(w),
        ..Default::default()
    });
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
