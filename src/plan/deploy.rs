//! Investigation deployment for partially-observed tracks, and the sweep
//! manoeuvre inside a C-target (SPEC §5–§6).
//!
//! Every eligible sensor (free, and not one that already detected the
//! target) searches for its cheapest path to a *feasible* observation cell of
//! the track: P_R > ε and reachable before the target gets there, judged from
//! the path length, the sensor's speed and the target's estimated speed along
//! its line. The candidate with the greatest path reward Σ R is deployed.

use super::astar::{Goal, GridSearch, Path, SearchOutcome};
use super::reward::RewardField;
use super::PlanError;
use crate::fields::ctarget::{ConeShape, TrackCone};
use crate::fields::{FieldProblem, FieldSet};
use crate::grid::CellGrid;
use crate::world::{PlanParams, SensorKind, World};
use glam::Vec2;

/// What planning reads: the world, its grid, the fields and the parameters.
#[derive(Clone, Copy)]
pub struct PlanContext<'a> {
    /// Sensors (positions, speeds, kinds) and tracks.
    pub world: &'a World,
    /// Cells and masks.
    pub grid: &'a CellGrid,
    /// The problem the fields were computed for (its tracks are the cones).
    pub problem: &'a FieldProblem,
    /// The fields.
    pub fields: &'a FieldSet,
    /// Reward weights and pursuit/investigation parameters.
    pub params: &'a PlanParams,
}

/// One sensor's bid for a deployment.
#[derive(Debug, Clone, PartialEq)]
pub enum Bid {
    /// A feasible path and its reward.
    Path {
        /// The path to the goal cell.
        path: Path,
        /// Σ R along it.
        reward: f32,
    },
    /// The sensor is eligible but no feasible goal is reachable.
    NoFeasibleGoal,
    /// The sensor may not take this deployment.
    Ineligible(&'static str),
}

/// The outcome of a deployment decision.
#[derive(Debug, Clone, PartialEq)]
pub struct Deployment {
    /// Target id of the track.
    pub target: u64,
    /// The chosen sensor, if any bid had a path.
    pub chosen: Option<usize>,
    /// Every sensor's bid, by sensor id.
    pub bids: Vec<Bid>,
}

impl Deployment {
    /// The chosen sensor's path and reward.
    pub fn chosen_path(&self) -> Option<(usize, &Path, f32)> {
        let j = self.chosen?;
        match &self.bids[j] {
            Bid::Path { path, reward } => Some((j, path, *reward)),
            _ => None,
        }
    }

    /// Picks the greatest reward (lowest id on ties).
    pub(super) fn decide(target: u64, bids: Vec<Bid>) -> Deployment {
        let mut chosen: Option<(usize, f32)> = None;
        for (j, bid) in bids.iter().enumerate() {
            if let Bid::Path { reward, .. } = bid {
                if chosen.is_none_or(|(_, best)| *reward > best) {
                    chosen = Some((j, *reward));
                }
            }
        }
        Deployment {
            target,
            chosen: chosen.map(|c| c.0),
            bids,
        }
    }
}

impl<'a> PlanContext<'a> {
    /// The context of a scenario's own world and plan parameters.
    pub fn for_scenario(
        scenario: &'a crate::world::Scenario,
        grid: &'a CellGrid,
        problem: &'a FieldProblem,
        fields: &'a FieldSet,
    ) -> PlanContext<'a> {
        PlanContext {
            world: &scenario.world,
            grid,
            problem,
            fields,
            params: &scenario.plan,
        }
    }
}

impl PlanContext<'_> {
    /// Index of the cone of target `target` in the problem's tracks.
    pub fn cone_index(&self, target: u64) -> Result<usize, PlanError> {
        self.problem
            .tracks
            .iter()
            .position(|c| c.target == target)
            .ok_or(PlanError::UnknownTrack(target))
    }

    /// The world's track of `target`.
    pub fn track(&self, target: u64) -> Result<&'_ crate::world::Track, PlanError> {
        self.world
            .tracks
            .iter()
            .find(|t| t.target == target)
            .ok_or(PlanError::UnknownTrack(target))
    }

    /// The sensors that detected `target`.
    pub fn detectors(&self, target: u64) -> Vec<usize> {
        self.track(target)
            .map(|t| t.detections.iter().map(|d| d.sensor).collect())
            .unwrap_or_default()
    }

    /// Sensor `sensor`'s A* path to the cell of `goal` over its reward costs
    /// (all partially-observed tracks), and the path's reward Σ R (0 without
    /// a path). `what` names the goal in errors.
    pub fn path_to(
        &self,
        search: &mut GridSearch,
        sensor: usize,
        goal: Vec2,
        what: &'static str,
    ) -> Result<(SearchOutcome, f32), PlanError> {
        let count = self.world.sensors.len();
        let s = self
            .world
            .sensors
            .get(sensor)
            .ok_or(PlanError::UnknownSensor { id: sensor, count })?;
        let end = super::free_cell_at(self.grid, s.kind, goal, what)?;
        let start = super::nearest_free_cell(self.grid, s.kind, s.position).ok_or(
            PlanError::StartNotFree {
                cell: 0,
                kind: s.kind,
            },
        )?;
        let rewards = self.reward_field(sensor, None, false);
        let outcome = search.search(self.grid, s.kind, start, &Goal::Cell(end), &rewards)?;
        let reward = match &outcome {
            SearchOutcome::Found(path) => rewards.path_reward(path),
            SearchOutcome::NoPath { .. } => 0.0,
        };
        Ok((outcome, reward))
    }

    /// The reward field of `sensor` for the cone `t` (or all partial tracks).
    pub fn reward_field(&self, sensor: usize, t: Option<usize>, pursuit: bool) -> RewardField {
        let partial: Vec<bool> = self.problem.tracks.iter().map(|c| c.partial).collect();
        RewardField::for_sensor(
            self.fields,
            sensor,
            t,
            &partial,
            self.params.reward,
            pursuit,
        )
    }
}

/// Estimated time for the target to reach the frame ordinate of `p`, counted
/// from `now` (negative once it has passed; infinite for a stationary target).
pub fn target_time_to(cone: &TrackCone, p: Vec2, now: f64) -> f32 {
    let y = cone.to_frame(p).y;
    if cone.speed <= 0.0 {
        return f32::INFINITY;
    }
    y / cone.speed - (now - cone.last_time) as f32
}

/// Deploys a sensor to investigate the partially observed track of `target`.
/// `busy[j]` marks sensors already investigating or pursuing.
pub fn investigate(
    ctx: &PlanContext<'_>,
    search: &mut GridSearch,
    target: u64,
    busy: &[bool],
    now: f64,
) -> Result<Deployment, PlanError> {
    let t = ctx.cone_index(target)?;
    let cone = ctx.problem.tracks[t];
    let detectors = ctx.detectors(target);
    let mut bids = Vec::with_capacity(ctx.world.sensors.len());
    for (j, sensor) in ctx.world.sensors.iter().enumerate() {
        if detectors.contains(&j) {
            bids.push(Bid::Ineligible("already detected this target"));
            continue;
        }
        if busy.get(j).copied().unwrap_or(false) {
            bids.push(Bid::Ineligible("busy investigating or pursuing"));
            continue;
        }
        let Some(start) = super::nearest_free_cell(ctx.grid, sensor.kind, sensor.position) else {
            bids.push(Bid::NoFeasibleGoal);
            continue;
        };
        let p_r = ctx.fields.p_r_of(t, j);
        let epsilon = ctx.problem.epsilon;
        let speed = sensor.speed;
        let feasible = |cell: usize, length: f32| {
            let v = p_r[cell];
            !v.is_nan()
                && v > epsilon
                && length / speed < target_time_to(&cone, ctx.grid.shape.centre_of(cell), now)
        };
        let rewards = ctx.reward_field(j, Some(t), false);
        match search.search(
            ctx.grid,
            sensor.kind,
            start,
            &Goal::Predicate(&feasible),
            &rewards,
        )? {
            SearchOutcome::Found(path) => {
                let reward = rewards.path_reward(&path);
                bids.push(Bid::Path { path, reward });
            }
            SearchOutcome::NoPath { .. } => bids.push(Bid::NoFeasibleGoal),
        }
    }
    Ok(Deployment::decide(target, bids))
}

/// The sweep inside a C-target: a zig-zag across the cone, orthogonal to its
/// bisector, from `from_y` forwards, `spacing`·r apart, each leg reaching the
/// cone's edges less one radius (so the disc still covers the edge). Waypoints
/// a sensor of `kind` may not occupy are dropped.
pub fn sweep_waypoints(
    grid: &CellGrid,
    kind: SensorKind,
    cone: &TrackCone,
    shape: &ConeShape,
    from_y: f32,
    spacing: f32,
    legs: usize,
) -> Vec<Vec2> {
    let step = (spacing * shape.radius).max(grid.shape.cell);
    let tan = shape.half_angle.tan();
    let x_axis = cone.x_axis();
    (0..legs)
        .map(|i| {
            let y = from_y.max(0.0) + i as f32 * step;
            let half = (shape.half_width + y * tan - shape.radius).max(0.0);
            let x = if i % 2 == 0 { -half } else { half };
            cone.origin + x_axis * x + cone.axis * y
        })
        .filter(|p| {
            grid.shape
                .cell_at(*p)
                .is_some_and(|c| grid.is_free(kind, c))
        })
        .collect()
}
