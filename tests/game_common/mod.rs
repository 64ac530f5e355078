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
            },
        )),
    }
}
