//! Investigation deployment for partially-observed tracks, and the sweep
//! manoeuvre inside a C-target (SPEC §5–§6).
//!
//! Every eligible sensor (free, and not one that already detected the
//! target) bids with its best *feasible* observation cell of the track: P_R
//! above ε and reachable before the target gets there, judged from the path
//! length, the sensor's speed and the target's estimated speed along its
//! line; the best is the one whose cheapest reward-cost path has the greatest
//! Σ R. The candidate with the greatest bid is deployed (lowest id on ties)
//! among those that keep the area coverage at A_min, where any does.

use super::area::AreaGuard;
use super::astar::{Explore, Goal, GridSearch, Path, SearchOutcome};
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
    /// A_min: a deployment keeps the team's area coverage at least this
    /// where another candidate can.
    pub min_area_coverage: f32,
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

    /// Picks the greatest reward (lowest id on ties) among the bids that
    /// keep the team's area coverage at A_min (SPEC §6); only when none
    /// does, the greatest of all.
    pub(super) fn decide(ctx: &PlanContext<'_>, target: u64, bids: Vec<Bid>) -> Deployment {
        let best = |keeping: bool| {
            let mut chosen: Option<(usize, f32)> = None;
            for (j, bid) in bids.iter().enumerate() {
                if let Bid::Path { reward, path } = bid {
                    let better = chosen.is_none_or(|(_, best)| *reward > best);
                    if better && (!keeping || ctx.keeps_area_coverage(j, path)) {
                        chosen = Some((j, *reward));
                    }
                }
            }
            chosen.map(|c| c.0)
        };
        Deployment {
            target,
            chosen: best(true).or_else(|| best(false)),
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
            min_area_coverage: scenario.coverage.min_area_coverage,
        }
    }
}

impl PlanContext<'_> {
    /// Whether sensor j at the end of `path` leaves the team's area
    /// coverage at A_min or above (or, below it already, no lower).
    pub fn keeps_area_coverage(&self, j: usize, path: &Path) -> bool {
        path.points.last().is_none_or(|&goal| {
            AreaGuard::new(self.grid, self.world, j, self.min_area_coverage).keeps(self.grid, goal)
        })
    }

    /// Index of the cone of target `target` in the problem's tracks.
    pub fn cone_index(&self, target: u64) -> Result<usize, PlanError> {
        self.problem
            .tracks
            .iter()
            .position(|c| c.target == target)
            .ok_or(PlanError::UnknownTrack(target))
    }

    /// The world's track of `target`.
    pub fn track(&self, target: u64) -> Result<&'_ crate::tracking::Track, PlanError> {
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
///
/// Each eligible sensor bids with its *best* feasible observation cell
/// (SPEC §6): among the cells with P_R > ε that its cheapest reward-cost path
/// reaches before the target (path length / speed below the target's
/// estimated time to that cell's ordinate), the one whose path has the
/// greatest Σ R, the goal cell's own R included; a sensor standing on such a
/// cell may bid staying, worth the R of its cell. One single-source search
/// per sensor gives the cheapest path to every cell, and Σ R is accumulated
/// along that tree as cells close, so no cell needs a search of its own.
/// Sensors bid in parallel, each with its own search state; the result does
/// not depend on the thread count.
pub fn investigate(
    ctx: &PlanContext<'_>,
    target: u64,
    busy: &[bool],
    now: f64,
) -> Result<Deployment, PlanError> {
    use rayon::prelude::*;
    let t = ctx.cone_index(target)?;
    let detectors = ctx.detectors(target);
    let cells = ctx.grid.shape.len();
    let bids = (0..ctx.world.sensors.len())
        .into_par_iter()
        .map_init(
            || GridSearch::new(cells),
            |search, j| {
                if detectors.contains(&j) {
                    return Ok(Bid::Ineligible("already detected this target"));
                }
                if busy.get(j).copied().unwrap_or(false) {
                    return Ok(Bid::Ineligible("busy investigating or pursuing"));
                }
                investigation_bid(ctx, search, t, j, now)
            },
        )
        .collect::<Result<Vec<Bid>, PlanError>>()?;
    Ok(Deployment::decide(ctx, target, bids))
}

/// Sensor `j`'s bid for cone `t`: its best feasible observation cell and
/// the cheapest path there (see [`investigate`]).
fn investigation_bid(
    ctx: &PlanContext<'_>,
    search: &mut GridSearch,
    t: usize,
    j: usize,
    now: f64,
) -> Result<Bid, PlanError> {
    let sensor = &ctx.world.sensors[j];
    let Some(start) = super::nearest_free_cell(ctx.grid, sensor.kind, sensor.position) else {
        return Ok(Bid::NoFeasibleGoal);
    };
    let cone = ctx.problem.tracks[t];
    let p_r = ctx.fields.p_r_of(t, j);
    let epsilon = ctx.problem.epsilon;
    let shape = ctx.grid.shape;
    // How long the target takes to reach each observation cell (None for
    // the others): the latest of these bounds how far the search must go.
    let deadline = |cell: usize| -> Option<f32> {
        let v = p_r[cell];
        (!v.is_nan() && v > epsilon && ctx.grid.is_free(sensor.kind, cell))
            .then(|| target_time_to(&cone, shape.centre_of(cell), now))
    };
    let cells = ctx.grid.shape.len();
    let latest = (0..cells)
        .filter_map(deadline)
        .fold(f32::NEG_INFINITY, f32::max);
    if latest <= 0.0 {
        return Ok(Bid::NoFeasibleGoal);
    }
    let rewards = ctx.reward_field(j, Some(t), false);
    // A path of cost c is at least c / max_cost_per_length long, so past this
    // cost no cell is reached in time (with a margin for f32 rounding).
    let cost_bound = rewards.max_cost_per_length() * sensor.speed * latest * 1.001;
    let mut path_reward = vec![0f32; cells];
    let mut best: Option<(f32, usize)> = None;
    search.explore(ctx.grid, sensor.kind, start, &rewards, |closed| {
        if closed.cost > cost_bound {
            return Explore::Stop;
        }
        let cell = closed.cell;
        let reward = rewards.close(&shape, &closed, &mut path_reward);
        let in_time = deadline(cell).is_some_and(|due| closed.length / sensor.speed < due);
        if in_time {
            let bid = if cell == start {
                rewards.step_reward(start, start, 0.0)
            } else {
                reward
            };
            if best.is_none_or(|(b, _)| bid > b) {
                best = Some((bid, cell));
            }
        }
        Explore::Continue
    })?;
    let Some((reward, goal)) = best else {
        return Ok(Bid::NoFeasibleGoal);
    };
    let path = search
        .path_to_closed(ctx.grid, goal)
        .expect("the best goal was closed by this search");
    Ok(Bid::Path { path, reward })
}

/// The sweep inside a C-target (SPEC §6): legs orthogonal to the bisector,
/// from `from_y` forwards, `spacing`·r apart along the bisector, each leg
/// running across the cone so that the disc reaches both edges (its centre
/// stops one radius short of each edge), alternating direction. Where the
/// cone is narrower than the disc (half-width a + y·tan β ≤ r) one point on
/// the bisector covers the whole width, so the sweep there is one pass along
/// the bisector. Each leg is clipped to the cells a sensor of `kind` may
/// occupy (its first and last free point along the leg); a leg with no free
/// point is dropped. Legs are added while the path, from the first leg on,
/// stays within `budget` metres (at least one leg, at most
/// [`MAX_SWEEP_LEGS`]).
pub fn sweep_waypoints(
    grid: &CellGrid,
    kind: SensorKind,
    cone: &TrackCone,
    shape: &ConeShape,
    from_y: f32,
    spacing: f32,
    budget: f32,
) -> Vec<Vec2> {
    let step = (spacing * shape.radius).max(grid.shape.cell);
    let tan = shape.half_angle.tan();
    let sweep = SweepFrame {
        grid,
        kind,
        cone,
        x_axis: cone.x_axis(),
        grid_diagonal: grid.shape.cell
            * ((grid.shape.nx.pow(2) + grid.shape.ny.pow(2)) as f32).sqrt(),
    };
    let mut out: Vec<Vec2> = Vec::new();
    let mut travelled = 0.0f32;
    let mut rightwards = true;
    for i in 0..MAX_SWEEP_LEGS {
        let y = from_y.max(0.0) + i as f32 * step;
        let reach = shape.half_width + y * tan - shape.radius;
        let leg = sweep.leg(y, reach, rightwards);
        if leg.is_empty() {
            continue;
        }
        let length = path_length(out.last().copied(), &leg);
        if !out.is_empty() && travelled + length > budget {
            break;
        }
        travelled += length;
        out.extend(leg);
        if reach > 0.0 {
            rightwards = !rightwards;
        }
    }
    out
}

/// A cone's frame (x across, y along the bisector from the origin) on the
/// grid of one sensor kind: where a sweep's legs lie and which points of them
/// a sensor may occupy.
struct SweepFrame<'a> {
    grid: &'a CellGrid,
    kind: SensorKind,
    cone: &'a TrackCone,
    /// The unit vector across the cone.
    x_axis: Vec2,
    /// Length of the grid's diagonal, m: no leg reaches further.
    grid_diagonal: f32,
}

impl SweepFrame<'_> {
    /// The world point at (x, y) in the cone's frame.
    fn at(&self, x: f32, y: f32) -> Vec2 {
        self.cone.origin + self.x_axis * x + self.cone.axis * y
    }

    /// Whether `p` is on a cell free for the sensor kind.
    fn free(&self, p: Vec2) -> bool {
        let grid = self.grid;
        grid.shape
            .cell_at(p)
            .is_some_and(|c| grid.is_free(self.kind, c))
    }

    /// The leg at distance `y` along the bisector, its centre reaching
    /// `reach` either side of it (≤ 0: the one point on the bisector), run
    /// rightwards or back: its first and last free points, or none.
    fn leg(&self, y: f32, reach: f32, rightwards: bool) -> Vec<Vec2> {
        if reach <= 0.0 {
            return Some(self.at(0.0, y))
                .filter(|p| self.free(*p))
                .into_iter()
                .collect();
        }
        // A cone wider than the grid (β near 90°) is cut to the grid's
        // diagonal; then sample at half a cell: the first and last free
        // samples.
        let reach = reach.min(self.grid_diagonal);
        let (x0, x1) = if rightwards {
            (-reach, reach)
        } else {
            (reach, -reach)
        };
        let cell = self.grid.shape.cell;
        let samples = ((2.0 * reach) / (0.5 * cell)).ceil().max(1.0) as usize;
        let points = (0..=samples).map(|s| self.at(x0 + (x1 - x0) * s as f32 / samples as f32, y));
        let mut inside = points.filter(|p| self.free(*p));
        match inside.next() {
            Some(first) => {
                let last = inside.next_back().unwrap_or(first);
                if first == last {
                    vec![first]
                } else {
                    vec![first, last]
                }
            }
            None => Vec::new(),
        }
    }
}

/// Length of the path through `leg`'s points, from `from` if given.
fn path_length(from: Option<Vec2>, leg: &[Vec2]) -> f32 {
    let mut length = 0.0;
    let mut from = from;
    for p in leg {
        if let Some(f) = from {
            length += f.distance(*p);
        }
        from = Some(*p);
    }
    length
}

/// The most legs a sweep plans (a sweep ends at its timeout anyway).
pub const MAX_SWEEP_LEGS: usize = 64;
