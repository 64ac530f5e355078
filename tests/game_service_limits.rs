//! The GameService's reply limit: a game whose every Step reply would be
//! over the server's message limit (the controlled sensors' windows) is
//! refused at CreateGame, naming `observation.window`, and holds no slot.

mod game_common;
mod service_common;

use game_common::*;
use marcopolo::service::proto::{self, action::Action as A, StepRequest};
use service_common::start;
use std::time::Duration;
use tonic::Code;
use tonic_types::StatusExt;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn windows_over_the_message_limit_are_refused_at_create_holding_no_slot() {
    // One slot and 2 MiB a message: 4 sensors × 255² cells × 5 channels ×
    // 4 bytes is 5.2 MB.
    let mut config = with_games(1, Duration::from_secs(600));
    config.max_message_bytes = 2 << 20;
    let server = start(config).await;
    let mut c = client(&server).await;
    let mut big = create(OPEN_FIELD, 1, vec![0, 1, 2, 3], 1.0);
    big.observation = Some(proto::ObservationOptions {
        window: Some(255),
        ..Default::default()
    });
    let status = c.create_game(big).await.unwrap_err();
    assert_eq!(status.code(), Code::ResourceExhausted, "{status:?}");
    assert!(
        status.message().starts_with("observation.window:"),
        "{status:?}"
    );
    let quota = status.get_error_details();
    let quota = quota.quota_failure().expect("QuotaFailure details");
    assert_eq!(quota.violations[0].subject, "observation.window");
    // The one slot is still free, and a game of small windows plays.
    let mut small = create(OPEN_FIELD, 1, vec![0, 1, 2, 3], 1.0);
    small.observation = Some(proto::ObservationOptions {
        window: Some(32),
        ..Default::default()
    });
    let made = c.create_game(small).await.unwrap().into_inner();
    assert!(
        made.game_id.len() > 16,
        "an unguessable id: {}",
        made.game_id
    );
    let actions = (0..4).map(|j| act(j, A::Stay(proto::Stay {}))).collect();
    let reply = c
        .step(StepRequest {
            game_id: made.game_id,
            actions,
        })
        .await
        .unwrap()
        .into_inner();
    let observed = reply.observation.unwrap();
    assert_eq!(observed.sensors.len(), 4);
    assert!(observed
        .sensors
        .iter()
        .all(|s| s.window.len() == 32 * 32 * 5));
}
