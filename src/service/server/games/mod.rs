//! The `GameService`: games held by the server, each in its own thread
//! (`session.rs`), stepped by clients. This module keeps the books — the
//! map of games behind one mutex (held only to look up, insert or remove;
//! a game's own calls queue in its thread), the slot limit, the idle reaper
//! — and answers the RPCs; `wire.rs` turns messages into the library's
//! types. The game itself is `crate::game`'s: nothing here decides a move.
//!
//! The one part of `service` that imports `game`: `FieldService` stays
//! stateless and game-free.

mod records;
mod session;
mod wire;

pub use wire::MAX_GAME_STEPS;

use crate::service::proto::{self, game_service_server::GameService};
use crate::service::wire::limits::Limits;
use crate::service::wire::status::ServiceError;
use session::{Session, SessionError};
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::{OwnedSemaphorePermit, Semaphore};
use tonic::{Code, Request, Response, Status};
use tonic_types::{ErrorDetails, StatusExt};

/// Room left in a Step reply for all but the windows (time, scalars,
/// rewards, the interval's events), bytes.
const REPLY_MARGIN: usize = 1 << 20;

/// How many games the server holds and for how long.
#[derive(Debug, Clone, Copy)]
pub struct GameLimits {
    /// Games held at once.
    pub max_games: usize,
    /// A game without a call for this long is closed.
    pub idle_timeout: Duration,
}

impl Default for GameLimits {
    fn default() -> Self {
        GameLimits {
            max_games: 64,
            idle_timeout: Duration::from_secs(600),
        }
    }
}

/// One held game.
struct Held {
    session: Session,
    /// How its replies carry the windows.
    encoding: wire::Encoding,
    last_call: Mutex<Instant>,
    /// Calls in progress: a game is never reaped in the middle of one.
    calls: AtomicU64,
    /// Its slot of `max_games`, given back when the game is closed.
    slot: Mutex<Option<OwnedSemaphorePermit>>,
}

impl Held {
    fn touch(&self) {
        *self.last_call.lock().unwrap_or_else(|p| p.into_inner()) = Instant::now();
    }
}

/// Marks a call in progress on a game until dropped.
struct InCall(Arc<Held>);

impl Drop for InCall {
    fn drop(&mut self) {
        self.0.touch();
        self.0.calls.fetch_sub(1, Ordering::SeqCst);
    }
}

/// The service.
pub struct GameServer {
    games: Arc<Mutex<HashMap<String, Arc<Held>>>>,
    slots: Arc<Semaphore>,
    limits: GameLimits,
    snapshot_limits: Limits,
    /// The largest reply the server may send (`--max-message-mib`).
    max_reply_bytes: usize,
}

impl GameServer {
    pub(crate) fn new(
        limits: GameLimits,
        snapshot_limits: Limits,
        max_reply_bytes: usize,
    ) -> GameServer {
        GameServer {
            games: Arc::default(),
            slots: Arc::new(Semaphore::new(limits.max_games)),
            limits,
            snapshot_limits,
            max_reply_bytes,
        }
    }

    /// The reaper: every so often closes the games idle past the timeout.
    /// Runs until dropped (the server aborts it when it stops).
    pub(crate) fn reaper(&self) -> impl std::future::Future<Output = ()> + Send + 'static {
        let games = self.games.clone();
        let timeout = self.limits.idle_timeout;
        let every = (timeout / 4).clamp(Duration::from_millis(10), Duration::from_secs(5));
        async move {
            loop {
                tokio::time::sleep(every).await;
                let mut map = games.lock().unwrap_or_else(|p| p.into_inner());
                map.retain(|id, held| {
                    let idle = held.calls.load(Ordering::SeqCst) == 0
                        && held
                            .last_call
                            .lock()
                            .unwrap_or_else(|p| p.into_inner())
                            .elapsed()
                            >= timeout;
                    if idle {
                        tracing::info!(game = %id, "closed after {timeout:?} without a call");
                        held.slot.lock().unwrap_or_else(|p| p.into_inner()).take();
                    }
                    !idle
                });
            }
        }
    }

    /// The game `id`, marked as in a call.
    fn game(&self, id: &str) -> Result<InCall, Status> {
        let map = self.games.lock().unwrap_or_else(|p| p.into_inner());
        let held = map.get(id).cloned().ok_or_else(|| not_found(id))?;
        held.calls.fetch_add(1, Ordering::SeqCst);
        Ok(InCall(held))
    }

    async fn create(
        &self,
        r: proto::CreateGameRequest,
    ) -> Result<proto::CreateGameResponse, Status> {
        // Parsing, validating and the grid of the spaces are CPU work: off
        // the async workers.
        let limits = self.snapshot_limits;
        let (setup, (observation_space, action_space)) = tokio::task::spawn_blocking(move || {
            let setup = wire::setup(&r, &limits)?;
            let spaces = wire::spaces(&setup);
            Ok::<_, ServiceError>((setup, spaces))
        })
        .await
        .map_err(|e| Status::internal(format!("setting the game up: {e}")))?
        .map_err(Status::from)?;
        // Every reply carries the controlled sensors' windows: refused now
        // rather than played and then not sent.
        let window_bytes = wire::window_bytes(&setup);
        if window_bytes.saturating_add(REPLY_MARGIN) > self.max_reply_bytes {
            return Err(Status::with_error_details(
                Code::ResourceExhausted,
                format!(
                    "observation.window: the windows of {} controlled sensors take {window_bytes} \
                     bytes a reply, over the server's {} (--max-message-mib) less {REPLY_MARGIN} \
                     for the rest: a smaller window or fewer sensors",
                    setup.controlled.len(),
                    self.max_reply_bytes
                ),
                ErrorDetails::with_quota_failure_violation(
                    "observation.window",
                    format!("{} bytes a reply", self.max_reply_bytes),
                ),
            ));
        }
        let slot = self.slots.clone().try_acquire_owned().map_err(|_| {
            let max = self.limits.max_games;
            Status::with_error_details(
                Code::ResourceExhausted,
                format!("the server holds {max} games, its limit: close one (CloseGame) first"),
                ErrorDetails::with_quota_failure_violation(
                    "max_games",
                    format!("{max} games at once"),
                ),
            )
        })?;
        let encoding = setup.encoding;
        let (session, first) = Session::start(setup).await.map_err(session_status)?;
        // Unguessable: a client holding the shared token cannot reach
        // another client's game by counting.
        let game_id = format!("g{:032x}", rand::random::<u128>());
        let held = Arc::new(Held {
            session,
            encoding,
            last_call: Mutex::new(Instant::now()),
            calls: AtomicU64::new(0),
            slot: Mutex::new(Some(slot)),
        });
        self.games
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(game_id.clone(), held);
        Ok(proto::CreateGameResponse {
            game_id,
            observation_space: Some(observation_space),
            action_space: Some(action_space),
            observation: Some(wire::observation(first, &[], encoding)),
        })
    }

    #[allow(deprecated)] // `summary_json` is still filled for clients of earlier releases
    async fn step(&self, r: proto::StepRequest) -> Result<proto::StepResponse, Status> {
        let call = self.game(&r.game_id)?;
        let actions = wire::actions(&r.actions).map_err(Status::from)?;
        let played = match call.0.session.step(actions).await {
            Ok(played) => played,
            Err(SessionError::Gone) => return Err(self.lost(&r.game_id, &call.0)),
            Err(e) => return Err(session_status(e)),
        };
        Ok(proto::StepResponse {
            observation: Some(wire::observation(
                played.observation,
                &played.rewards,
                call.0.encoding,
            )),
            terminated: false,
            truncated: played.summary.is_some(),
            events: played.events.iter().map(records::event).collect(),
            steps: played.steps,
            summary_json: played
                .summary
                .as_ref()
                .map(records::summary_json)
                .unwrap_or_default(),
            summary: played.summary.as_ref().map(records::summary),
        })
    }

    /// A game whose thread ended under a call: closed meanwhile (NOT_FOUND),
    /// or, when it is still held, its thread failed: the game is dropped
    /// and its slot freed (INTERNAL) rather than left holding both.
    fn lost(&self, id: &str, held: &Arc<Held>) -> Status {
        let mut map = self.games.lock().unwrap_or_else(|p| p.into_inner());
        if !map.get(id).is_some_and(|h| Arc::ptr_eq(h, held)) {
            return not_found(id);
        }
        map.remove(id);
        held.slot.lock().unwrap_or_else(|p| p.into_inner()).take();
        tracing::error!(game = %id, "the game's thread ended; game dropped");
        Status::internal(format!(
            "game {id:?}: its thread ended unexpectedly; the game is closed"
        ))
    }

    #[allow(deprecated)] // `summary_json` is still filled for clients of earlier releases
    async fn close(&self, r: proto::CloseGameRequest) -> Result<proto::CloseGameResponse, Status> {
        let held = self
            .games
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .remove(&r.game_id)
            .ok_or_else(|| not_found(&r.game_id))?;
        // The slot is free once the game is out of the map, whatever its
        // thread still does.
        held.slot.lock().unwrap_or_else(|p| p.into_inner()).take();
        let summary = held.session.close().await.map_err(session_status)?;
        Ok(proto::CloseGameResponse {
            summary_json: summary
                .as_ref()
                .map(records::summary_json)
                .unwrap_or_default(),
            summary: summary.as_ref().map(records::summary),
        })
    }
}

impl GameServer {
    async fn render(
        &self,
        r: proto::RenderGameRequest,
    ) -> Result<proto::RenderGameResponse, Status> {
        let width = match r.width {
            None => 0,
            Some(w) if (MIN_PICTURE_WIDTH..=MAX_PICTURE_WIDTH).contains(&w) => w,
            Some(w) => {
                return Err(ServiceError::Argument {
                    field: "width",
                    message: format!(
                        "{w} pixels is not in {MIN_PICTURE_WIDTH} to {MAX_PICTURE_WIDTH}"
                    ),
                }
                .into())
            }
        };
        let call = self.game(&r.game_id)?;
        let picture = match call.0.session.render(width).await {
            Ok(p) => p,
            Err(SessionError::Gone) => return Err(self.lost(&r.game_id, &call.0)),
            Err(e) => return Err(session_status(e)),
        };
        // The height follows the area's aspect, known only once drawn.
        let bytes = picture.pixels.len();
        if bytes.saturating_add(REPLY_MARGIN) > self.max_reply_bytes {
            return Err(Status::with_error_details(
                Code::ResourceExhausted,
                format!(
                    "width: a {}×{} picture takes {bytes} bytes, over the server's {} \
                     (--max-message-mib) less {REPLY_MARGIN}: a narrower one",
                    picture.width, picture.height, self.max_reply_bytes
                ),
                ErrorDetails::with_quota_failure_violation(
                    "width",
                    format!("{} bytes a reply", self.max_reply_bytes),
                ),
            ));
        }
        Ok(proto::RenderGameResponse {
            width: picture.width,
            height: picture.height,
            rgb: picture.pixels,
        })
    }
}

/// The narrowest and widest pictures RenderGame draws, pixels: 4096 wide
/// is 4096 × 3072 × 3 = 36 MiB at Figure 2's aspect.
const MIN_PICTURE_WIDTH: u32 = 16;
const MAX_PICTURE_WIDTH: u32 = 4096;

fn not_found(id: &str) -> Status {
    Status::with_error_details(
        Code::NotFound,
        format!(
            "game_id: no game {id:?} (never created, closed, or closed after its idle timeout)"
        ),
        ErrorDetails::with_bad_request_violation("game_id", "no such game"),
    )
}

fn session_status(e: SessionError) -> Status {
    let message = e.to_string();
    match e {
        SessionError::Control(c) => Status::with_error_details(
            Code::InvalidArgument,
            message,
            ErrorDetails::with_bad_request_violation(c.field(), c.to_string()),
        ),
        SessionError::Over | SessionError::Broken => Status::failed_precondition(message),
        SessionError::Gone => Status::not_found(format!("game_id: {message} (closed meanwhile)")),
        SessionError::Game(_) | SessionError::Spawn(_) | SessionError::Render(_) => {
            Status::internal(message)
        }
    }
}

#[tonic::async_trait]
impl GameService for GameServer {
    async fn create_game(
        &self,
        request: Request<proto::CreateGameRequest>,
    ) -> Result<Response<proto::CreateGameResponse>, Status> {
        let r = request.into_inner();
        self.create(r).await.map(Response::new)
    }

    async fn step(
        &self,
        request: Request<proto::StepRequest>,
    ) -> Result<Response<proto::StepResponse>, Status> {
        let r = request.into_inner();
        GameServer::step(self, r).await.map(Response::new)
    }

    async fn close_game(
        &self,
        request: Request<proto::CloseGameRequest>,
    ) -> Result<Response<proto::CloseGameResponse>, Status> {
        let r = request.into_inner();
        self.close(r).await.map(Response::new)
    }

    async fn render_game(
        &self,
        request: Request<proto::RenderGameRequest>,
    ) -> Result<Response<proto::RenderGameResponse>, Status> {
        let r = request.into_inner();
        self.render(r).await.map(Response::new)
    }
}
