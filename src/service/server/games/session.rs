//! One held game: a thread of its own owning the scenario, a CPU field
//! backend and the `Game` that borrows them, answering commands one at a
//! time — so a game's Steps are serialized by construction and `Game<'a>`
//! needs no owned form (it never leaves its thread). Dropping the last
//! [`Session`] handle ends the thread after the command it is on.

use crate::fields::cpu::CpuBackend;
use crate::game::control::observation::{ObservationOptions, TeamObservation};
use crate::game::control::reward::RewardWeights;
use crate::game::control::{Action, ControlError};
use crate::game::{FinalState, Game, GameError, PlayError, Record, Summary};
use crate::render::{RenderError, Rgb};
use crate::service::wire::field_encoding::Encoding;
use crate::world::Scenario;
use std::sync::mpsc;
use tokio::sync::oneshot;

/// Everything a game is set up with, checked.
pub(super) struct Setup {
    pub(super) scenario: Scenario,
    pub(super) seed: u64,
    pub(super) controlled: Vec<usize>,
    pub(super) steps: u64,
    pub(super) observation: ObservationOptions,
    /// How the windows travel.
    pub(super) encoding: Encoding,
    pub(super) reward: RewardWeights,
    pub(super) full_control: bool,
}

/// What a command can fail with.
#[derive(Debug, thiserror::Error)]
pub(super) enum SessionError {
    #[error(transparent)]
    Control(#[from] ControlError),
    #[error("the game is over (it reached its duration); close it")]
    Over,
    #[error("the game failed: {0}")]
    Game(#[from] GameError),
    #[error("the game's thread has ended")]
    Gone,
    #[error("cannot start the game's thread: {0}")]
    Spawn(std::io::Error),
    #[error("the game failed in an earlier Step; it has nothing to draw: close it")]
    Broken,
    #[error("drawing the game: {0}")]
    Render(#[from] RenderError),
}

impl From<PlayError> for SessionError {
    fn from(e: PlayError) -> SessionError {
        match e {
            PlayError::Control(c) => SessionError::Control(c),
            PlayError::Game(g) => SessionError::Game(g),
        }
    }
}

/// One interval played.
pub(super) struct Played {
    pub(super) observation: TeamObservation,
    /// Per controlled sensor, in `controlled` order.
    pub(super) rewards: Vec<f64>,
    pub(super) events: Vec<Record>,
    pub(super) steps: u64,
    /// Set once the game reached its duration.
    pub(super) summary: Option<Summary>,
}

enum Command {
    Step(
        Vec<(usize, Action)>,
        oneshot::Sender<Result<Played, SessionError>>,
    ),
    Close(oneshot::Sender<Result<Option<Summary>, SessionError>>),
    /// A picture `width` pixels wide (0: its own width).
    Render(u32, oneshot::Sender<Result<Rgb, SessionError>>),
}

/// The handle of a running game.
pub(super) struct Session {
    commands: mpsc::Sender<Command>,
}

impl Session {
    /// Starts the game's thread and waits for its set-up: the handle and
    /// the observation at time 0.
    pub(super) async fn start(setup: Setup) -> Result<(Session, TeamObservation), SessionError> {
        let (commands, inbox) = mpsc::channel();
        let (ready, set_up) = oneshot::channel();
        std::thread::Builder::new()
            .name("marcopolo-game".into())
            .spawn(move || play(setup, inbox, ready))
            .map_err(SessionError::Spawn)?;
        let first = set_up.await.map_err(|_| SessionError::Gone)??;
        Ok((Session { commands }, first))
    }

    /// Plays one interval with `actions`.
    pub(super) async fn step(&self, actions: Vec<(usize, Action)>) -> Result<Played, SessionError> {
        let (reply, answer) = oneshot::channel();
        self.commands
            .send(Command::Step(actions, reply))
            .map_err(|_| SessionError::Gone)?;
        answer.await.map_err(|_| SessionError::Gone)?
    }

    /// The game's picture now (its final state once over).
    pub(super) async fn render(&self, width: u32) -> Result<Rgb, SessionError> {
        let (reply, answer) = oneshot::channel();
        self.commands
            .send(Command::Render(width, reply))
            .map_err(|_| SessionError::Gone)?;
        answer.await.map_err(|_| SessionError::Gone)?
    }

    /// Ends the game: its summary as played (none when it failed and
    /// has none).
    pub(super) async fn close(&self) -> Result<Option<Summary>, SessionError> {
        let (reply, answer) = oneshot::channel();
        self.commands
            .send(Command::Close(reply))
            .map_err(|_| SessionError::Gone)?;
        answer.await.map_err(|_| SessionError::Gone)?
    }
}

/// The game's thread.
fn play(
    setup: Setup,
    inbox: mpsc::Receiver<Command>,
    ready: oneshot::Sender<Result<TeamObservation, SessionError>>,
) {
    let mut backend = CpuBackend::new();
    let started = Game::new(&setup.scenario, &mut backend, setup.seed, None)
        .map_err(SessionError::from)
        .and_then(|mut g| {
            g.take_control(&setup.controlled, setup.full_control)?;
            Ok(g)
        });
    let mut game = match started {
        Ok(g) => {
            let first = g.observe(&setup.controlled, &setup.observation);
            if ready.send(Ok(first)).is_err() {
                return;
            }
            Some(g)
        }
        Err(e) => {
            let _ = ready.send(Err(e));
            return;
        }
    };
    let mut summary: Option<Summary> = None;
    // What the pictures of a game that reached its duration draw.
    let mut last_state: Option<FinalState> = None;
    while let Ok(command) = inbox.recv() {
        match command {
            Command::Step(actions, reply) => {
                let answer = match game.as_mut() {
                    None => Err(SessionError::Over),
                    Some(g) => step(g, &setup, &actions),
                };
                let answer = match answer {
                    Ok(mut p) if game.as_ref().is_some_and(|g| g.is_over()) => {
                        match game.take().expect("playing").finish() {
                            Ok((s, state)) => {
                                p.summary = Some(s.clone());
                                summary = Some(s);
                                last_state = Some(state);
                                Ok(p)
                            }
                            Err(e) => Err(e.into()),
                        }
                    }
                    // A game whose loop failed is not played on.
                    Err(SessionError::Game(e)) => {
                        game = None;
                        Err(SessionError::Game(e))
                    }
                    other => other,
                };
                let _ = reply.send(answer);
            }
            Command::Close(reply) => {
                let answer = match game.take() {
                    Some(g) => g.finish().map(|(s, _)| Some(s)).map_err(Into::into),
                    None => Ok(summary.take()),
                };
                let _ = reply.send(answer);
                return;
            }
            Command::Render(width, reply) => {
                let state = game.as_ref().map(Game::state);
                let answer = match state.as_ref().or(last_state.as_ref()) {
                    Some(state) => {
                        let svg = crate::render::svg(&setup.scenario, state, None, "game");
                        crate::render::rgb(&svg, width).map_err(SessionError::from)
                    }
                    None => Err(SessionError::Broken),
                };
                let _ = reply.send(answer);
            }
        }
    }
}

/// One interval: the actions checked and set (or nothing changes), the
/// steps played, the rewards and the observation after.
fn step(
    game: &mut Game<'_>,
    setup: &Setup,
    actions: &[(usize, Action)],
) -> Result<Played, SessionError> {
    let played = game.play(
        actions,
        setup.steps,
        &setup.controlled,
        &setup.reward,
        &setup.observation,
    )?;
    Ok(Played {
        observation: played.observation,
        rewards: played.rewards,
        events: played.interval.events,
        steps: played.interval.steps,
        summary: None,
    })
}
