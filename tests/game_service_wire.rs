//! The GameService's wire options: windows as little-endian bytes carry the
//! very numbers of the packed floats, and RenderGame's picture (during a
//! game and after its end), with its refusals named.

mod game_common;
mod service_common;

use game_common::*;
use marcopolo::service::proto::{
    self, action::Action as A, FieldEncoding, ObservationOptions, RenderGameRequest, StepRequest,
};
use marcopolo::service::ServiceConfig;
use service_common::{start, FIGURE2};
use tonic::Code;

fn with_encoding(mut r: proto::CreateGameRequest, encoding: i32) -> proto::CreateGameRequest {
    r.observation = Some(ObservationOptions {
        window: Some(9),
        encoding,
    });
    r
}

/// Every window of a reply as f32 bits, from whichever encoding carries it.
fn windows(o: &proto::GameObservation) -> Vec<Vec<u32>> {
    o.sensors
        .iter()
        .map(|s| {
            if s.window.is_empty() {
                s.window_little_endian
                    .chunks_exact(4)
                    .map(|b| u32::from_le_bytes(b.try_into().unwrap()))
                    .collect()
            } else {
                assert!(s.window_little_endian.is_empty(), "both encodings set");
                s.window.iter().map(|v| v.to_bits()).collect()
            }
        })
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn little_endian_windows_are_the_floats_bit_for_bit() {
    let server = start(ServiceConfig::default()).await;
    let mut c = client(&server).await;
    let controlled = vec![0, 3, 7];
    let mut games = Vec::new();
    for encoding in [FieldEncoding::Floats, FieldEncoding::LittleEndian] {
        let r = with_encoding(create(FIGURE2, 5, controlled.clone(), 2.0), encoding as i32);
        games.push(c.create_game(r).await.unwrap().into_inner());
    }
    let (floats, bytes) = (&games[0], &games[1]);
    let first = floats.observation.as_ref().unwrap();
    assert!(first.sensors.iter().all(|s| s.window.len() == 9 * 9 * 5));
    let first_bytes = bytes.observation.as_ref().unwrap();
    assert!(first_bytes.sensors.iter().all(|s| s.window.is_empty()));
    assert_eq!(windows(first), windows(first_bytes));
    // Past the first map refresh, so the field channels are not all 0.
    let moves = [A::Move(1), A::Stay(proto::Stay {}), A::Auto(proto::Auto {})];
    let mut nonzero = false;
    for i in 0..30 {
        let actions: Vec<proto::Action> = controlled
            .iter()
            .map(|&j| act(j, moves[(i + j as usize) % 3]))
            .collect();
        let mut replies = Vec::new();
        for game in [floats, bytes] {
            let step = StepRequest {
                game_id: game.game_id.clone(),
                actions: actions.clone(),
            };
            replies.push(c.step(step).await.unwrap().into_inner());
        }
        let (a, b) = (
            replies[0].observation.as_ref().unwrap(),
            replies[1].observation.as_ref().unwrap(),
        );
        assert_eq!(windows(a), windows(b), "interval {i}");
        assert!(b.sensors.iter().all(|s| s.window.is_empty()));
        // The gain channel (1) of some window.
        nonzero |= windows(a)
            .iter()
            .any(|w| w[81..162].iter().any(|&v| f32::from_bits(v) > 0.0));
    }
    assert!(nonzero, "the gain channel was 0 throughout");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_unknown_encoding_is_refused_by_name() {
    let server = start(ServiceConfig::default()).await;
    let mut c = client(&server).await;
    let r = with_encoding(create(FIGURE2, 1, vec![0], 1.0), 7);
    let status = c.create_game(r).await.unwrap_err();
    assert_eq!(status.code(), Code::InvalidArgument);
    assert_eq!(field_of(&status), "observation.encoding");
    assert!(
        status.message().contains("unknown field encoding 7"),
        "{}",
        status.message()
    );
    server.stop().await;
}

/// The picture's pixels that are not white.
fn inked(p: &proto::RenderGameResponse) -> usize {
    p.rgb
        .chunks_exact(3)
        .filter(|px| px != &[255, 255, 255])
        .count()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn render_game_draws_the_game_now_and_after_its_end() {
    let server = start(ServiceConfig::default()).await;
    let mut c = client(&server).await;
    let made = c
        .create_game(create(OPEN_FIELD, 2, vec![1], 20.0))
        .await
        .unwrap()
        .into_inner();
    let render = |width: Option<u32>| RenderGameRequest {
        game_id: made.game_id.clone(),
        width,
    };
    let own = c.render_game(render(None)).await.unwrap().into_inner();
    assert!(
        own.width > 100 && own.height > 100,
        "{}×{}",
        own.width,
        own.height
    );
    assert_eq!(own.rgb.len(), (own.width * own.height * 3) as usize);
    // The area's outline, obstacles, sensors, legend: a picture, not a page.
    let share = inked(&own) as f64 / (own.width * own.height) as f64;
    assert!(share > 0.01 && share < 0.9, "{share}");
    let small = c.render_game(render(Some(320))).await.unwrap().into_inner();
    assert_eq!(small.width, 320);
    assert_eq!(small.rgb.len(), (small.width * small.height * 3) as usize);
    let aspect = |p: &proto::RenderGameResponse| p.height as f64 / p.width as f64;
    assert!((aspect(&small) - aspect(&own)).abs() < 0.02);
    // Drawing changes nothing: two pictures in a row are equal.
    let again = c.render_game(render(None)).await.unwrap().into_inner();
    assert_eq!(again.rgb, own.rgb);
    for bad in [0, 15, 4097] {
        let status = c.render_game(render(Some(bad))).await.unwrap_err();
        assert_eq!(status.code(), Code::InvalidArgument, "{bad}");
        assert_eq!(field_of(&status), "width");
    }
    let replies = play_out(&mut c, &made.game_id, |_| vec![act(1, A::Move(3))]).await;
    assert!(replies.last().unwrap().truncated);
    // The end differs from the start: sensor 1 moved, targets came.
    let end = c.render_game(render(None)).await.unwrap().into_inner();
    assert_eq!((end.width, end.height), (own.width, own.height));
    assert_ne!(end.rgb, own.rgb);
    let missing = c
        .render_game(RenderGameRequest {
            game_id: "g0".into(),
            width: None,
        })
        .await
        .unwrap_err();
    assert_eq!(missing.code(), Code::NotFound);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn drawing_between_steps_changes_no_observation() {
    let server = start(ServiceConfig::default()).await;
    let mut c = client(&server).await;
    let mut observations: Vec<Vec<proto::GameObservation>> = Vec::new();
    for drawing in [false, true] {
        let made = c
            .create_game(create(FIGURE2, 3, vec![0, 5], 10.0))
            .await
            .unwrap()
            .into_inner();
        let mut seen = Vec::new();
        for i in 0..40u32 {
            if drawing {
                let picture = RenderGameRequest {
                    game_id: made.game_id.clone(),
                    width: Some(64),
                };
                c.render_game(picture).await.unwrap();
            }
            let step = StepRequest {
                game_id: made.game_id.clone(),
                actions: vec![
                    act(0, A::Move(1 + (i % 8) as i32)),
                    act(5, A::Auto(proto::Auto {})),
                ],
            };
            seen.push(
                c.step(step)
                    .await
                    .unwrap()
                    .into_inner()
                    .observation
                    .unwrap(),
            );
        }
        observations.push(seen);
    }
    assert_eq!(observations[0], observations[1]);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_picture_over_the_message_limit_is_refused_naming_the_width() {
    let server = start(ServiceConfig {
        max_message_bytes: 8 << 20,
        ..ServiceConfig::default()
    })
    .await;
    let mut c = client(&server).await;
    let made = c
        .create_game(create(FIGURE2, 1, vec![0], 1.0))
        .await
        .unwrap()
        .into_inner();
    let render = |width| RenderGameRequest {
        game_id: made.game_id.clone(),
        width: Some(width),
    };
    // 4096 × 2580 × 3 bytes is over 8 MiB less the 1 MiB margin.
    let status = c.render_game(render(4096)).await.unwrap_err();
    assert_eq!(status.code(), Code::ResourceExhausted, "{status:?}");
    assert!(
        status.message().starts_with("width:"),
        "{}",
        status.message()
    );
    let narrow = c.render_game(render(1024)).await.unwrap().into_inner();
    assert_eq!(narrow.width, 1024);
    // The edges are drawn like the rest: the last row is the page's white,
    // not a half-covered grey.
    let last = &narrow.rgb[((narrow.height - 1) * narrow.width * 3) as usize..];
    assert!(
        last.chunks_exact(3).all(|p| p == [255, 255, 255]),
        "grey last row"
    );
    server.stop().await;
}
