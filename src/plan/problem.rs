//! The bridge from the world to the fields: the plain-data [`FieldProblem`]
//! of a world on its grid.
//!
//! It lives here, above both, so that `fields` knows nothing of [`World`]:
//! backends see discs, masks and cones, never sensors or tracks. The methods
//! are `FieldProblem`'s own (an inherent impl may sit anywhere in the crate),
//! so callers write `FieldProblem::new(&scenario, &grid)`.

use crate::fields::ctarget::TrackCone;
use crate::fields::linespace::LineSpace;
use crate::fields::{FieldProblem, SensorDisc};
use crate::grid::CellGrid;
use crate::world::{CoverageParams, Scenario, World};

impl FieldProblem {
    /// The problem for a scenario's world on its grid.
    pub fn new(scenario: &Scenario, grid: &CellGrid) -> FieldProblem {
        Self::for_world(&scenario.world, grid, &scenario.coverage)
    }

    /// The problem for `world` on `grid` with the given coverage parameters.
    pub fn for_world(world: &World, grid: &CellGrid, coverage: &CoverageParams) -> FieldProblem {
        let hull = world.area.convex_hull();
        let lines = LineSpace::new(
            &hull,
            coverage.n_theta,
            coverage.n_rho,
            coverage.heading_prior,
        );
        FieldProblem {
            shape: grid.shape,
            lines,
            k: coverage.k,
            epsilon: coverage.epsilon,
            sensors: world
                .sensors
                .iter()
                .map(|s| SensorDisc {
                    position: s.position,
                    radius: s.radius,
                    kind: s.kind,
                })
                .collect(),
            free: grid.free.clone(),
            inside: grid.inside.clone(),
            target_free: grid.target_free.clone(),
            tracks: world
                .tracks
                .iter()
                .filter_map(|t| TrackCone::from_track(t, coverage.k))
                .collect(),
            cone: coverage.cone,
        }
    }
}
