//! The game sections of a scenario: `[targets]`, `[game]` and `[noise]`
//! (SPEC §2, §7). All optional, with documented defaults.

use super::error::ScenarioError;
use super::validate::{finite_f32, positive};
use crate::world::EntryStretches;
use serde::Deserialize;

/// A preset of the team's behaviour (`[game] strategy`): a name for one
/// choice of `deploy` and `idle` (see [`SensorStrategy::spelled_out`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, strum::IntoStaticStr)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum SensorStrategy {
    /// The paper's: investigation and pursuit deployments, idle sensors as
    /// `idle` says (standing still unless told otherwise).
    #[default]
    Reward,
    /// Baseline: sensors never move and are never deployed.
    Static,
    /// Baseline: sensors wander to random free cells, never deployed.
    RandomWalk,
}

/// What a sensor with no task does (`[game] idle`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, strum::IntoStaticStr)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum IdleMotion {
    /// It stands where it is (the paper's static sensing).
    #[default]
    Stay,
    /// The paper's mobile sensing: at each map refresh it moves to the cell,
    /// within what it can reach before the next refresh, whose path has the
    /// greatest Σ R, and stays where nothing beats staying.
    Climb,
    /// It walks to a uniformly drawn free cell of its kind, then another.
    Waypoint,
}

impl SensorStrategy {
    /// The preset's `deploy`, and its `idle` (`None`: as `idle` is set).
    pub fn spelled_out(self) -> (bool, Option<IdleMotion>) {
        match self {
            SensorStrategy::Reward => (true, None),
            SensorStrategy::Static => (false, Some(IdleMotion::Stay)),
            SensorStrategy::RandomWalk => (false, Some(IdleMotion::Waypoint)),
        }
    }
}

/// Target arrivals and motion (`[targets]`).
#[derive(Debug, Clone, PartialEq)]
pub struct TargetParams {
    /// Targets entering over the game.
    pub count: u32,
    /// Mean time between arrivals (exponential inter-arrival times), s.
    pub mean_interarrival: f64,
    /// Speed range [v_min, v_max], v_min > 0.
    pub speed: [f32; 2],
    /// Heading-change period range [T_min, T_max], s.
    pub heading_interval: [f32; 2],
    /// Where targets may enter: computed from the area and the obstacles
    /// when the scenario is validated (empty in [`TargetParams::default`]; the
    /// game then computes it from the world itself).
    pub entry: EntryStretches,
}

/// Noise levels (`[noise]`), standard deviations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseParams {
    /// Target position process noise per step (m).
    pub position: f32,
    /// Target velocity process noise per step (m/s).
    pub velocity: f32,
    /// Detection measurement noise σ_z (m).
    pub detection: f32,
}

/// The loop (`[game]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GameParams {
    /// Seed of the run's single random generator.
    pub seed: u64,
    /// Integration step, s.
    pub dt: f64,
    /// Game length, s.
    pub duration: f64,
    /// Interval between map (field) refreshes, s.
    pub map_refresh: f64,
    /// Communication range between sensors (m); infinite by default.
    pub comm_range: f32,
    /// Interval between periodic state records in a trace, s.
    pub state_interval: f64,
    /// Run initial placement before the game.
    pub initial_placement: bool,
    /// Whether the planner deploys sensors to investigate and pursue.
    pub deploy: bool,
    /// What sensors with no task do.
    pub idle: IdleMotion,
    /// Idle sensors move at this fraction of their v_max, in (0, 1].
    pub idle_speed: f32,
    /// Two sensors closer than this are in conflict (one-step avoidance), m.
    pub min_separation: f32,
    /// Give up a pursuit after this long, s.
    pub pursuit_timeout: f64,
}

impl GameParams {
    /// Sets `deploy` and `idle` as the preset spells them out (`Reward`
    /// keeps `idle` as it is).
    pub fn set_strategy(&mut self, preset: SensorStrategy) {
        let (deploy, idle) = preset.spelled_out();
        self.deploy = deploy;
        self.idle = idle.unwrap_or(self.idle);
    }

    /// The run's strategy as summaries and traces name it: `reward` when the
    /// planner deploys (`reward+waypoint` with a moving idle), else the
    /// baseline's name (`static`, `randomwalk`) or the idle motion's (`climb`).
    pub fn strategy_label(&self) -> String {
        match (self.deploy, self.idle) {
            (true, IdleMotion::Stay) => "reward".into(),
            (true, idle) => format!("reward+{}", <&str>::from(idle)),
            (false, IdleMotion::Stay) => "static".into(),
            (false, IdleMotion::Waypoint) => "randomwalk".into(),
            (false, idle) => <&str>::from(idle).into(),
        }
    }
}

impl Default for TargetParams {
    fn default() -> Self {
        TargetParams {
            count: 10,
            mean_interarrival: 60.0,
            speed: [0.5, 1.0],
            heading_interval: [10.0, 40.0],
            entry: EntryStretches::default(),
        }
    }
}

impl Default for GameParams {
    fn default() -> Self {
        GameParams {
            seed: 1,
            dt: 0.5,
            duration: 1200.0,
            map_refresh: 10.0,
            comm_range: f32::INFINITY,
            state_interval: 5.0,
            initial_placement: false,
            deploy: true,
            idle: IdleMotion::Stay,
            idle_speed: 1.0,
            min_separation: 1.0,
            pursuit_timeout: 300.0,
        }
    }
}

impl Default for NoiseParams {
    fn default() -> Self {
        NoiseParams {
            position: 0.02,
            velocity: 0.01,
            detection: 0.3,
        }
    }
}

/// `[targets]` as written; a key left out (`None`) takes its default.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct TargetsFile {
    pub(crate) count: Option<i64>,
    pub(crate) mean_interarrival: Option<f64>,
    pub(crate) speed: Option<[f64; 2]>,
    pub(crate) heading_interval: Option<[f64; 2]>,
}

/// `[game]` as written; a key left out (`None`) takes its default.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct GameFile {
    pub(crate) seed: Option<u64>,
    pub(crate) dt: Option<f64>,
    pub(crate) duration: Option<f64>,
    pub(crate) map_refresh: Option<f64>,
    pub(crate) comm_range: Option<f64>,
    pub(crate) state_interval: Option<f64>,
    pub(crate) initial_placement: Option<bool>,
    pub(crate) strategy: Option<SensorStrategy>,
    pub(crate) deploy: Option<bool>,
    pub(crate) idle: Option<IdleMotion>,
    pub(crate) idle_speed: Option<f64>,
    pub(crate) min_separation: Option<f64>,
    pub(crate) pursuit_timeout: Option<f64>,
}

/// `[noise]` as written; a key left out (`None`) takes its default.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct NoiseFile {
    pub(crate) position: Option<f64>,
    pub(crate) velocity: Option<f64>,
    pub(crate) detection: Option<f64>,
}

fn pos(field: &str, v: Option<f64>, default: f64) -> Result<f64, ScenarioError> {
    v.map_or(Ok(default), |v| positive(field, v).map(|_| v))
}

fn sigma(field: &str, v: Option<f64>, default: f32) -> Result<f32, ScenarioError> {
    let Some(v) = v else { return Ok(default) };
    let single = finite_f32(field, v)?;
    if v < 0.0 {
        return Err(ScenarioError::OutOfRange {
            field: field.into(),
            value: v,
            expected: "a standard deviation >= 0",
        });
    }
    Ok(single)
}

fn range(field: &str, v: Option<[f64; 2]>, default: [f32; 2]) -> Result<[f32; 2], ScenarioError> {
    let Some([lo, hi]) = v else {
        return Ok(default);
    };
    let lo = positive(&format!("{field}[0]"), lo)?;
    let hi = positive(&format!("{field}[1]"), hi)?;
    if hi < lo {
        return Err(ScenarioError::OutOfRange {
            field: field.into(),
            value: hi as f64,
            expected: "[min, max] with max >= min",
        });
    }
    Ok([lo, hi])
}

/// The three sections, checked in the order their fields were always
/// checked (the first bad field is the one reported): the target count,
/// the game's clock and range, the rest of `[targets]`, the rest of
/// `[game]`, `[noise]`.
pub(super) fn validate(
    t: &TargetsFile,
    g: &GameFile,
    n: &NoiseFile,
) -> Result<(TargetParams, GameParams, NoiseParams), ScenarioError> {
    let count = target_count(t.count)?;
    let clock = clock(g)?;
    Ok((targets(t, count)?, game(g, clock)?, noise(n)?))
}

fn target_count(count: Option<i64>) -> Result<u32, ScenarioError> {
    match count {
        Some(c) if !(0..=100_000).contains(&c) => Err(ScenarioError::OutOfRange {
            field: "targets.count".into(),
            value: c as f64,
            expected: "0..=100000",
        }),
        Some(c) => Ok(c as u32),
        None => Ok(TargetParams::default().count),
    }
}

/// `game.dt`, `game.duration` (s) and `game.comm_range` (m), checked first.
struct Clock {
    dt: f64,
    duration: f64,
    comm_range: f32,
}

fn clock(g: &GameFile) -> Result<Clock, ScenarioError> {
    let d = GameParams::default();
    let dt = pos("game.dt", g.dt, d.dt)?;
    let duration = pos("game.duration", g.duration, d.duration)?;
    // A bound on the loop's length, whatever the step.
    if duration / dt > 1e8 {
        return Err(ScenarioError::OutOfRange {
            field: "game.duration".into(),
            value: duration,
            expected: "at most 1e8 steps of game.dt",
        });
    }
    let comm_range = match g.comm_range {
        Some(v) => positive("game.comm_range", v)?,
        None => f32::INFINITY,
    };
    Ok(Clock {
        dt,
        duration,
        comm_range,
    })
}

fn targets(t: &TargetsFile, count: u32) -> Result<TargetParams, ScenarioError> {
    let d = TargetParams::default();
    Ok(TargetParams {
        count,
        mean_interarrival: pos(
            "targets.mean_interarrival",
            t.mean_interarrival,
            d.mean_interarrival,
        )?,
        speed: range("targets.speed", t.speed, d.speed)?,
        heading_interval: range(
            "targets.heading_interval",
            t.heading_interval,
            d.heading_interval,
        )?,
        // Filled in by the scenario, which has the geometry.
        entry: EntryStretches::default(),
    })
}

fn game(g: &GameFile, clock: Clock) -> Result<GameParams, ScenarioError> {
    let d = GameParams::default();
    let (deploy, idle) = behaviour(g)?;
    Ok(GameParams {
        seed: g.seed.unwrap_or(d.seed),
        dt: clock.dt,
        duration: clock.duration,
        map_refresh: pos("game.map_refresh", g.map_refresh, d.map_refresh)?,
        comm_range: clock.comm_range,
        state_interval: pos("game.state_interval", g.state_interval, d.state_interval)?,
        initial_placement: g.initial_placement.unwrap_or(d.initial_placement),
        deploy,
        idle,
        idle_speed: idle_speed(g.idle_speed)?,
        min_separation: sigma("game.min_separation", g.min_separation, d.min_separation)?,
        pursuit_timeout: pos("game.pursuit_timeout", g.pursuit_timeout, d.pursuit_timeout)?,
    })
}

/// `deploy` and `idle` from the preset (`strategy`) and the keys that
/// spell it out; a key that contradicts the preset is refused, naming both.
fn behaviour(g: &GameFile) -> Result<(bool, IdleMotion), ScenarioError> {
    let d = GameParams::default();
    let Some(preset) = g.strategy else {
        return Ok((g.deploy.unwrap_or(d.deploy), g.idle.unwrap_or(d.idle)));
    };
    let (deploy, idle) = preset.spelled_out();
    let contradicts = |field: &str, written: String, means: String| ScenarioError::Contradiction {
        field: field.into(),
        written,
        other: "game.strategy".into(),
        other_written: format!("\"{}\"", <&str>::from(preset)),
        other_means: means,
    };
    if let Some(given) = g.deploy.filter(|&given| given != deploy) {
        return Err(contradicts(
            "game.deploy",
            given.to_string(),
            format!("deploy = {deploy}"),
        ));
    }
    match (idle, g.idle) {
        (Some(preset_idle), Some(given)) if given != preset_idle => Err(contradicts(
            "game.idle",
            format!("\"{}\"", <&str>::from(given)),
            format!("idle = \"{}\"", <&str>::from(preset_idle)),
        )),
        (Some(preset_idle), _) => Ok((deploy, preset_idle)),
        (None, given) => Ok((deploy, given.unwrap_or(d.idle))),
    }
}

fn idle_speed(v: Option<f64>) -> Result<f32, ScenarioError> {
    let Some(v) = v else {
        return Ok(GameParams::default().idle_speed);
    };
    let single = finite_f32("game.idle_speed", v)?;
    if !(v > 0.0 && v <= 1.0) {
        return Err(ScenarioError::OutOfRange {
            field: "game.idle_speed".into(),
            value: v,
            expected: "a fraction of each sensor's speed in (0, 1]",
        });
    }
    Ok(single)
}

fn noise(n: &NoiseFile) -> Result<NoiseParams, ScenarioError> {
    let d = NoiseParams::default();
    Ok(NoiseParams {
        position: sigma("noise.position", n.position, d.position)?,
        velocity: sigma("noise.velocity", n.velocity, d.velocity)?,
        detection: sigma("noise.detection", n.detection, d.detection)?,
    })
}
