//! The one seam between the game and every computation it needs: a
//! [`Planner`] evaluates fields, finds routes and decides deployments.
//!
//! [`LocalPlanner`] does it in this process with any
//! [`FieldBackend`]; the service's
//! `RemotePlanner` asks a marcopolo server (`ComputeFields`, `PlanPath`,
//! `Deploy`). Both run the same planning code ([`shortest_route`],
//! [`plan_task`]) on the same fields, so a game gives the same run either way.
//!
//! This is not where the game keeps its books (tasks, timeouts, the track
//! database: [`crate::game`]), nor where decisions are made
//! ([`deploy`](super::deploy), [`task`](super::task)): a planner only routes
//! questions to them.

use super::climb::{climb, IdleMove};
use super::deploy::PlanContext;
use super::task::{plan_task, Assignment};
use super::{shortest_route, GridSearch, PlanError};
use crate::fields::{FieldBackend, FieldProblem, FieldSet};
use crate::grid::CellGrid;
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
    /// Simulated time, s.
    pub time: f64,
    /// What `world` is, for the field cache: two situations with equal stamps
    /// have equal fields. `None` never matches (placement's trial worlds).
    pub stamp: Option<&'s Stamp>,
}

/// What fields were computed for: the bits of every sensor position and a
/// version of the team's knowledge, bumped whenever the tracks change.
pub type Stamp = (Vec<[u32; 2]>, u64);

/// The latest fields and what they were computed for.
#[derive(Default)]
pub struct FieldCache {
    entry: Option<(Option<Stamp>, FieldProblem, FieldSet)>,
}

impl FieldCache {
    /// The fields of `s.world`, from the cache when the stamps match,
    /// otherwise from `compute` on the world's problem.
    pub fn get(
        &mut self,
        s: &Situation<'_>,
        compute: impl FnOnce(&FieldProblem) -> Result<FieldSet, PlanError>,
    ) -> Result<(&FieldProblem, &FieldSet), PlanError> {
        let cached = self.entry.as_ref().and_then(|e| e.0.as_ref());
        if s.stamp.is_none() || cached != s.stamp {
            let problem = FieldProblem::for_world(s.world, s.grid, &s.scenario.coverage);
            let fields = compute(&problem)?;
            self.entry = Some((s.stamp.cloned(), problem, fields));
        }
        let (_, problem, fields) = self.entry.as_ref().expect("just filled");
        Ok((problem, fields))
    }

    /// The latest fields, if any were computed.
    pub fn latest(&self) -> Option<&FieldSet> {
        self.entry.as_ref().map(|e| &e.2)
    }

    /// The problem the latest fields were computed for.
    pub fn latest_problem(&self) -> Option<&FieldProblem> {
        self.entry.as_ref().map(|e| &e.1)
    }
}

impl<'a> PlanContext<'a> {
    /// The context of a planner's situation, on fields computed for it.
    pub fn for_situation(
        s: &Situation<'a>,
        problem: &'a FieldProblem,
        fields: &'a FieldSet,
    ) -> PlanContext<'a> {
        PlanContext {
            world: s.world,
            grid: s.grid,
            problem,
            fields,
            params: &s.scenario.plan,
            min_area_coverage: s.scenario.coverage.min_area_coverage,
        }
    }
}

/// Everything the game and placement compute, behind one interface.
pub trait Planner {
    /// Short name for the summary line (`"cpu"`, `"gpu"`, `"remote"`).
    fn name(&self) -> &str;

    /// Every field of the world in `s` (map refreshes, placement).
    fn fields(&mut self, s: &Situation<'_>) -> Result<&FieldSet, PlanError>;

    /// The fields of the last [`fields`](Planner::fields) or
    /// [`deploy`](Planner::deploy) call, if any.
    fn latest_fields(&self) -> Option<&FieldSet>;

    /// The problem of [`latest_fields`](Planner::latest_fields): which
    /// tracks its P_R planes are of, and whether each is partial.
    fn latest_problem(&self) -> Option<&FieldProblem>;

    /// The idle sensors' moves of the paper's mobile sensing ([`climb`]):
    /// `idle[i]` may go `reach[i]` metres. Built on [`fields`](Planner::fields)
    /// ([`climb_on_fields`]), so every planner that gives the same fields
    /// gives the same moves.
    fn idle_moves(
        &mut self,
        s: &Situation<'_>,
        idle: &[usize],
        reach: &[f32],
    ) -> Result<Vec<IdleMove>, PlanError> {
        climb_on_fields(self, s, idle, reach)
    }

    /// The shortest route (cell centres) for `sensor` from the free cell
    /// nearest its position to the free cell nearest `goal`; `None` without one.
    fn route(
        &mut self,
        s: &Situation<'_>,
        sensor: usize,
        goal: Vec2,
    ) -> Result<Option<Vec<Vec2>>, PlanError>;

    /// The task the track of `target` needs and the sensor chosen for it
    /// ([`plan_task`]); `None` when it needs none or no sensor has a path.
    /// `busy[j]` marks sensor j as no candidate.
    fn deploy(
        &mut self,
        s: &Situation<'_>,
        target: u64,
        busy: &[bool],
    ) -> Result<Option<Assignment>, PlanError>;
}

/// [`Planner::idle_moves`] on the planner's own fields of `s` (P_R
/// included: a planner that leaves it out must ask for it first).
pub fn climb_on_fields<P: Planner + ?Sized>(
    planner: &mut P,
    s: &Situation<'_>,
    idle: &[usize],
    reach: &[f32],
) -> Result<Vec<IdleMove>, PlanError> {
    planner.fields(s)?;
    let (Some(problem), Some(fields)) = (planner.latest_problem(), planner.latest_fields()) else {
        return Ok(Vec::new());
    };
    let ctx = PlanContext::for_situation(s, problem, fields);
    let mut search = GridSearch::new(s.grid.shape.len());
    climb(&ctx, &mut search, idle, reach)
}

/// Plans in this process with a field backend, owned (`Box<dyn
/// FieldBackend>`) or borrowed (`&mut dyn FieldBackend`).
pub struct LocalPlanner<B> {
    backend: B,
    search: GridSearch,
    cache: FieldCache,
}

impl<B: FieldBackend> LocalPlanner<B> {
    /// A planner over `backend`.
    pub fn new(backend: B) -> LocalPlanner<B> {
        LocalPlanner {
            backend,
            search: GridSearch::new(0),
            cache: FieldCache::default(),
        }
    }
}

/// The search state, resized when the grid changes.
fn search_for<'g>(search: &'g mut GridSearch, grid: &CellGrid) -> &'g mut GridSearch {
    if search.cells() != grid.shape.len() {
        *search = GridSearch::new(grid.shape.len());
    }
    search
}

impl<B: FieldBackend> Planner for LocalPlanner<B> {
    fn name(&self) -> &str {
        self.backend.name()
    }

    fn fields(&mut self, s: &Situation<'_>) -> Result<&FieldSet, PlanError> {
        let backend = &mut self.backend;
        let (_, fields) = self.cache.get(s, |p| Ok(backend.compute(p)?))?;
        Ok(fields)
    }

    fn latest_fields(&self) -> Option<&FieldSet> {
        self.cache.latest()
    }

    fn latest_problem(&self) -> Option<&FieldProblem> {
        self.cache.latest_problem()
    }

    fn route(
        &mut self,
        s: &Situation<'_>,
        sensor: usize,
        goal: Vec2,
    ) -> Result<Option<Vec<Vec2>>, PlanError> {
        let me = &s.world.sensors[sensor];
        let search = search_for(&mut self.search, s.grid);
        let path = shortest_route(s.grid, search, me.kind, me.position, goal)?;
        Ok(path.map(|p| p.points))
    }

    fn deploy(
        &mut self,
        s: &Situation<'_>,
        target: u64,
        busy: &[bool],
    ) -> Result<Option<Assignment>, PlanError> {
        let backend = &mut self.backend;
        let (problem, fields) = self.cache.get(s, |p| Ok(backend.compute(p)?))?;
        let ctx = PlanContext::for_situation(s, problem, fields);
        let search = search_for(&mut self.search, s.grid);
        let plan = plan_task(&ctx, search, target, busy, s.time)?;
        Ok(plan.and_then(|p| p.assignment()))
    }
}
