//! The GameService's messages to and from the library's types: a
//! CreateGame request checked into a [`Setup`] (each refusal naming its
//! field), a Step's actions into [`Action`]s, observations and events into
//! replies. No game logic lives here.

use super::session::Setup;
use crate::game::control::observation::{
    ObservationOptions, TeamObservation, CHANNELS, MAX_WINDOW,
};
use crate::game::control::reward::RewardWeights;
use crate::game::control::{decision_steps, Action, Direction};
use crate::game::sensor::SensorMode;
use crate::game::Record;
use crate::grid::GridShape;
use crate::service::proto;
use crate::service::wire::convert::game_scenario_from_snapshot;
use crate::service::wire::field_encoding::little_endian;
pub(super) use crate::service::wire::field_encoding::Encoding;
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

/// The checked set-up of a CreateGame request, and its grid.
pub(super) fn setup(r: &proto::CreateGameRequest, limits: &Limits) -> Result<Setup, ServiceError> {
    use proto::game_scenario::Source;
    let source = r.scenario.as_ref().and_then(|s| s.source.as_ref());
    let scenario = match source {
        None => return Err(bad("scenario", "missing (`scenario_toml` or `snapshot`)")),
        Some(Source::ScenarioToml(text)) => Scenario::from_toml_str(text, "scenario_toml")
            .map_err(|e| bad("scenario.scenario_toml", e.to_string()))?,
        Some(Source::Snapshot(g)) => {
            let world = g
                .world
                .as_ref()
                .ok_or_else(|| bad("scenario.snapshot.world", "missing"))?;
            game_scenario_from_snapshot(world, &g.settings_toml, limits).map_err(|e| match e {
                SnapshotError::Invalid { field, message } => settings_or_world(&field, message),
                other => other.into(),
            })?
        }
    };
    check_size(&scenario, limits)?;
    let n = scenario.world.sensors.len();
    let mut controlled = Vec::with_capacity(r.controlled.len());
    for (i, &j) in r.controlled.iter().enumerate() {
        let j = j as usize;
        if j >= n {
            return Err(bad(
                format!("controlled[{i}]"),
                format!("no sensor {j} (the game has {n})"),
            ));
        }
        if controlled.contains(&j) {
            return Err(bad(
                format!("controlled[{i}]"),
                format!("sensor {j} is listed twice"),
            ));
        }
        controlled.push(j);
    }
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
    let mut reward = RewardWeights::with_w_d(scenario.plan.reward.w_d as f64);
    if let Some(o) = &r.reward {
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
    }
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

/// A snapshot-form refusal under its field: the game sections'
/// (`game.dt`) are keys of `settings_toml`, the rest the world's.
fn settings_or_world(field: &str, message: String) -> ServiceError {
    let section = field.split(['.', '[']).next().unwrap_or_default();
    if field == "settings_toml" {
        bad("scenario.snapshot.settings_toml", message)
    } else if ["targets", "game", "noise", "sensing"].contains(&section) {
        bad(
            "scenario.snapshot.settings_toml",
            format!("{field}: {message}"),
        )
    } else {
        bad(format!("scenario.snapshot.world.{field}"), message)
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
                Some(A::Move(d)) => {
                    let d = usize::try_from(*d).ok().filter(|d| (1..=8).contains(d));
                    let d = d.ok_or_else(|| {
                        bad(
                            format!("actions[{i}].move"),
                            "not one of the eight directions",
                        )
                    })?;
                    Action::Move(Direction::ALL[d - 1])
                }
                Some(A::Goto(p)) => Action::Goto(Vec2::new(p.x, p.y)),
            };
            Ok((a.sensor as usize, action))
        })
        .collect()
}

fn mode(m: SensorMode) -> proto::SensorMode {
    match m {
        SensorMode::Sensing => proto::SensorMode::Sensing,
        SensorMode::Communicating => proto::SensorMode::Communicating,
        SensorMode::Investigating => proto::SensorMode::Investigating,
        SensorMode::Pursuing => proto::SensorMode::Pursuing,
        SensorMode::AvoidingObstacles => proto::SensorMode::AvoidingObstacles,
    }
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
                mode: mode(s.mode).into(),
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

/// An event of the interval.
pub(super) fn event(r: &Record) -> proto::GameEvent {
    use proto::GameEventKind as K;
    let (kind, t, sensor, target) = match *r {
        Record::Detection {
            t, sensor, target, ..
        } => (K::Detection, t, Some(sensor), target),
        Record::Deploy {
            t, sensor, target, ..
        } => (K::Deployment, t, Some(sensor), target),
        Record::Capture {
            t, sensor, target, ..
        } => (K::Capture, t, Some(sensor), target),
        Record::Escape { t, target } => (K::Escape, t, None, target),
        _ => (K::Unspecified, 0.0, None, 0),
    };
    proto::GameEvent {
        kind: kind.into(),
        t,
        sensor: sensor.map(|s| s as u32),
        target,
        record_json: serde_json::to_string(r).unwrap_or_default(),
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
