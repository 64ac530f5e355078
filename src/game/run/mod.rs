//! The game loop: its state, one step in SPEC §7's order (Figure 3), and
//! the run. Each part steps its own state and returns what happened —
//! targets (`targets.rs`), sensors (`team.rs`), deployments (`deploy.rs`),
//! captures (`capture.rs`) — and this loop applies it: trace records, the
//! summary, task releases (`phases.rs`, one method per phase of a step).
//! Every field, route and deployment decision is asked of the planner
//! (`ask`).

mod control;
mod phases;

pub use control::{Interval, PlayError, Played};

use super::deploy::Deployments;
use super::sensor::SensorAutomaton;
use super::state::{FinalState, SensorView, TargetView};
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
use crate::tracking::Observation;
use crate::world::{Scenario, SensorStrategy};
use glam::Vec2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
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
    /// (P_S^k, area coverage) at each map refresh.
    coverage_samples: Vec<(f64, f64)>,
    summary: Summary,
    trace: Option<&'a mut dyn Write>,
    /// Whether map refreshes write `fields` records, and the fields last
    /// written (so unchanged fields are not written again).
    trace_fields: bool,
    last_fields: Option<Snapshot>,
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
    /// placement), header written to `trace`. Every field, route and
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
        let summary = Summary {
            seed,
            strategy: format!("{:?}", scenario.game.strategy).to_lowercase(),
            ..Summary::default()
        };
        let mut game = Game {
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
            coverage_samples: Vec::new(),
            summary,
            trace,
            trace_fields: false,
            last_fields: None,
            control: None,
        };
        let header = game.header(seed);
        game.emit(&header)?;
        Ok(game)
    }

    fn emit(&mut self, record: &Record) -> Result<(), GameError> {
        // Test builds check that serde's `type` is the listed name (both are
        // derived, configured separately).
        #[cfg(test)]
        assert_eq!(
            serde_json::to_value(record).unwrap()["type"],
            <&str>::from(record)
        );
        if let Some(control) = &mut self.control {
            control.witness(record);
        }
        if let Some(out) = self.trace.as_deref_mut() {
            serde_json::to_writer(&mut *out, record).map_err(std::io::Error::from)?;
            out.write_all(b"\n")?;
        }
        Ok(())
    }

    fn header(&self, seed: u64) -> Record {
        let sensors = self.team.agents.iter().enumerate();
        let sensors = sensors
            .map(|(id, s)| SensorInfo {
                id,
                kind: s.automaton.kind.name(),
                radius: s.radius,
                speed: s.speed,
                position: s.run.state.position.to_array(),
            })
            .collect();
        Record::header(
            self.scenario,
            &self.grid,
            seed,
            &self.summary.strategy,
            sensors,
        )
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
        self.team
            .agents
            .iter()
            .map(|s| SensorView {
                kind: s.automaton.kind,
                position: s.run.state.position,
                radius: s.radius,
                mode: s.run.mode,
                task: s.task,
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
            self.team.agents.iter().map(|s| &s.run).collect(),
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
        self.complete_summary();
        let summary = self.summary.clone();
        self.emit(&Record::Summary(summary.clone()))?;
        if let Some(out) = self.trace.as_deref_mut() {
            out.flush()?;
        }
        let final_state = self.state();
        Ok((summary, final_state))
    }

    /// The state now, as pictures draw it (the final state once finished).
    pub fn state(&self) -> FinalState {
        let k = self.scenario.coverage.k;
        let cones = self
            .team
            .known
            .values()
            .filter_map(|t| TrackCone::from_track(t, k))
            .filter(|c| c.partial)
            .collect();
        let detections = self
            .team
            .known
            .values()
            .flat_map(|t| t.detections.iter().map(|d| d.position))
            .collect();
        FinalState {
            seed: self.summary.seed,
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

    /// The summary's totals, from the run's books.
    fn complete_summary(&mut self) {
        let summary = &mut self.summary;
        summary.sim_time = self.t;
        summary.steps = self.steps;
        summary.distance_per_sensor = self
            .team
            .agents
            .iter()
            .map(|s| s.run.state.distance)
            .collect();
        let times = &summary.capture_times;
        summary.mean_capture_time =
            (!times.is_empty()).then(|| times.iter().sum::<f64>() / times.len() as f64);
        let n = self.coverage_samples.len().max(1) as f64;
        // Folded from +0.0: `sum()` starts at −0.0, which a run without map
        // refreshes would report.
        let mean = |f: fn(&(f64, f64)) -> f64| {
            self.coverage_samples.iter().map(f).fold(0.0, |a, b| a + b) / n
        };
        summary.mean_p_track_k = mean(|c| c.0);
        summary.mean_area_coverage = mean(|c| c.1);
        let k = self.scenario.coverage.k;
        let mut per_target: BTreeMap<u64, usize> = BTreeMap::new();
        for &(_, target) in &self.team.detected {
            *per_target.entry(target).or_default() += 1;
        }
        // Counts only grow, so a target at or past Partial once was partial.
        let reached = |level: Observation| {
            per_target
                .values()
                .filter(|&&c| Observation::of(c, k) >= level)
                .count() as u32
        };
        summary.targets_detected = per_target.len() as u32;
        summary.targets_partially_observed = reached(Observation::Partial);
        summary.targets_fully_observed = reached(Observation::Full);
        if !self.team.sensing.is_perfect() {
            summary.sensing = Some(self.team.sensing.stats());
        }
    }

    /// One step of Figure 3 (SPEC §7): targets, then sensors (map refresh,
    /// task timeouts, motion with look-ahead, detection, communication,
    /// captures, deployments on delivered detections), then the clock.
    pub fn step(&mut self) -> Result<(), GameError> {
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
        }
        self.deployments
            .expire(&mut self.team, &self.targets, self.t);
        self.move_sensors(dt)?;
        self.detect()?;
        let delivered = self.deliver()?;
        self.capture()?;
        if self.scenario.game.strategy == SensorStrategy::Reward {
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
