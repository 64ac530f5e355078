//! The GameService's messages to and from the library's types: a
//! CreateGame request checked into a [`Setup`] (each refusal naming its
//! field), a Step's actions into [`Action`]s, observations and events into
//! replies. No game logic lives here.

use super::session::Setup;
use crate::game::control::observation::{
    ObservationOptions, TeamObservation, CHANNELS, MAX_WINDOW,
};
use crate::game::control::reward::RewardWeights;
use crate::game::control::{check_controlled, decision_steps, Action, Direction};
use crate::grid::GridShape;
use crate::service::proto;
use crate::service::wire::convert::game_scenario_from_snapshot;
use crate::service::wire::enums::ProtoEnum;
use crate::service::wire::field_encoding::little_endian;
pub(super) use crate::service::wire::field_encoding::Encoding;
use crate::service::wire::game_settings::GameSections;
use crate::service::wire::limits::Limits;
use crate::service::wire::snapshot_error::SnapshotError;
use crate::service::wire::status::ServiceError;
use crate::world::Scenario;
use glam::Vec2;

/// The most `dt` steps one game may last: with the targets, it bounds the
/// history a game keeps (trails and mode switches per step and agent).
pub const MAX_GAME_STEPS: f64 = 100_000.0;

fn bad(field: impl Into<String>, message: impl Into<String>) -> ServiceError {
    ServiceError::Field {
        field: field.into(),
        message: message.into(),
    }
}

/// The checked set-up of a CreateGame request.
pub(super) fn setup(r: &proto::CreateGameRequest, limits: &Limits) -> Result<Setup, ServiceError> {
    let scenario = scenario(r.scenario.as_ref(), limits)?;
    check_size(&scenario, limits)?;
    let controlled: Vec<usize> = r.controlled.iter().map(|&j| j as usize).collect();
    check_controlled(&controlled, scenario.world.sensors.len())
        .map_err(|e| bad(e.field(), e.problem()))?;
    let dt = scenario.game.dt;
    let interval = r.decision_interval.unwrap_or(dt);
    let Some(steps) = decision_steps(interval, dt) else {
        return Err(bad(
            "decision_interval",
            format!("{interval} s is not a positive whole multiple of dt = {dt} s"),
        ));
    };
    let window = r.observation.as_ref().and_then(|o| o.window).unwrap_or(11) as usize;
    if !(1..=MAX_WINDOW).contains(&window) {
        return Err(bad(
            "observation.window",
            format!("{window} is not in 1 to {MAX_WINDOW}"),
        ));
    }
    let encoding = Encoding::named(
        r.observation.as_ref().map_or(0, |o| o.encoding),
        "observation.encoding",
    )?;
    let reward = reward(r.reward.as_ref(), scenario.plan.reward.w_d as f64)?;
    Ok(Setup {
        seed: r.seed.unwrap_or(scenario.game.seed),
        scenario,
        controlled,
        steps,
        observation: ObservationOptions { window },
        encoding,
        reward,
        full_control: r.full_control,
    })
}

/// The game's scenario: a whole scenario file, or a world and its game
/// sections (typed or as TOML), through the scenario's one validation.
fn scenario(s: Option<&proto::GameScenario>, limits: &Limits) -> Result<Scenario, ServiceError> {
    use proto::game_scenario::Source;
    let g = match s.and_then(|s| s.source.as_ref()) {
        None => return Err(bad("scenario", "missing (`scenario_toml` or `snapshot`)")),
        Some(Source::ScenarioToml(text)) => {
            return Scenario::from_toml_str(text, "scenario_toml")
                .map_err(|e| bad("scenario.scenario_toml", e.to_string()))
        }
        Some(Source::Snapshot(g)) => g,
    };
    let world = (g.world.as_ref()).ok_or_else(|| bad("scenario.snapshot.world", "missing"))?;
    let (sections, typed) = match (&g.settings, g.settings_toml.is_empty()) {
        (Some(_), false) => {
            return Err(bad(
                "scenario.snapshot.settings",
                "give `settings` or `settings_toml`, not both",
            ))
        }
        (Some(settings), true) => (GameSections::from_message(settings), true),
        (None, _) => (GameSections::from_toml(&g.settings_toml), false),
    };
    let under = |e: SnapshotError| match e {
        SnapshotError::Invalid { field, message } => settings_or_world(&field, message, typed),
        other => other.into(),
    };
    game_scenario_from_snapshot(world, sections.map_err(under)?, limits).map_err(under)
}

/// The reward weights: each unset one 1 (w_d the scenario's), each given
/// one finite.
fn reward(o: Option<&proto::RewardOptions>, w_d: f64) -> Result<RewardWeights, ServiceError> {
    let mut reward = RewardWeights::with_w_d(w_d);
    let Some(o) = o else { return Ok(reward) };
    let weights = [
        ("reward.detection", o.detection, &mut reward.detection),
        ("reward.kth", o.kth, &mut reward.kth),
        ("reward.capture", o.capture, &mut reward.capture),
        ("reward.w_d", o.w_d, &mut reward.w_d),
    ];
    for (field, given, slot) in weights {
        match given {
            Some(v) if !v.is_finite() => return Err(bad(field, format!("{v} is not finite"))),
            Some(v) => *slot = v,
            None => {}
        }
    }
    reward.team_reward = o.team_reward;
    Ok(reward)
}

/// A snapshot-form refusal under its field: the game sections' (`game.dt`)
/// are `settings`' fields (typed) or keys of `settings_toml`, the rest the
/// world's.
fn settings_or_world(field: &str, message: String, typed: bool) -> ServiceError {
    let section = field.split(['.', '[']).next().unwrap_or_default();
    if field == "settings_toml" || field.starts_with("settings.") {
        bad(format!("scenario.snapshot.{field}"), message)
    } else if !["targets", "game", "noise", "sensing"].contains(&section) {
        bad(format!("scenario.snapshot.world.{field}"), message)
    } else if typed {
        bad(format!("scenario.snapshot.settings.{field}"), message)
    } else {
        bad(
            "scenario.snapshot.settings_toml",
            format!("{field}: {message}"),
        )
    }
}

/// The caps on what one game may hold: the snapshot caps on its world, at
/// most `max_tracks` targets (a track per target, with known ids) and
/// [`MAX_GAME_STEPS`].
fn check_size(scenario: &Scenario, limits: &Limits) -> Result<(), ServiceError> {
    let snapshot = crate::service::snapshot_of(scenario, &scenario.world, 0.0);
    // The snapshot's own caps, so a game's world is bounded as a
    // snapshot's is (a refusal names the snapshot's field).
    crate::service::scenario_from_snapshot(&snapshot, limits)?;
    let targets = scenario.targets.count as usize;
    if targets > limits.max_tracks {
        return Err(ServiceError::Quota {
            field: "scenario.scenario_toml".into(),
            message: format!(
                "[targets] count {targets}, over the limit of {} targets",
                limits.max_tracks
            ),
        });
    }
    let steps = scenario.game.duration / scenario.game.dt;
    if steps > MAX_GAME_STEPS {
        return Err(ServiceError::Quota {
            field: "scenario.scenario_toml".into(),
            message: format!(
                "duration / dt = {steps:.0} steps, over the limit of {MAX_GAME_STEPS} steps"
            ),
        });
    }
    Ok(())
}

/// A Step's actions, each one's own fields checked; the game checks the rest.
pub(super) fn actions(given: &[proto::Action]) -> Result<Vec<(usize, Action)>, ServiceError> {
    use proto::action::Action as A;
    given
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let action = match &a.action {
                None => {
                    return Err(bad(
                        format!("actions[{i}]"),
                        "no action (auto, stay, move or goto)",
                    ))
                }
                Some(A::Auto(_)) => Action::Auto,
                Some(A::Stay(_)) => Action::Stay,
                Some(A::Move(d)) => Action::Move(Direction::from_wire(*d).map_err(|_| {
                    bad(
                        format!("actions[{i}].move"),
                        "not one of the eight directions",
                    )
                })?),
                Some(A::Goto(p)) => Action::Goto(Vec2::new(p.x, p.y)),
            };
            Ok((a.sensor as usize, action))
        })
        .collect()
}

/// An observation, with each controlled sensor's reward, its windows in
/// `encoding`.
pub(super) fn observation(
    o: TeamObservation,
    rewards: &[f64],
    encoding: Encoding,
) -> proto::GameObservation {
    let sensors = o
        .sensors
        .into_iter()
        .enumerate()
        .map(|(i, s)| {
            let (window, window_little_endian) = match encoding {
                Encoding::Floats => (s.window, Default::default()),
                Encoding::LittleEndian => (Vec::new(), little_endian(s.window)),
            };
            proto::SensorObservation {
                sensor: s.sensor as u32,
                kind: s.kind.spec().proto,
                mode: s.mode.to_proto().into(),
                position: Some(proto::Point {
                    x: s.position.x,
                    y: s.position.y,
                }),
                radius: s.radius,
                speed: s.speed,
                window,
                reward: rewards.get(i).copied().unwrap_or(0.0),
                window_little_endian,
            }
        })
        .collect();
    proto::GameObservation {
        time: o.time,
        p_track_k: o.p_track_k,
        area_coverage: o.area_coverage,
        sensors,
    }
}

/// The spaces a client builds its agent on.
/// The bytes of the windows in one reply: W² cells × channels × 4 for
/// each controlled sensor.
pub(super) fn window_bytes(setup: &Setup) -> usize {
    let w = setup.observation.window;
    setup.controlled.len() * w * w * CHANNELS.len() * 4
}

pub(super) fn spaces(setup: &Setup) -> (proto::ObservationSpace, proto::ActionSpace) {
    // The spaces need the grid's shape only, not its masks (which the
    // game's own thread builds): the same shape `CellGrid::new` takes.
    let (min, max) = setup.scenario.world.area.bounds();
    let shape = &GridShape::over(min, max, setup.scenario.grid.cell);
    let origin = shape.origin;
    let far = origin + Vec2::new(shape.nx as f32, shape.ny as f32) * shape.cell;
    let game = &setup.scenario.game;
    let observation = proto::ObservationSpace {
        window: setup.observation.window as u32,
        channels: CHANNELS.iter().map(|c| c.to_string()).collect(),
        cell: shape.cell,
        nx: shape.nx as u32,
        ny: shape.ny as u32,
        origin: Some(proto::Point {
            x: origin.x,
            y: origin.y,
        }),
        kinds: setup
            .scenario
            .world
            .sensors
            .iter()
            .map(|s| s.kind.spec().proto)
            .collect(),
        dt: game.dt,
        duration: game.duration,
        steps_per_decision: setup.steps,
    };
    let action = proto::ActionSpace {
        sensors: setup.controlled.iter().map(|&j| j as u32).collect(),
        min: Some(proto::Point {
            x: origin.x,
            y: origin.y,
        }),
        max: Some(proto::Point { x: far.x, y: far.y }),
        full_control: setup.full_control,
    };
    (observation, action)
}
