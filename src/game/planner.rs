//! What the game asks of a planner, and the in-process answer.
//!
//! The game owns the bookkeeping (positions, tasks, timeouts, the shared
//! track database); a [`Planner`] owns every computation it needs: the
//! fields, A* routes and deployment decisions. [`LocalPlanner`] computes them
//! here with any [`FieldBackend`]; `service::RemoteBackend` asks a marcopolo
//! server, through `ComputeFields`, `PlanPath` and `Deploy`. Both run the same
//! planning code ([`shortest_route`], [`plan_task`]), so a game gives the same
//! run either way.
//!
//! This is not where decisions are made: that is [`crate::plan`].

use super::GameError;
use crate::fields::{FieldBackend, FieldProblem, FieldSet};
use crate::grid::CellGrid;
use crate::plan::deploy::PlanContext;
use crate::plan::task::{plan_task, Assignment};
use crate::plan::{shortest_route, GridSearch};
use crate::world::{Scenario, World};
use glam::Vec2;

/// The team's situation at one moment, as a planner sees it.
pub struct Situation<'s> {
    /// The scenario (grid, coverage and plan parameters).
    pub scenario: &'s Scenario,
    /// Its cell grid.
    pub grid: &'s CellGrid,
    /// The world as the team knows it: sensors where they are, the tracks.
    pub world: &'s World,
    /// Simulated time (s).
    pub time: f64,
    /// The game's field cache, for planners that evaluate fields here.
    pub fields: &'s mut FieldCache,
    /// Changes whenever `world` does (sensor positions and knowledge).
    pub stamp: &'s Stamp,
}

/// What fields were computed for: sensor position bits and knowledge version.
pub type Stamp = (Vec<[u32; 2]>, u64);

/// The latest fields and what they were computed for.
#[derive(Default)]
pub struct FieldCache {
    entry: Option<(Stamp, FieldProblem, FieldSet)>,
}

impl FieldCache {
    /// The fields of `world`, from the cache when `stamp` matches, otherwise
    /// computed by `backend`.
    pub fn get(
        &mut self,
        scenario: &Scenario,
        grid: &CellGrid,
        world: &World,
        stamp: &Stamp,
        backend: &mut dyn FieldBackend,
    ) -> Result<(&FieldProblem, &FieldSet), GameError> {
        if self.entry.as_ref().map(|e| &e.0) != Some(stamp) {
            let problem = FieldProblem::for_world(world, grid, &scenario.coverage);
            let fields = backend.compute_world(world, &problem)?;
            self.entry = Some((stamp.clone(), problem, fields));
        }
        let (_, problem, fields) = self.entry.as_ref().expect("just filled");
        Ok((problem, fields))
    }

    /// The latest fields, if any were computed.
    pub fn latest(&self) -> Option<&FieldSet> {
        self.entry.as_ref().map(|e| &e.2)
    }
}

/// Everything the game computes, behind one interface.
pub trait Planner {
    /// Short name for the summary line (`"cpu"`, `"gpu"`, `"remote"`).
    fn name(&self) -> &str;

    /// The backend that evaluates fields (map refreshes, initial placement).
    fn backend(&mut self) -> &mut dyn FieldBackend;

    /// The shortest route (cell centres) for `sensor` from the free cell
    /// nearest its position to the free cell nearest `goal`; `None` without one.
    fn route(
        &mut self,
        s: &mut Situation<'_>,
        sensor: usize,
        goal: Vec2,
    ) -> Result<Option<Vec<Vec2>>, GameError>;

    /// The task the track of `target` needs and the sensor chosen for it
    /// ([`plan_task`]); `None` when it needs none or no sensor has a path.
    fn deploy(
        &mut self,
        s: &mut Situation<'_>,
        target: u64,
        busy: &[bool],
    ) -> Result<Option<Assignment>, GameError>;
}

/// Plans in this process with a field backend, owned (`Box<dyn
/// FieldBackend>`) or borrowed (`&mut dyn FieldBackend`).
pub struct LocalPlanner<B> {
    backend: B,
    search: GridSearch,
}

impl<B: FieldBackend> LocalPlanner<B> {
    /// A planner over `backend`.
    pub fn new(backend: B) -> LocalPlanner<B> {
        LocalPlanner {
            backend,
            search: GridSearch::new(0),
        }
    }

    fn search_for(&mut self, grid: &CellGrid) -> &mut GridSearch {
        if self.search.cells() != grid.shape.len() {
            self.search = GridSearch::new(grid.shape.len());
        }
        &mut self.search
    }
}

impl<B: FieldBackend> Planner for LocalPlanner<B> {
    fn name(&self) -> &str {
        self.backend.name()
    }

    fn backend(&mut self) -> &mut dyn FieldBackend {
        &mut self.backend
    }

    fn route(
        &mut self,
        s: &mut Situation<'_>,
        sensor: usize,
        goal: Vec2,
    ) -> Result<Option<Vec<Vec2>>, GameError> {
        let me = &s.world.sensors[sensor];
        let (kind, from) = (me.kind, me.position);
        let path = shortest_route(s.grid, self.search_for(s.grid), kind, from, goal)?;
        Ok(path.map(|p| p.points))
    }

    fn deploy(
        &mut self,
        s: &mut Situation<'_>,
        target: u64,
        busy: &[bool],
    ) -> Result<Option<Assignment>, GameError> {
        let (problem, fields) =
            s.fields
                .get(s.scenario, s.grid, s.world, s.stamp, &mut self.backend)?;
        let ctx = PlanContext {
            world: s.world,
            grid: s.grid,
            problem,
            fields,
            params: &s.scenario.plan,
        };
        let plan = plan_task(&ctx, self.search_for(s.grid), target, busy, s.time)?;
        Ok(plan.and_then(|p| p.assignment()))
    }
}
