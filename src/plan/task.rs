//! A track's deployment as one plan: which task the track needs
//! (investigation of a partially-observed track, pursuit of a fully-observed
//! one), the chosen sensor's A* path, and what it does after the path (the
//! sweep inside the C-target, or the pursuit strategy's waypoints).
//!
//! [`TaskKind::needed`] is the one rule for which task a track needs;
//! [`plan_task`] plans who takes it and how. The game's local planner and
//! the service's `Deploy` RPC both call it, so a game driven through the
//! service makes the very same decisions. It is not the game's bookkeeping
//! (who is busy, task timeouts): see [`crate::game`].

use super::deploy::{investigate, sweep_waypoints, Bid, Deployment, PlanContext};
use super::pursuit::pursue;
use super::{GridSearch, PlanError};
use crate::tracking::Observation;
use glam::Vec2;

/// The two deployment tasks of SPEC §5–§6.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TaskKind {
    /// Go to a feasible observation cell of a partially-observed track, then sweep.
    Investigate,
    /// A UGV heads for the pursuit strategy's waypoints of a fully-observed track.
    Pursue,
}

impl TaskKind {
    /// The task a target observed this well needs, k detections needed: the
    /// one rule. Pursuit once fully observed; investigation when partially
    /// observed with k ≥ 3 (with k = 2 the one detection defines no line to
    /// investigate); none otherwise. The game adds its bookkeeping (nobody on
    /// it yet); [`plan_task`] plans what this says.
    pub fn needed(observation: Observation, k: u32) -> Option<TaskKind> {
        match observation {
            Observation::Full => Some(TaskKind::Pursue),
            Observation::Partial if k >= 3 => Some(TaskKind::Investigate),
            _ => None,
        }
    }

    /// `"investigate"` or `"pursue"`, as in traces and the `Deploy` RPC.
    pub fn name(self) -> &'static str {
        match self {
            TaskKind::Investigate => "investigate",
            TaskKind::Pursue => "pursue",
        }
    }
}

/// Every sensor's bid for a track's task, the choice, and the chosen
/// sensor's waypoints after its path.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskPlan {
    /// The task the track needs.
    pub kind: TaskKind,
    /// Bids by sensor id and the chosen one.
    pub deployment: Deployment,
    /// Investigation: the sweep inside the C-target, after the path.
    /// Pursuit: the strategy's waypoints; the path leads to the first.
    /// Empty without a chosen sensor.
    pub waypoints: Vec<Vec2>,
}

/// What a deployment asks of the chosen sensor: plain data, the same whether
/// planned in process or received from a server.
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    /// The task.
    pub kind: TaskKind,
    /// The chosen sensor.
    pub sensor: usize,
    /// Its A* path (cell centres).
    pub path: Vec<Vec2>,
    /// The path's length.
    pub length: f32,
    /// Σ R along the path.
    pub reward: f32,
    /// How many sensors bid with a path.
    pub candidates: usize,
    /// See [`TaskPlan::waypoints`].
    pub waypoints: Vec<Vec2>,
}

impl TaskPlan {
    /// The chosen sensor's assignment, if any sensor had a path.
    pub fn assignment(&self) -> Option<Assignment> {
        let (sensor, path, reward) = self.deployment.chosen_path()?;
        Some(Assignment {
            kind: self.kind,
            sensor,
            path: path.points.clone(),
            length: path.length,
            reward,
            candidates: self
                .deployment
                .bids
                .iter()
                .filter(|b| matches!(b, Bid::Path { .. }))
                .count(),
            waypoints: self.waypoints.clone(),
        })
    }
}

/// Plans the task the track of `target` needs ([`TaskKind::needed`]), `None`
/// when it needs none. `busy[j]` marks sensors that may not take the task
/// (for pursuit: those already pursuing).
pub fn plan_task(
    ctx: &PlanContext<'_>,
    search: &mut GridSearch,
    target: u64,
    busy: &[bool],
    now: f64,
) -> Result<Option<TaskPlan>, PlanError> {
    let k = ctx.problem.k;
    match TaskKind::needed(ctx.track(target)?.observation(k), k) {
        None => Ok(None),
        Some(TaskKind::Pursue) => {
            let plan = pursue(ctx, search, target, busy, now)?;
            Ok(Some(TaskPlan {
                kind: TaskKind::Pursue,
                deployment: plan.deployment,
                waypoints: plan.waypoints,
            }))
        }
        Some(TaskKind::Investigate) => plan_investigation(ctx, target, busy, now).map(Some),
    }
}

/// The investigation of a partially-observed track: the best bid's path and
/// the sweep after it.
fn plan_investigation(
    ctx: &PlanContext<'_>,
    target: u64,
    busy: &[bool],
    now: f64,
) -> Result<TaskPlan, PlanError> {
    let deployment = investigate(ctx, target, busy, now)?;
    let waypoints = match deployment.chosen_path() {
        Some((j, path, _)) => {
            let goal = *path.points.last().expect("paths have a cell");
            investigation_sweep(ctx, j, goal, ctx.cone_index(target)?)
        }
        None => Vec::new(),
    };
    Ok(TaskPlan {
        kind: TaskKind::Investigate,
        deployment,
        waypoints,
    })
}

/// The sweep sensor `j` flies inside cone `t` after reaching `goal`: as
/// long a path as `[investigation] sweep_timeout` allows at its speed.
fn investigation_sweep(ctx: &PlanContext<'_>, j: usize, goal: Vec2, t: usize) -> Vec<Vec2> {
    let sensor = &ctx.world.sensors[j];
    let cone = ctx.problem.tracks[t];
    let shape = ctx.problem.cone_shape(sensor.radius);
    let inv = ctx.params.investigation;
    sweep_waypoints(
        ctx.grid,
        sensor.kind,
        &cone,
        &shape,
        cone.to_frame(goal).y,
        inv.sweep_spacing,
        inv.sweep_timeout * sensor.speed,
    )
}
