//! Planning: the decision layer the game and the service call (SPEC §5–§6).
//!
//! - [`astar`]: grid A* over a sensor kind's connectivity graph;
//! - [`reward`]: the reward R and its non-negative A* edge costs;
//! - [`deploy`]: investigation deployment for partially-observed tracks and
//!   the sweep manoeuvre inside a C-target;
//! - [`pursuit`]: pursuit deployment for fully-observed tracks (UGVs only);
//! - [`task`]: which of the two a track needs, planned as one decision;
//! - [`placement`]: initial placement maximising P_S^k subject to A_min;
//! - [`planner`]: the [`Planner`] seam through which the game and placement
//!   get fields, routes and deployments, and [`LocalPlanner`], which answers
//!   in this process; `problem.rs` builds a world's
//!   [`FieldProblem`](crate::fields::FieldProblem).
//!
//! Decisions read fields (a [`FieldSet`](crate::fields::FieldSet)) and never
//! compute them; placement asks its planner for new fields after each move.

mod area;
pub mod astar;
pub mod climb;
pub mod deploy;
pub mod placement;
pub mod planner;
mod problem;
pub mod pursuit;
pub mod reward;
pub mod task;
mod undetected_problem;

use crate::world::SensorKind;
use glam::Vec2;

pub use astar::{Closed, Explore, Goal, GridSearch, Path, SearchOutcome};
pub use planner::{FieldCache, LocalPlanner, Planner, Situation, Stamp};

/// Why a plan could not be made. "No path" is not an error: see [`SearchOutcome`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The start cell is outside the grid or not free for the kind.
    #[error("start cell {cell} is not a free cell for a {kind}")]
    StartNotFree {
        /// Cell index.
        cell: usize,
        /// Sensor kind.
        kind: SensorKind,
    },
    /// The goal cell is outside the grid or not free for the kind.
    #[error("goal cell {cell} is not a free cell for a {kind}")]
    GoalNotFree {
        /// Cell index.
        cell: usize,
        /// Sensor kind.
        kind: SensorKind,
    },
    /// A point (a goal) off the grid or off the free cells of a kind. It
    /// says where the nearest free cell is, so a caller can move the point
    /// there (or ask for that: `nearest_free_goal`).
    #[error("{}", not_free(.what, *.x, *.y, *.kind, *.outside_grid, *.nearest))]
    NotFree {
        /// What the point is.
        what: &'static str,
        /// x, m.
        x: f32,
        /// y, m.
        y: f32,
        /// The kind it should be free for.
        kind: SensorKind,
        /// Whether it is off the grid altogether (else on a blocked cell).
        outside_grid: bool,
        /// Centre of the kind's free cell nearest to it, if the kind has any.
        nearest: Option<Vec2>,
    },
    /// A goal mask of the wrong length.
    #[error("goal mask has {got} cells, the grid {expected}")]
    GoalMaskSize {
        /// Grid cells.
        expected: usize,
        /// Mask length.
        got: usize,
    },
    /// An unknown sensor id.
    #[error("unknown sensor id {id} ({})", crate::world::valid_sensor_ids(*.count))]
    UnknownSensor {
        /// The id.
        id: usize,
        /// How many sensors there are.
        count: usize,
    },
    /// An unknown track.
    #[error("no track of target {0}")]
    UnknownTrack(u64),
    /// Field evaluation failed.
    #[error(transparent)]
    Fields(#[from] crate::fields::FieldError),
    /// A marcopolo server could not be reached, or refused or failed a call
    /// (a [`Planner`] that plans remotely, `sim --server`).
    #[error("server {server}: {code}: {message}")]
    Remote {
        /// The server's address.
        server: String,
        /// The gRPC status code's name (`Unavailable` when no connection
        /// was made, `InvalidArgument`, …).
        code: String,
        /// The server's message, or why the connection failed.
        message: String,
    },
    /// Nothing answered at the servers' addresses: no connection could be
    /// made to any of them (refused, unreachable, no such host, timed out).
    #[error(
        "no marcopolo server at {servers} ({reason}); start `marcopolo serve` there, \
         or leave out --server to compute in this process"
    )]
    NoServer {
        /// The addresses tried, comma-separated.
        servers: String,
        /// Why each connection failed.
        reason: String,
    },
}

/// [`PlanError::NotFree`]'s message.
fn not_free(
    what: &str,
    x: f32,
    y: f32,
    kind: SensorKind,
    outside_grid: bool,
    nearest: Option<Vec2>,
) -> String {
    let place = if outside_grid {
        "lies outside the grid".to_string()
    } else {
        format!("is not on a free cell for a {kind}")
    };
    let nearest = match nearest {
        Some(c) => format!(
            "the nearest free cell for a {kind} has centre ({}, {})",
            c.x, c.y
        ),
        None => format!("a {kind} has no free cell"),
    };
    format!("{what} ({x}, {y}) {place}; {nearest}")
}

/// The cell of `p`, required to be free for `kind`; else
/// [`PlanError::NotFree`] with the nearest free cell.
pub fn free_cell_at(
    grid: &crate::grid::CellGrid,
    kind: SensorKind,
    p: Vec2,
    what: &'static str,
) -> Result<usize, PlanError> {
    let cell = grid.shape.cell_at(p);
    match cell {
        Some(c) if grid.is_free(kind, c) => Ok(c),
        _ => Err(PlanError::NotFree {
            what,
            x: p.x,
            y: p.y,
            kind,
            outside_grid: cell.is_none(),
            nearest: nearest_free_cell(grid, kind, p).map(|c| grid.shape.centre_of(c)),
        }),
    }
}

/// The free cell of `kind` nearest to `p` (by centre distance), if any.
pub fn nearest_free_cell(grid: &crate::grid::CellGrid, kind: SensorKind, p: Vec2) -> Option<usize> {
    if let Some(c) = grid.shape.cell_at(p).filter(|&c| grid.is_free(kind, c)) {
        return Some(c);
    }
    (0..grid.shape.len())
        .filter(|&c| grid.is_free(kind, c))
        .min_by(|&a, &b| {
            let (da, db) = (
                grid.shape.centre_of(a).distance_squared(p),
                grid.shape.centre_of(b).distance_squared(p),
            );
            da.total_cmp(&db).then(a.cmp(&b))
        })
}

/// The shortest route by length for a sensor of `kind` from the free cell
/// nearest `from` to the free cell nearest `goal`: how sensors travel between
/// waypoints. `None` when the kind has no free cell or no path joins them.
pub fn shortest_route(
    grid: &crate::grid::CellGrid,
    search: &mut GridSearch,
    kind: SensorKind,
    from: Vec2,
    goal: Vec2,
) -> Result<Option<Path>, PlanError> {
    let (Some(start), Some(end)) = (
        nearest_free_cell(grid, kind, from),
        nearest_free_cell(grid, kind, goal),
    ) else {
        return Ok(None);
    };
    let costs = astar::DistanceCost { per_length: 1.0 };
    Ok(
        match search.search(grid, kind, start, &Goal::Cell(end), &costs)? {
            SearchOutcome::Found(path) => Some(path),
            SearchOutcome::NoPath { .. } => None,
        },
    )
}
