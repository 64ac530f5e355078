//! The game loop: its state, one step in SPEC §7's order (Figure 3), and
//! the run. Each part steps its own state and returns what happened —
//! targets (`targets.rs`), sensors (`team.rs`), deployments (`deploy.rs`),
//! captures (`capture.rs`) — and this loop applies it: task releases, and
//! the events every sink reads (`phases.rs`, one method per phase of a
//! step; the sinks in `events.rs`). Every field, route and deployment
//! decision is asked of the planner (`ask`).

mod control;
mod phases;

pub use control::{Interval, PlayError, Played};

use super::books::Books;
use super::deploy::Deployments;
use super::events::Event;
use super::sensor::SensorAutomaton;
use super::sinks::Sinks;
use super::state::{FinalState, SensorView, TargetView};
use super::summary::{SummaryBook, Totals};
use super::target::{TargetAutomaton, TargetMode};
use super::targets::{draw_targets, step_targets, TargetAgent};
use super::team::Team;
use super::trace::{Record, SensorInfo, Summary};
use super::trace_fields::Snapshot;
use crate::fields::ctarget::TrackCone;
use crate::fields::FieldBackend;
use crate::grid::CellGrid;
use crate::hybrid::Execution;
use crate::plan::{LocalPlanner, PlanError, Planner};
use crate::world::Scenario;
use glam::Vec2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::io::Write;

/// Why a game could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GameError {
    /// Planning failed (fields, routes and deployments all come from the
    /// planner).
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// Writing the trace failed.
    #[error("writing the trace: {0}")]
    Trace(#[from] std::io::Error),
}

/// One game run.
pub struct Game<'a> {
    scenario: &'a Scenario,
    grid: CellGrid,
    /// The run's one generator: targets, random walks, detection noise.
    rng: ChaCha8Rng,
    planner: Box<dyn Planner + 'a>,
    /// Simulated time, s.
    t: f64,
    steps: u64,
    targets: Vec<TargetAgent>,
    team: Team,
    deployments: Deployments,
    /// When the next map refresh and the next `state` record are due, s.
    next_refresh: f64,
    next_state: f64,
    /// Where every event goes: the summary, the books, the trace.
    sinks: Sinks<'a>,
    /// Whether map refreshes write `fields` records, and the fields last
    /// written (so unchanged fields are not written again).
    trace_fields: bool,
    last_fields: Option<Snapshot>,
    /// The scenario's name for the header, and whether the header is out.
    scenario_name: Option<String>,
    header_written: bool,
    /// Outside control (`control.rs`); `None` for the game `sim` runs.
    control: Option<control::Controlled>,
}

impl<'a> Game<'a> {
    /// Sets a game up that computes everything in this process with
    /// `backend`: see [`Game::with_planner`].
    pub fn new(
        scenario: &'a Scenario,
        backend: &'a mut dyn FieldBackend,
        seed: u64,
        trace: Option<&'a mut dyn Write>,
    ) -> Result<Game<'a>, GameError> {
        Game::with_planner(scenario, Box::new(LocalPlanner::new(backend)), seed, trace)
    }

    /// Sets a game up: targets drawn, sensors placed (optionally by
    /// placement); the header goes to `trace` before the first step (after
    /// [`Game::name_scenario`], if called). Every field, route and
    /// deployment comes from `planner`.
    pub fn with_planner(
        scenario: &'a Scenario,
        mut planner: Box<dyn Planner + 'a>,
        seed: u64,
        trace: Option<&'a mut dyn Write>,
    ) -> Result<Game<'a>, GameError> {
        let grid = CellGrid::new(scenario);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut positions: Vec<Vec2> = scenario.world.sensors.iter().map(|s| s.position).collect();
        if scenario.game.initial_placement {
            let report = crate::plan::placement::place(scenario, planner.as_mut(), 20)?;
            positions = report.positions;
        }
        let v_max_target = scenario.targets.speed[1];
        if scenario
            .world
            .sensors
            .iter()
            .any(|s| s.speed <= v_max_target)
        {
            tracing::warn!(
                "some sensors are not faster than the fastest target (SPEC §2 requires v_P > v_T)"
            );
        }
        let team = Team::new(scenario, &positions);
        let targets = draw_targets(scenario, &mut rng);
        let strategy = scenario.game.strategy_label();
        let summary = SummaryBook::new(seed, strategy, scenario.coverage.k);
        let game = Game {
            scenario,
            grid,
            rng,
            planner,
            t: 0.0,
            steps: 0,
            targets,
            team,
            deployments: Deployments::default(),
            next_refresh: 0.0,
            next_state: 0.0,
            sinks: Sinks::new(summary, Books::default(), trace),
            trace_fields: false,
            last_fields: None,
            scenario_name: None,
            header_written: false,
            control: None,
        };
        Ok(game)
    }

    /// Gives `event` to every sink.
    fn emit(&mut self, event: Event) -> Result<(), GameError> {
        Ok(self.sinks.take(&event)?)
    }

    /// Gives trace record `record` to every sink.
    fn record(&mut self, record: Record) -> Result<(), GameError> {
        self.emit(Event::Record(record))
    }

    fn header(&self) -> Record {
        let sensors = self.team.sensors().iter().enumerate();
        let sensors = sensors
            .map(|(id, s)| SensorInfo {
                id,
                kind: s.kind().name(),
                radius: s.radius(),
                speed: s.speed(),
                position: s.position().to_array(),
            })
            .collect();
        let summary = self.sinks.summary();
        let name = self.scenario_name.as_deref();
        Record::header(
            self.scenario,
            &self.grid,
            summary.seed(),
            (summary.strategy(), name),
            sensors,
        )
    }

    /// Writes the header, once, before the first record of the run.
    fn open_trace(&mut self) -> Result<(), GameError> {
        if !std::mem::replace(&mut self.header_written, true) {
            let header = self.header();
            self.record(header)?;
        }
        Ok(())
    }

    /// Names the scenario in the trace's header (the replay page shows it);
    /// it takes effect before the first step, and later calls change
    /// nothing.
    pub fn name_scenario(&mut self, name: &str) {
        if !self.header_written {
            self.scenario_name = Some(name.to_string());
        }
    }

    /// Also write, at each map refresh, the best gain and best P_R per cell
    /// as a `fields` record (see [`super::trace_fields`]); off by default,
    /// and without it the trace is what it always was.
    pub fn trace_fields(&mut self, on: bool) {
        self.trace_fields = on;
    }

    /// Current time.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The cell grid of the run.
    pub fn grid(&self) -> &CellGrid {
        &self.grid
    }

    /// Sensors now.
    pub fn sensors(&self) -> Vec<SensorView> {
        (self.team.sensors().iter())
            .map(|s| SensorView {
                kind: s.kind(),
                position: s.position(),
                radius: s.radius(),
                mode: s.mode(),
                task: s.task(),
            })
            .collect()
    }

    /// Targets now (every target drawn, entered or not).
    pub fn targets(&self) -> Vec<TargetView> {
        self.targets
            .iter()
            .map(|t| TargetView {
                id: t.id,
                mode: t.run.mode,
                state: t.run.state.clone(),
                trail: t.trail.clone(),
            })
            .collect()
    }

    /// The hybrid executions' time sets and transitions, for checking.
    pub fn executions(
        &self,
    ) -> (
        Vec<&Execution<SensorAutomaton>>,
        Vec<&Execution<TargetAutomaton>>,
    ) {
        (
            self.team.sensors().iter().map(|s| s.execution()).collect(),
            self.targets.iter().map(|t| &t.run).collect(),
        )
    }

    /// Runs to the scenario's duration and returns the summary.
    pub fn run(mut self) -> Result<(Summary, FinalState), GameError> {
        while self.t + 1e-9 < self.scenario.game.duration {
            self.step()?;
        }
        self.finish()
    }

    /// Ends the run: the summary record and the final state.
    pub fn finish(mut self) -> Result<(Summary, FinalState), GameError> {
        self.open_trace()?;
        let summary = self.summary();
        self.record(Record::Summary(summary.clone()))?;
        self.sinks.flush()?;
        let final_state = self.state();
        Ok((summary, final_state))
    }

    /// The state now, as pictures draw it (the final state once finished).
    pub fn state(&self) -> FinalState {
        let k = self.scenario.coverage.k;
        let cones = (self.team.tracks())
            .filter_map(|t| TrackCone::from_track(t, k))
            .filter(|c| c.partial)
            .collect();
        let detections = (self.team.tracks())
            .flat_map(|t| t.detections.iter().map(|d| d.position))
            .collect();
        FinalState {
            seed: self.sinks.summary().seed(),
            time: self.t,
            detections,
            sensors: self.sensors(),
            targets: self
                .targets()
                .into_iter()
                .filter(|t| t.mode != TargetMode::Entering)
                .collect(),
            cones,
            fields: self.planner.latest_fields().cloned(),
        }
    }

    /// The summary as it stands: the sinks' books and the run's totals.
    fn summary(&self) -> Summary {
        let sensing = self.team.sensing();
        let totals = Totals {
            sim_time: self.t,
            steps: self.steps,
            distance_per_sensor: self.team.odometers(),
            sensing: (!sensing.is_perfect()).then(|| self.sinks.books().stats(sensing.entries())),
        };
        self.sinks.summary().complete(totals)
    }

    /// One step of Figure 3 (SPEC §7): targets, then sensors (map refresh,
    /// task timeouts, motion with look-ahead, detection, communication,
    /// captures, deployments on delivered detections), then the clock.
    pub fn step(&mut self) -> Result<(), GameError> {
        self.open_trace()?;
        let dt = self.scenario.game.dt;
        let switches = step_targets(
            &mut self.targets,
            self.scenario,
            (self.t, self.steps, dt),
            &mut self.rng,
        );
        for s in switches {
            self.record_target_switch(s.id, s.from, s.to, s.position)?;
        }
        if self.t + 1e-9 >= self.next_refresh {
            self.next_refresh += self.scenario.game.map_refresh;
            self.refresh_map()?;
            self.climb()?;
        }
        self.deployments
            .expire(&mut self.team, &self.targets, self.t);
        self.move_sensors(dt)?;
        self.detect()?;
        let delivered = self.deliver()?;
        self.capture()?;
        if self.scenario.game.deploy {
            for target in delivered {
                self.deploy(target)?;
            }
        }
        self.t += dt;
        self.steps += 1;
        if self.t + 1e-9 >= self.next_state {
            self.next_state += self.scenario.game.state_interval;
            self.record_state()?;
        }
        Ok(())
    }
}
