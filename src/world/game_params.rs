//! The game sections of a scenario: `[targets]`, `[game]` and `[noise]`
//! (SPEC §2, §7). All optional, with documented defaults.

use super::entry::EntryStretches;
use super::error::ScenarioError;
use super::validate::{finite_f32, positive};
use serde::Deserialize;

/// Which sensor behaviour runs the game.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorStrategy {
    /// The paper's: static sensing, investigation and pursuit deployments.
    #[default]
    Reward,
    /// Baseline: sensors never move and are never deployed.
    Static,
    /// Baseline: sensors wander to random free cells, never deployed.
    RandomWalk,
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
    /// Sensor behaviour.
    pub strategy: SensorStrategy,
    /// Two sensors closer than this are in conflict (one-step avoidance), m.
    pub min_separation: f32,
    /// Give up a pursuit after this long, s.
    pub pursuit_timeout: f64,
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
            strategy: SensorStrategy::Reward,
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

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TargetsFile {
    count: Option<i64>,
    mean_interarrival: Option<f64>,
    speed: Option<[f64; 2]>,
    heading_interval: Option<[f64; 2]>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct GameFile {
    seed: Option<u64>,
    dt: Option<f64>,
    duration: Option<f64>,
    map_refresh: Option<f64>,
    comm_range: Option<f64>,
    state_interval: Option<f64>,
    initial_placement: Option<bool>,
    strategy: Option<SensorStrategy>,
    min_separation: Option<f64>,
    pursuit_timeout: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct NoiseFile {
    position: Option<f64>,
    velocity: Option<f64>,
    detection: Option<f64>,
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

pub(super) fn validate(
    t: &TargetsFile,
    g: &GameFile,
    n: &NoiseFile,
) -> Result<(TargetParams, GameParams, NoiseParams), ScenarioError> {
    let d = (
        TargetParams::default(),
        GameParams::default(),
        NoiseParams::default(),
    );
    let count = match t.count {
        Some(c) if !(0..=100_000).contains(&c) => {
            return Err(ScenarioError::OutOfRange {
                field: "targets.count".into(),
                value: c as f64,
                expected: "0..=100000",
            })
        }
        Some(c) => c as u32,
        None => d.0.count,
    };
    let dt = pos("game.dt", g.dt, d.1.dt)?;
    let duration = pos("game.duration", g.duration, d.1.duration)?;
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
    Ok((
        TargetParams {
            count,
            mean_interarrival: pos(
                "targets.mean_interarrival",
                t.mean_interarrival,
                d.0.mean_interarrival,
            )?,
            speed: range("targets.speed", t.speed, d.0.speed)?,
            heading_interval: range(
                "targets.heading_interval",
                t.heading_interval,
                d.0.heading_interval,
            )?,
            // Filled in by the scenario, which has the geometry.
            entry: EntryStretches::default(),
        },
        GameParams {
            seed: g.seed.unwrap_or(d.1.seed),
            dt,
            duration,
            map_refresh: pos("game.map_refresh", g.map_refresh, d.1.map_refresh)?,
            comm_range,
            state_interval: pos("game.state_interval", g.state_interval, d.1.state_interval)?,
            initial_placement: g.initial_placement.unwrap_or(d.1.initial_placement),
            strategy: g.strategy.unwrap_or_default(),
            min_separation: sigma("game.min_separation", g.min_separation, d.1.min_separation)?,
            pursuit_timeout: pos(
                "game.pursuit_timeout",
                g.pursuit_timeout,
                d.1.pursuit_timeout,
            )?,
        },
        NoiseParams {
            position: sigma("noise.position", n.position, d.2.position)?,
            velocity: sigma("noise.velocity", n.velocity, d.2.velocity)?,
            detection: sigma("noise.detection", n.detection, d.2.detection)?,
        },
    ))
}
