//! What the GameService tests share: CreateGame and Step requests, a
//! client, the BadRequest field of a refusal, an episode played out.
#![allow(dead_code)]

use crate::service_common::{TestServer, FIGURE2};
use marcopolo::service::proto::game_service_client::GameServiceClient;
use marcopolo::service::proto::{self, action::Action as A, CreateGameRequest, StepRequest};
use marcopolo::service::{GameLimits, ServiceConfig};
use std::time::Duration;
use tonic::transport::Channel;
use tonic_types::StatusExt;

pub const OPEN_FIELD: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/open_field.toml");

pub fn toml(path: &str) -> String {
    std::fs::read_to_string(path).unwrap()
}

pub fn create(path: &str, seed: u64, controlled: Vec<u32>, interval: f64) -> CreateGameRequest {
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

pub async fn client(server: &TestServer) -> GameServiceClient<Channel> {
    GameServiceClient::new(server.channel().await).max_decoding_message_size(usize::MAX)
}

pub fn act(sensor: u32, action: A) -> proto::Action {
    proto::Action {
        sensor,
        action: Some(action),
    }
}

pub fn field_of(status: &tonic::Status) -> String {
    let details = status.get_error_details();
    let bad = details.bad_request().expect("BadRequest details");
    bad.field_violations[0].field.clone()
}

/// `marcopolo sim --json`'s summary, timing keys aside.
pub fn sim_summary(seed: u64) -> serde_json::Value {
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
pub async fn play_out(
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

pub fn with_games(max_games: usize, idle: Duration) -> ServiceConfig {
    ServiceConfig {
        games: GameLimits {
            max_games,
            idle_timeout: idle,
        },
        ..ServiceConfig::default()
    }
}

/// `path`'s game sections (`[targets]`, `[game]`, `[noise]`, `[sensing]`)
/// as TOML text, and its world as a snapshot: the snapshot form of
/// CreateGame's scenario.
pub fn snapshot_game(path: &str) -> proto::GameScenario {
    let table: toml::Table = toml(path).parse().unwrap();
    let sections: toml::Table = table
        .into_iter()
        .filter(|(k, _)| ["targets", "game", "noise", "sensing"].contains(&k.as_str()))
        .collect();
    let scenario = marcopolo::world::Scenario::load(std::path::Path::new(path)).unwrap();
    let world = marcopolo::service::snapshot_of(&scenario, &scenario.world, 0.0);
    proto::GameScenario {
        source: Some(proto::game_scenario::Source::Snapshot(
            proto::SnapshotGame {
                world: Some(world),
                settings_toml: toml::to_string(&sections).unwrap(),
                settings: None,
            },
        )),
    }
}

/// `path`'s world as a snapshot and its game sections as a typed
/// `GameSettings`, every key the file sets given (the rest unset).
pub fn typed_snapshot_game(path: &str) -> proto::GameScenario {
    let table: toml::Table = toml(path).parse().unwrap();
    let section = |name: &str| {
        table
            .get(name)
            .and_then(|v| v.as_table())
            .cloned()
            .unwrap_or_default()
    };
    let f = |t: &toml::Table, k: &str| {
        t.get(k)
            .map(|v| v.as_float().or(v.as_integer().map(|i| i as f64)).unwrap())
    };
    let range = |t: &toml::Table, k: &str| {
        t.get(k).map(|v| {
            let a = v.as_array().unwrap();
            let n = |i: usize| {
                a[i].as_float()
                    .or(a[i].as_integer().map(|i| i as f64))
                    .unwrap()
            };
            proto::Range {
                min: n(0),
                max: n(1),
            }
        })
    };
    let (targets, game, noise, sensing) = (
        section("targets"),
        section("game"),
        section("noise"),
        section("sensing"),
    );
    let strategy = match game.get("strategy").and_then(|v| v.as_str()) {
        None => proto::SensorStrategy::Unspecified,
        Some("reward") => proto::SensorStrategy::Reward,
        Some("static") => proto::SensorStrategy::Static,
        Some("random_walk") => proto::SensorStrategy::RandomWalk,
        Some(other) => panic!("strategy {other}"),
    };
    let idle = match game.get("idle").and_then(|v| v.as_str()) {
        None => proto::IdleMotion::Unspecified,
        Some("stay") => proto::IdleMotion::Stay,
        Some("waypoint") => proto::IdleMotion::Waypoint,
        Some(other) => panic!("idle {other}"),
    };
    assert!(sensing.is_empty(), "the helper sets no [sensing]");
    let settings = proto::GameSettings {
        targets: Some(proto::TargetSettings {
            count: targets.get("count").map(|v| v.as_integer().unwrap()),
            mean_interarrival: f(&targets, "mean_interarrival"),
            speed: range(&targets, "speed"),
            heading_interval: range(&targets, "heading_interval"),
        }),
        game: Some(proto::GameLoopSettings {
            seed: game.get("seed").map(|v| v.as_integer().unwrap() as u64),
            dt: f(&game, "dt"),
            duration: f(&game, "duration"),
            map_refresh: f(&game, "map_refresh"),
            comm_range: f(&game, "comm_range"),
            state_interval: f(&game, "state_interval"),
            initial_placement: game.get("initial_placement").map(|v| v.as_bool().unwrap()),
            strategy: strategy.into(),
            min_separation: f(&game, "min_separation"),
            pursuit_timeout: f(&game, "pursuit_timeout"),
            deploy: game.get("deploy").map(|v| v.as_bool().unwrap()),
            idle: idle.into(),
            idle_speed: f(&game, "idle_speed"),
        }),
        noise: Some(proto::NoiseSettings {
            position: f(&noise, "position"),
            velocity: f(&noise, "velocity"),
            detection: f(&noise, "detection"),
        }),
        sensing: None,
    };
    let mut scenario = snapshot_game(path);
    let Some(proto::game_scenario::Source::Snapshot(g)) = &mut scenario.source else {
        unreachable!("snapshot_game makes the snapshot form")
    };
    g.settings_toml.clear();
    g.settings = Some(settings);
    scenario
}

/// A typed summary as `sim --json` writes its summary (timing keys aside),
/// to compare the two.
pub fn summary_value(s: &proto::GameSummary) -> serde_json::Value {
    let mut v = serde_json::json!({
        "seed": s.seed,
        "strategy": s.strategy,
        "targets_entered": s.targets_entered,
        "targets_detected": s.targets_detected,
        "targets_partially_observed": s.targets_partially_observed,
        "targets_fully_observed": s.targets_fully_observed,
        "targets_captured": s.targets_captured,
        "captures_by_pursuer": s.captures_by_pursuer,
        "targets_escaped": s.targets_escaped,
        "detections": s.detections,
        "investigations": s.investigations,
        "investigations_succeeded": s.investigations_succeeded,
        "pursuits": s.pursuits,
        "mean_capture_time": s.mean_capture_time,
        "capture_times": s.capture_times,
        "sim_time": s.sim_time,
        "steps": s.steps,
        "distance_per_sensor": s.distance_per_sensor,
        "mean_p_track_k": s.mean_p_track_k,
        "mean_area_coverage": s.mean_area_coverage,
        "backend": s.backend,
    });
    if let Some(b) = &s.sensing {
        v["sensing"] = serde_json::json!({
            "entries": b.entries,
            "missed_entries": b.missed_entries,
            "false_alarms": b.false_alarms,
            "tracks_started": b.tracks_started,
            "false_tracks": b.false_tracks,
            "investigations_of_false_tracks": b.investigations_of_false_tracks,
            "pursuits_of_false_tracks": b.pursuits_of_false_tracks,
            "misassociated_detections": b.misassociated_detections,
            "targets_split": b.targets_split,
        });
    }
    // Through text, as `sim --json`'s is read: serde_json parses a float to
    // within one ulp, so two summaries compare alike only read alike.
    serde_json::from_str(&v.to_string()).unwrap()
}
