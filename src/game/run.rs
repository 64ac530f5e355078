//! The game loop: its state, one step in SPEC §7's order (Figure 3), and
//! the run. Each part steps its own state and returns what happened —
//! targets (`targets.rs`), sensors (`team.rs`), deployments (`deploy.rs`),
//! captures (`capture.rs`) — and this loop applies it: trace records, the
//! summary, task releases. Every field, route and deployment decision is
//! asked of the planner (`ask`).

use super::capture::captures;
use super::deploy::Deployments;
use super::sensor::SensorAutomaton;
use super::state::{FinalState, SensorView, TargetView};
use super::target::{TargetAutomaton, TargetMode};
use super::targets::{draw_targets, step_targets, TargetAgent};
use super::team::Team;
use super::trace::{AgentState, Record, SensorInfo, Summary};
use super::trace_fields::Snapshot;
use crate::fields::ctarget::TrackCone;
use crate::fields::{FieldBackend, FieldSet};
use crate::grid::CellGrid;
use crate::hybrid::Execution;
use crate::plan::task::TaskKind;
use crate::plan::{LocalPlanner, PlanError, Planner, Situation};
use crate::world::{Association, Observation, Scenario, SensorStrategy};
use glam::Vec2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::{BTreeMap, BTreeSet};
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
        let final_state = FinalState {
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
        };
        Ok((summary, final_state))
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

    fn record_target_switch(
        &mut self,
        id: u64,
        from: TargetMode,
        to: TargetMode,
        position: Vec2,
    ) -> Result<(), GameError> {
        self.mode_record("target", id, from, to)?;
        match to {
            TargetMode::Active if from == TargetMode::Entering => {
                self.summary.targets_entered += 1;
                self.emit(&Record::Enter {
                    t: self.t,
                    target: id,
                    position: position.to_array(),
                })
            }
            TargetMode::Escaped => {
                self.summary.targets_escaped += 1;
                self.emit(&Record::Escape {
                    t: self.t,
                    target: id,
                })?;
                // Only a team that knows ids can tell its target left.
                if self.team.sensing.knows_ids() {
                    self.deployments.release(&mut self.team, id);
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }

    fn record_state(&mut self) -> Result<(), GameError> {
        let sensors = self
            .team
            .agents
            .iter()
            .enumerate()
            .map(|(id, s)| AgentState {
                id: id as u64,
                position: s.run.state.position.to_array(),
                mode: s.run.mode,
            })
            .collect();
        let targets = self
            .targets
            .iter()
            .filter(|t| t.is_moving())
            .map(|t| AgentState {
                id: t.id,
                position: t.run.state.position.to_array(),
                mode: t.run.mode,
            })
            .collect();
        self.emit(&Record::State {
            t: self.t,
            sensors,
            targets,
        })
    }

    fn mode_record(
        &mut self,
        agent: &'static str,
        id: u64,
        from: impl std::fmt::Debug,
        to: impl std::fmt::Debug,
    ) -> Result<(), GameError> {
        let name = |m: String| snake(&m);
        self.emit(&Record::Mode {
            t: self.t,
            agent,
            id,
            from: name(format!("{from:?}")),
            to: name(format!("{to:?}")),
        })
    }

    // ---- asking the planner --------------------------------------------------

    /// Puts `question` to the planner, about the situation now.
    fn ask<T>(
        &mut self,
        question: impl FnOnce(&mut dyn Planner, &Situation<'_>) -> Result<T, PlanError>,
    ) -> Result<T, GameError> {
        let (world, stamp) = (self.team.snapshot(self.scenario), self.team.stamp());
        let situation = Situation {
            scenario: self.scenario,
            grid: &self.grid,
            world: &world,
            time: self.t,
            stamp: Some(&stamp),
        };
        Ok(question(self.planner.as_mut(), &situation)?)
    }

    /// A map refresh: the fields for the current positions and knowledge
    /// (cached by the planner), sampled and recorded.
    fn refresh_map(&mut self) -> Result<(), GameError> {
        let (t, packed) = (self.t, self.trace_fields && self.trace.is_some());
        let (p, a, fields) = self.ask(|planner, s| {
            planner.fields(s).map(|f: &FieldSet| {
                (
                    f.p_track_k,
                    f.area_coverage,
                    packed.then(|| Snapshot::of(f)),
                )
            })
        })?;
        self.coverage_samples.push((p, a));
        self.emit(&Record::Coverage {
            t,
            p_track_k: p,
            area_coverage: a,
        })?;
        if let Some(snapshot) = fields {
            if self.last_fields.as_ref() != Some(&snapshot) {
                self.emit(&snapshot.record(t))?;
                self.last_fields = Some(snapshot);
            }
        }
        Ok(())
    }

    // ---- sensors ---------------------------------------------------------------

    /// Motion: every sensor's control, then the one-step look-ahead, then
    /// the move and its mode records.
    fn move_sensors(&mut self, dt: f64) -> Result<(), GameError> {
        let mut controls: Vec<Vec2> = Vec::with_capacity(self.team.agents.len());
        for j in 0..self.team.agents.len() {
            let u = self.control(j, dt)?;
            controls.push(u);
        }
        let conflict = self
            .team
            .conflicts(&controls, dt, self.scenario.game.min_separation);
        for (j, from, to) in self.team.advance(&controls, &conflict, dt) {
            self.mode_record("sensor", j as u64, from, to)?;
        }
        Ok(())
    }

    /// The control u of sensor j: a route to its next goal when it has
    /// none, terminal homing, then full speed along the route.
    fn control(&mut self, j: usize, dt: f64) -> Result<Vec2, GameError> {
        let strategy = self.scenario.game.strategy;
        if strategy == SensorStrategy::Static {
            return Ok(Vec2::ZERO);
        }
        if self.team.agents[j].route.is_empty() {
            let goal = self.team.next_goal(j, strategy, &self.grid, &mut self.rng);
            if let Some(goal) = goal {
                if let Some(route) = self.ask(|planner, s| planner.route(s, j, goal))? {
                    self.team.agents[j].route = route.into_iter().collect();
                }
            }
        }
        self.team.home_in(j, &self.targets);
        Ok(self.team.velocity(j, dt, &self.scenario.world))
    }

    /// Detections this step: outboxes, the summary and the records.
    fn detect(&mut self) -> Result<(), GameError> {
        let sightings = self
            .team
            .detect(self.scenario, &self.targets, self.t, &mut self.rng);
        let k = self.scenario.coverage.k;
        let knows_ids = self.team.sensing.knows_ids();
        for s in sightings {
            let Some(target) = s.target else {
                self.emit(&Record::FalseAlarm {
                    t: self.t,
                    sensor: s.sensor,
                    position: s.position.to_array(),
                })?;
                continue;
            };
            self.summary.detections += 1;
            // SPEC §6: an investigation succeeds when the investigating
            // sensor itself makes the k-th distinct detection in time (tasks
            // past their timeout were ended before this). Without ids, that
            // is known only on delivery (`deliver`).
            if knows_ids
                && self.deployments.investigator(target) == Some(s.sensor)
                && s.distinct == k as usize
            {
                self.summary.investigations_succeeded += 1;
            }
            self.emit(&Record::Detection {
                t: self.t,
                sensor: s.sensor,
                target,
                position: s.position.to_array(),
                distinct: s.distinct,
                observation: Observation::of(s.distinct, k),
            })?;
        }
        Ok(())
    }

    /// Captures this step: the target's books, the summary, the records,
    /// and the end of every task on it.
    fn capture(&mut self) -> Result<(), GameError> {
        let made = captures(self.scenario, &self.targets, &self.team, &self.deployments);
        for c in made {
            let target = &mut self.targets[c.index];
            target.captured_by = Some(c.sensor);
            let (id, time_to_capture) = (target.id, self.t - target.run.state.entry_time);
            self.summary.targets_captured += 1;
            if c.by_pursuer {
                self.summary.captures_by_pursuer += 1;
            }
            self.summary.capture_times.push(time_to_capture);
            self.emit(&Record::Capture {
                t: self.t,
                sensor: c.sensor,
                target: id,
                time_to_capture,
                by_pursuer: c.by_pursuer,
            })?;
            if let Some(track) = c.track {
                self.deployments.release(&mut self.team, track);
            }
        }
        Ok(())
    }

    /// Communication: detections delivered and filed into tracks, their
    /// records with imperfect sensors, and (without ids) investigations that
    /// succeed by a delivery. Returns the tracks that changed.
    fn deliver(&mut self) -> Result<BTreeSet<u64>, GameError> {
        let (changed, deliveries) = self.team.communicate(self.scenario);
        if self.team.sensing.is_perfect() {
            return Ok(changed);
        }
        let k = self.scenario.coverage.k as usize;
        for d in deliveries {
            let track = d.filed.track();
            if !self.team.sensing.knows_ids()
                && self.deployments.investigator(track) == Some(d.sensor)
                && self.team.known[&track].distinct_sensors() == k
            {
                self.summary.investigations_succeeded += 1;
            }
            self.emit(&Record::Associate {
                t: self.t,
                sensor: d.sensor,
                detected_at: d.detected_at,
                track,
                started: matches!(d.filed, Association::Started(_)),
                source: d.source,
            })?;
        }
        Ok(changed)
    }

    /// Deploys a sensor for `target` if its track now needs a task nobody
    /// holds: the planner chooses, the deployments book it.
    fn deploy(&mut self, target: u64) -> Result<(), GameError> {
        let k = self.scenario.coverage.k;
        let Some(busy) = self
            .deployments
            .request(&self.team, &self.targets, target, k)
        else {
            return Ok(());
        };
        let Some(a) = self.ask(|planner, s| planner.deploy(s, target, &busy))? else {
            return Ok(());
        };
        match a.kind {
            TaskKind::Pursue => self.summary.pursuits += 1,
            TaskKind::Investigate => self.summary.investigations += 1,
        }
        self.team
            .sensing
            .count_deployment(target, a.kind == TaskKind::Pursue);
        let record = self
            .deployments
            .book(&mut self.team, self.scenario, target, &a, self.t);
        self.emit(&record)
    }
}

/// `AvoidingObstacles` → `avoiding_obstacles`.
fn snake(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_uppercase() {
            if i > 0 {
                out.push('_');
            }
            out.extend(c.to_lowercase());
        } else {
            out.push(c);
        }
    }
    out
}
