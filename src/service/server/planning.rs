//! The answers of `PlanPath` and `Deploy`: a request's goal, costs and
//! busy sensors read, the planner's search or deployment run, the reply
//! built. The transport (the pool, limits, counts) is `server.rs`'s.

use super::compute::{fields_for, points};
use super::grid_cache::GridCache;
use crate::fields::cancel::Cancel;
use crate::fields::FieldBackend;
use crate::plan::deploy::{Bid, PlanContext};
use crate::plan::task::{plan_task, TaskKind};
use crate::plan::{free_cell_at, nearest_free_cell, shortest_route};
use crate::plan::{GridSearch, PlanError, SearchOutcome};
use crate::service::proto;
use crate::service::wire::convert::scenario_from_snapshot;
use crate::service::wire::enums::ProtoEnum;
use crate::service::wire::limits::Limits;
use crate::service::wire::status::ServiceError;
use crate::world::valid_sensor_ids;

pub(super) fn plan_path(
    req: &proto::PlanPathRequest,
    snap: &proto::WorldSnapshot,
    goal: proto::Point,
    limits: &Limits,
    grids: &GridCache,
    backend: &mut dyn FieldBackend,
    cancel: &Cancel,
) -> Result<proto::PlanPathResponse, ServiceError> {
    let (goal, cost) = goal_and_cost(req, goal)?;
    let j = req.sensor as usize;
    let by_length = cost == proto::PathCost::Length;
    // The shortest path needs the grid alone: no fields.
    let (scenario, grid, fields) = if by_length {
        let scenario = scenario_from_snapshot(snap, limits)?;
        let grid = grids.grid_for(&scenario);
        (scenario, grid, None)
    } else {
        let (scenario, grid, problem, fields) = fields_for(snap, limits, grids, backend, cancel)?;
        (scenario, grid, Some((problem, fields)))
    };
    let count = scenario.world.sensors.len();
    let sensor = scenario
        .world
        .sensors
        .get(j)
        .ok_or(PlanError::UnknownSensor { id: j, count })?;
    let goal = if req.nearest_free_goal {
        match nearest_free_cell(&grid, sensor.kind, goal) {
            Some(cell) => grid.shape.centre_of(cell),
            None => return Ok(proto::PlanPathResponse::default()),
        }
    } else {
        grid.shape
            .centre_of(free_cell_at(&grid, sensor.kind, goal, "goal")?)
    };
    let mut search = GridSearch::new(grid.shape.len());
    let (outcome, reward) = match &fields {
        None => match shortest_route(&grid, &mut search, sensor.kind, sensor.position, goal)? {
            Some(path) => (SearchOutcome::Found(path), 0.0),
            None => (SearchOutcome::NoPath { expansions: 0 }, 0.0),
        },
        Some((problem, fields)) => {
            let ctx = PlanContext::for_scenario(&scenario, &grid, problem, fields);
            ctx.path_to(&mut search, j, goal, "goal")?
        }
    };
    Ok(path_response(outcome, reward))
}

/// The request's goal as a finite point and its path cost, checked in that order.
fn goal_and_cost(
    req: &proto::PlanPathRequest,
    goal: proto::Point,
) -> Result<(glam::Vec2, proto::PathCost), ServiceError> {
    let goal = glam::Vec2::new(goal.x, goal.y);
    if !goal.is_finite() {
        return Err(ServiceError::Argument {
            field: "goal",
            message: "not a finite point".into(),
        });
    }
    let cost = proto::PathCost::try_from(req.cost).map_err(|_| ServiceError::Argument {
        field: "cost",
        message: format!("unknown path cost {}", req.cost),
    })?;
    Ok((goal, cost))
}

/// A search's outcome as the reply: the path with its reward, or how many
/// cells were expanded without reaching the goal.
fn path_response(outcome: SearchOutcome, reward: f32) -> proto::PlanPathResponse {
    match outcome {
        SearchOutcome::Found(path) => proto::PlanPathResponse {
            found: true,
            reward,
            path: points(&path.points),
            cost: path.cost,
            length: path.length,
            expansions: path.expansions as u64,
        },
        SearchOutcome::NoPath { expansions } => proto::PlanPathResponse {
            found: false,
            expansions: expansions as u64,
            ..Default::default()
        },
    }
}

pub(super) fn deploy(
    req: &proto::DeployRequest,
    snap: &proto::WorldSnapshot,
    limits: &Limits,
    grids: &GridCache,
    backend: &mut dyn FieldBackend,
    cancel: &Cancel,
) -> Result<proto::DeployResponse, ServiceError> {
    let (scenario, grid, problem, fields) = fields_for(snap, limits, grids, backend, cancel)?;
    let n = scenario.world.sensors.len();
    let mut busy = vec![false; n];
    for &b in &req.busy {
        *busy
            .get_mut(b as usize)
            .ok_or_else(|| ServiceError::Argument {
                field: "busy",
                message: format!("unknown sensor id {b} ({})", valid_sensor_ids(n)),
            })? = true;
    }
    let ctx = PlanContext::for_scenario(&scenario, &grid, &problem, &fields);
    let k = ctx.problem.k;
    let Some(task) = TaskKind::needed(ctx.track(req.target)?.observation(k), k) else {
        return Ok(proto::DeployResponse::default());
    };
    for (j, sensor) in snap.sensors.iter().enumerate() {
        busy[j] |= busy_in_mode(sensor.mode, task);
    }
    let mut search = GridSearch::new(grid.shape.len());
    let Some(plan) = plan_task(&ctx, &mut search, req.target, &busy, snap.time)? else {
        return Ok(proto::DeployResponse::default());
    };
    let candidates = plan
        .deployment
        .bids
        .iter()
        .enumerate()
        .map(|(j, bid)| {
            let (eligible, has_path, reward, reason) = match bid {
                Bid::Path { reward, .. } => (true, true, *reward, String::new()),
                Bid::NoFeasibleGoal => (true, false, 0.0, "no feasible goal".into()),
                Bid::Ineligible(why) => (false, false, 0.0, why.to_string()),
            };
            proto::Candidate {
                sensor: j as u32,
                eligible,
                has_path,
                reward,
                reason,
            }
        })
        .collect();
    let mut reply = proto::DeployResponse {
        task: plan.kind.to_proto().into(),
        waypoints: points(&plan.waypoints),
        candidates,
        ..Default::default()
    };
    if let Some((j, path, reward)) = plan.deployment.chosen_path() {
        reply.chosen = Some(j as u32);
        reply.path = points(&path.points);
        reply.length = path.length;
        reply.reward = reward;
    }
    Ok(reply)
}

/// Whether a sensor in `mode` is busy for `task`, as the game decides: a
/// pursuer for either task, an investigator for another investigation. An
/// investigator may be given a pursuit (pursuit takes over), unless the
/// request lists it in `busy`. (Modes were checked with the snapshot.)
fn busy_in_mode(mode: i32, task: TaskKind) -> bool {
    match proto::SensorMode::try_from(mode) {
        Ok(proto::SensorMode::Pursuing) => true,
        Ok(proto::SensorMode::Investigating) => task == TaskKind::Investigate,
        _ => false,
    }
}
