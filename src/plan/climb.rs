//! The paper's mobile sensing mode (SPEC §6, "Sensing mode"): at a map
//! refresh each idle sensor moves to the free cell, among those it can reach
//! before the next refresh, whose cheapest reward-cost path has the greatest
//! Σ R (R = w_R·P_R + w_S·ΔP_S^k − w_d·d), and stays where nothing beats
//! staying (worth w_R·P_R of its own cell). Idle sensors choose one at a
//! time, best first (ties to the lower id), each seeing the cells already
//! chosen (no two go to one cell, nor to a cell another sensor stands on),
//! and a move that would take the team's area coverage below A_min is
//! refused.
//!
//! Not a deployment: no track asks for these moves. The fields are those
//! of the refresh, not recomputed after each choice: a later chooser sees
//! the chosen cells taken and the area they cover, but its ΔP_S^k is still
//! the refresh's (so two climbers may both count the same gain).

use super::area::AreaGuard;
use super::astar::{Explore, GridSearch, Path};
use super::deploy::PlanContext;
use super::PlanError;

/// One idle sensor's move.
#[derive(Debug, Clone, PartialEq)]
pub struct IdleMove {
    /// The sensor.
    pub sensor: usize,
    /// Its cheapest reward-cost path to the chosen cell.
    pub path: Path,
    /// Σ R along it.
    pub reward: f32,
    /// What staying would have earned (the move beats it).
    pub stay: f32,
}

/// A sensor's reachable cells by Σ R of their cheapest path, best first
/// (ties to the lower cell), and what staying earns.
struct Options {
    sensor: usize,
    start: usize,
    stay: f32,
    cells: Vec<(f32, usize)>,
}

/// The moves of the `idle` sensors, each within `reach[i]` metres of path
/// (the order they were chosen in). Sensors that stay have no move.
pub fn climb(
    ctx: &PlanContext<'_>,
    search: &mut GridSearch,
    idle: &[usize],
    reach: &[f32],
) -> Result<Vec<IdleMove>, PlanError> {
    let mut pool = Vec::new();
    for (&j, &reach) in idle.iter().zip(reach) {
        if let Some(options) = options(ctx, search, j, reach)? {
            pool.push(options);
        }
    }
    // Cells taken: where every sensor stands, then the chosen goals.
    let shape = ctx.grid.shape;
    let mut taken: Vec<usize> = ctx
        .world
        .sensors
        .iter()
        .filter_map(|s| shape.cell_at(s.position))
        .collect();
    let mut world = ctx.world.clone();
    let mut moves = Vec::new();
    loop {
        // Each sensor's best cell not taken that keeps A_min, and the one
        // that gains most over staying goes first.
        let mut best: Option<(f32, usize, f32, usize)> = None;
        for (i, o) in pool.iter().enumerate() {
            let cover = AreaGuard::new(ctx.grid, &world, o.sensor, ctx.min_area_coverage);
            let choice = o
                .cells
                .iter()
                .take_while(|(reward, _)| *reward > o.stay)
                .find(|(_, c)| !taken.contains(c) && cover.keeps(ctx.grid, shape.centre_of(*c)));
            if let Some(&(reward, cell)) = choice {
                let gain = reward - o.stay;
                if best.is_none_or(|(g, ..)| gain > g) {
                    best = Some((gain, i, reward, cell));
                }
            }
        }
        let Some((_, i, reward, cell)) = best else {
            return Ok(moves);
        };
        // `remove`, not `swap_remove`: the pool stays in sensor order, so ties
        // go to the lower id.
        let o = pool.remove(i);
        // The same search again closes the same tree: the chosen cell's path.
        let (rewards, bound) = explore_bound(ctx, o.sensor, reach_of(idle, reach, o.sensor));
        let sensor = &ctx.world.sensors[o.sensor];
        search.explore(ctx.grid, sensor.kind, o.start, &rewards, |closed| {
            if closed.cost > bound {
                Explore::Stop
            } else {
                Explore::Continue
            }
        })?;
        let path = search
            .path_to_closed(ctx.grid, cell)
            .expect("the chosen cell was closed by this search");
        taken.push(cell);
        world.sensors[o.sensor].position = shape.centre_of(cell);
        moves.push(IdleMove {
            sensor: o.sensor,
            path,
            reward,
            stay: o.stay,
        });
    }
}

fn reach_of(idle: &[usize], reach: &[f32], sensor: usize) -> f32 {
    let i = idle
        .iter()
        .position(|&j| j == sensor)
        .expect("an idle sensor");
    reach[i]
}

/// Sensor j's reward field and the cost past which no path is within
/// `reach` metres: a path of cost c is at least c / max_cost_per_length
/// long (with a margin for f32 rounding).
fn explore_bound(ctx: &PlanContext<'_>, j: usize, reach: f32) -> (super::reward::RewardField, f32) {
    let rewards = ctx.reward_field(j, None, false);
    let bound = rewards.max_cost_per_length() * reach * 1.001;
    (rewards, bound)
}

/// Sensor j's cells within `reach` metres of cheapest path, by Σ R.
fn options(
    ctx: &PlanContext<'_>,
    search: &mut GridSearch,
    j: usize,
    reach: f32,
) -> Result<Option<Options>, PlanError> {
    let sensor = &ctx.world.sensors[j];
    let Some(start) = super::nearest_free_cell(ctx.grid, sensor.kind, sensor.position) else {
        return Ok(None);
    };
    let shape = ctx.grid.shape;
    let (rewards, bound) = explore_bound(ctx, j, reach);
    let mut path_reward = vec![0f32; shape.len()];
    let mut cells = Vec::new();
    search.explore(ctx.grid, sensor.kind, start, &rewards, |closed| {
        if closed.cost > bound {
            return Explore::Stop;
        }
        let cell = closed.cell;
        let reward = rewards.close(&shape, &closed, &mut path_reward);
        if cell != start && closed.length <= reach {
            cells.push((reward, cell));
        }
        Explore::Continue
    })?;
    cells.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    Ok(Some(Options {
        sensor: j,
        start,
        stay: rewards.step_reward(start, start, 0.0),
        cells,
    }))
}
