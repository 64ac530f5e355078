//! Initial placement: maximise P_S^k subject to area coverage ≥ A_min
//! (SPEC §6), by coordinate ascent on the gain fields.
//!
//! Each step moves one sensor to the free cell of its kind with the greatest
//! gain among those that keep the area-coverage constraint, recomputing the
//! fields after every move, until a full round moves nobody. A placement that
//! starts below A_min is first repaired: moves that raise area coverage are
//! accepted, best gain first, until the constraint holds. Every accepted move
//! in the feasible phase has positive gain, so P_S^k never decreases there.
//! Two sensors never share a cell: robots have bodies, and without this rule
//! the optimum of P_S^k for k ≥ 2 stacks k sensors on one spot.

use super::area::CoverCounter;
use super::{PlanError, Planner, Situation};
use crate::fields::FieldSet;
use crate::grid::CellGrid;
use crate::world::{Scenario, World};
use glam::Vec2;

/// Gains at or below this are treated as no improvement.
const MIN_GAIN: f32 = 1e-7;

/// P_S^k and area coverage of a placement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacementScore {
    /// Track coverage P_S^k: the share of lines k sensors see.
    pub p_track_k: f64,
    /// Area coverage.
    pub area_coverage: f64,
}

/// One accepted move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Move {
    /// Sensor id.
    pub sensor: usize,
    /// Old position.
    pub from: Vec2,
    /// New position (a cell centre).
    pub to: Vec2,
    /// Its gain.
    pub gain: f32,
}

/// What placement did.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacementReport {
    /// Before any move.
    pub before: PlacementScore,
    /// After the last move.
    pub after: PlacementScore,
    /// The final sensor positions.
    pub positions: Vec<Vec2>,
    /// Accepted moves in order.
    pub moves: Vec<Move>,
    /// Rounds run.
    pub rounds: usize,
    /// Whether the final placement satisfies area coverage ≥ A_min.
    pub feasible: bool,
}

/// Coordinate ascent from the scenario's positions, at most `max_rounds`
/// rounds over all sensors.
pub fn place(
    scenario: &Scenario,
    planner: &mut dyn Planner,
    max_rounds: usize,
) -> Result<PlacementReport, PlanError> {
    let grid = CellGrid::new(scenario);
    let mut world = scenario.world.clone();
    let a_min = scenario.coverage.min_area_coverage as f64;
    let evaluate = |world: &World, planner: &mut dyn Planner| {
        let trial = Situation {
            scenario,
            grid: &grid,
            world,
            time: 0.0,
            stamp: None,
        };
        planner.fields(&trial).map(|_| ())
    };
    // The planner keeps the fields of the last trial world; reading them
    // there copies nothing (a field set is sensors × cells floats).
    fn current(planner: &dyn Planner) -> &FieldSet {
        (planner.latest_fields()).expect("a planner keeps the fields its last call returned")
    }
    evaluate(&world, planner)?;
    let before = PlacementScore::of(current(planner));
    let mut moves = Vec::new();
    let mut rounds = 0;
    while rounds < max_rounds {
        rounds += 1;
        let mut moved = false;
        for j in 0..world.sensors.len() {
            let Some(cell) = best_cell(&grid, &world, j, current(planner), a_min) else {
                continue;
            };
            let to = grid.shape.centre_of(cell);
            let from = world.sensors[j].position;
            if to == from {
                continue;
            }
            moves.push(Move {
                sensor: j,
                from,
                to,
                gain: current(planner).gain_of(j)[cell],
            });
            world.sensors[j].position = to;
            evaluate(&world, planner)?;
            moved = true;
        }
        if !moved {
            break;
        }
    }
    let after = PlacementScore::of(current(planner));
    Ok(PlacementReport {
        before,
        after,
        positions: world.sensors.iter().map(|s| s.position).collect(),
        moves,
        rounds,
        feasible: after.area_coverage >= a_min,
    })
}

impl PlacementScore {
    fn of(fields: &FieldSet) -> PlacementScore {
        PlacementScore {
            p_track_k: fields.p_track_k,
            area_coverage: fields.area_coverage,
        }
    }
}

/// Where sensor j should go under the fields `current`: the free cell not
/// taken by another sensor with the greatest gain (ties to the lower cell)
/// that raises area coverage while below `a_min`, or that gains and keeps
/// coverage ≥ `a_min` otherwise. `None` if no cell qualifies.
fn best_cell(
    grid: &CellGrid,
    world: &World,
    j: usize,
    current: &FieldSet,
    a_min: f64,
) -> Option<usize> {
    let cover = CoverCounter::new(grid, world, j);
    let repairing = current.area_coverage < a_min;
    let gain = current.gain_of(j);
    let mut order: Vec<usize> = (0..gain.len()).filter(|&c| !gain[c].is_nan()).collect();
    order.sort_by(|&a, &b| gain[b].total_cmp(&gain[a]).then(a.cmp(&b)));
    let radius = world.sensors[j].radius;
    let taken: Vec<usize> = world
        .sensors
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != j)
        .filter_map(|(_, s)| grid.shape.cell_at(s.position))
        .collect();
    order.into_iter().filter(|c| !taken.contains(c)).find(|&c| {
        let coverage = cover.coverage_with(grid, grid.shape.centre_of(c), radius);
        if repairing {
            coverage > current.area_coverage + 1e-12
        } else {
            gain[c] > MIN_GAIN && coverage >= a_min
        }
    })
}
