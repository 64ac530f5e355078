//! The game loop itself: state, one step in Figure 3's order, and the run.
//! Planning glue (routes, deployments, maps) is in `deploy.rs`, target drawing
//! and motion in `targets.rs`.

use super::sensor::{SensorAutomaton, SensorInput, SensorMode, SensorState, Task};
use super::target::{TargetAutomaton, TargetMode, TargetState};
use super::targets::{draw_targets, TargetAgent};
use super::trace::{AgentState, GridInfo, Record, SensorInfo, Summary, TRACE_VERSION};
use crate::fields::ctarget::TrackCone;
use crate::fields::{FieldBackend, FieldSet};
use crate::grid::CellGrid;
use crate::hybrid::network::Network;
use crate::hybrid::{Execution, HybridAutomaton};
use crate::plan::{LocalPlanner, PlanError, Planner};
use crate::world::{
    CaptureRule, Detection, Observation, Scenario, SensorKind, SensorStrategy, Track,
};
use glam::Vec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::collections::{BTreeMap, BTreeSet, VecDeque};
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

pub(super) struct SensorAgent {
    pub(super) automaton: SensorAutomaton,
    pub(super) run: Execution<SensorAutomaton>,
    pub(super) radius: f32,
    pub(super) speed: f32,
    /// Cell centres still to visit on the current A* route.
    pub(super) route: VecDeque<Vec2>,
    /// Waypoints after the route (sweep legs, pursuit waypoints).
    pub(super) goals: VecDeque<Vec2>,
    pub(super) task: Task,
    pub(super) task_until: f64,
    /// Detections not yet delivered over G_c.
    pub(super) outbox: Vec<(u64, Detection)>,
}

/// What a sensor looks like from outside.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorView {
    /// Kind.
    pub kind: SensorKind,
    /// Position.
    pub position: Vec2,
    /// Radius.
    pub radius: f32,
    /// Mode.
    pub mode: SensorMode,
    /// Task.
    pub task: Task,
}

/// What a target looks like from outside.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetView {
    /// Id.
    pub id: u64,
    /// Mode.
    pub mode: TargetMode,
    /// State (position, velocity, entry heading).
    pub state: TargetState,
    /// Positions sampled along the way.
    pub trail: Vec<Vec2>,
}

/// The state at the end of a run, for rendering.
#[derive(Debug, Clone)]
pub struct FinalState {
    /// Sensors.
    pub sensors: Vec<SensorView>,
    /// Targets that entered.
    pub targets: Vec<TargetView>,
    /// Cones of the known partially-observed tracks.
    pub cones: Vec<TrackCone>,
    /// The latest fields, if any were computed.
    pub fields: Option<FieldSet>,
}

/// One game run.
pub struct Game<'a> {
    pub(super) scenario: &'a Scenario,
    pub(super) grid: CellGrid,
    pub(super) rng: ChaCha8Rng,
    pub(super) planner: Box<dyn Planner + 'a>,
    pub(super) t: f64,
    pub(super) steps: u64,
    pub(super) targets: Vec<TargetAgent>,
    pub(super) sensors: Vec<SensorAgent>,
    /// The team's shared track database, by target id.
    pub(super) known: BTreeMap<u64, Track>,
    /// Bumped whenever `known` changes (part of the field cache's stamp).
    pub(super) knowledge_version: u64,
    /// (sensor, target) pairs that have detected.
    pub(super) detected: BTreeSet<(usize, u64)>,
    pub(super) investigator: BTreeMap<u64, usize>,
    pub(super) pursuer: BTreeMap<u64, usize>,
    pub(super) next_refresh: f64,
    pub(super) next_state: f64,
    pub(super) coverage_samples: Vec<(f64, f64)>,
    pub(super) summary: Summary,
    pub(super) trace: Option<&'a mut dyn Write>,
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
        let setup = scenario;
        let mut positions: Vec<Vec2> = scenario.world.sensors.iter().map(|s| s.position).collect();
        if setup.game.initial_placement {
            let report = crate::plan::placement::place(scenario, planner.as_mut(), 20)?;
            positions = report.positions;
        }
        let v_max_target = setup.targets.speed[1];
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
        let sensors = scenario
            .world
            .sensors
            .iter()
            .zip(&positions)
            .map(|(s, &p)| SensorAgent {
                automaton: SensorAutomaton { kind: s.kind },
                run: Execution::new(
                    SensorMode::Sensing,
                    SensorState {
                        position: p,
                        distance: 0.0,
                    },
                    0.0,
                ),
                radius: s.radius,
                speed: s.speed,
                route: VecDeque::new(),
                goals: VecDeque::new(),
                task: Task::Idle,
                task_until: f64::INFINITY,
                outbox: Vec::new(),
            })
            .collect();
        let targets = draw_targets(scenario, &mut rng);
        let summary = Summary {
            seed,
            strategy: format!("{:?}", setup.game.strategy).to_lowercase(),
            targets_entered: 0,
            targets_detected: 0,
            targets_partially_observed: 0,
            targets_fully_observed: 0,
            targets_captured: 0,
            captures_by_pursuer: 0,
            targets_escaped: 0,
            detections: 0,
            investigations: 0,
            investigations_succeeded: 0,
            pursuits: 0,
            mean_capture_time: None,
            capture_times: Vec::new(),
            sim_time: 0.0,
            steps: 0,
            distance_per_sensor: Vec::new(),
            mean_p_track_k: 0.0,
            mean_area_coverage: 0.0,
        };
        let mut game = Game {
            scenario,
            grid,
            rng,
            planner,
            t: 0.0,
            steps: 0,
            targets,
            sensors,
            known: BTreeMap::new(),
            knowledge_version: 0,
            detected: BTreeSet::new(),
            investigator: BTreeMap::new(),
            pursuer: BTreeMap::new(),
            next_refresh: 0.0,
            next_state: 0.0,
            coverage_samples: Vec::new(),
            summary,
            trace,
        };
        game.write_header(seed)?;
        Ok(game)
    }

    pub(super) fn emit(&mut self, record: &Record) -> Result<(), GameError> {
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

    fn write_header(&mut self, seed: u64) -> Result<(), GameError> {
        let world = &self.scenario.world;
        let poly =
            |p: &crate::world::Polygon| p.vertices().iter().map(|v| [v.x, v.y]).collect::<Vec<_>>();
        let header = Record::Header {
            version: TRACE_VERSION,
            seed,
            dt: self.scenario.game.dt,
            duration: self.scenario.game.duration,
            k: self.scenario.coverage.k,
            strategy: self.summary.strategy.clone(),
            area: poly(&world.area),
            obstacles: world.obstacles.iter().map(poly).collect(),
            zones: world.zones.iter().map(poly).collect(),
            sensors: self
                .sensors
                .iter()
                .enumerate()
                .map(|(id, s)| SensorInfo {
                    id,
                    kind: s.automaton.kind.name(),
                    radius: s.radius,
                    speed: s.speed,
                    position: s.run.state.position.to_array(),
                })
                .collect(),
            grid: GridInfo {
                nx: self.grid.shape.nx,
                ny: self.grid.shape.ny,
                cell: self.grid.shape.cell,
                origin: self.grid.shape.origin.to_array(),
            },
            capture_radius: self.scenario.plan.pursuit.capture_radius,
            epsilon: self.scenario.coverage.epsilon,
            ctarget_apex_half_width: self.scenario.coverage.cone.apex_half_width,
            ctarget_half_angle: self.scenario.coverage.cone.half_angle,
        };
        self.emit(&header)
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
        self.sensors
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
            self.sensors.iter().map(|s| &s.run).collect(),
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
        self.summary.sim_time = self.t;
        self.summary.steps = self.steps;
        self.summary.distance_per_sensor =
            self.sensors.iter().map(|s| s.run.state.distance).collect();
        let times = &self.summary.capture_times;
        self.summary.mean_capture_time =
            (!times.is_empty()).then(|| times.iter().sum::<f64>() / times.len() as f64);
        let n = self.coverage_samples.len().max(1) as f64;
        // Folded from +0.0: `sum()` starts at −0.0, which a run without map
        // refreshes would report.
        let mean = |f: fn(&(f64, f64)) -> f64| {
            self.coverage_samples.iter().map(f).fold(0.0, |a, b| a + b) / n
        };
        self.summary.mean_p_track_k = mean(|c| c.0);
        self.summary.mean_area_coverage = mean(|c| c.1);
        let k = self.scenario.coverage.k;
        let mut per_target: BTreeMap<u64, usize> = BTreeMap::new();
        for &(_, target) in &self.detected {
            *per_target.entry(target).or_default() += 1;
        }
        self.summary.targets_detected = per_target.len() as u32;
        // Counts only grow, so a target at or past Partial once was partial.
        let reached = |level: Observation| {
            per_target
                .values()
                .filter(|&&c| Observation::of(c, k) >= level)
                .count() as u32
        };
        self.summary.targets_partially_observed = reached(Observation::Partial);
        self.summary.targets_fully_observed = reached(Observation::Full);
        let summary = self.summary.clone();
        self.emit(&Record::Summary(summary.clone()))?;
        if let Some(out) = self.trace.as_deref_mut() {
            out.flush()?;
        }
        let cones = self
            .known_cones()
            .into_iter()
            .filter(|c| c.partial)
            .collect();
        let final_state = FinalState {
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

    /// One step of Figure 3.
    pub fn step(&mut self) -> Result<(), GameError> {
        let dt = self.scenario.game.dt;
        self.step_targets(dt)?;
        self.step_sensors(dt)?;
        self.t += dt;
        self.steps += 1;
        if self.t + 1e-9 >= self.next_state {
            self.next_state += self.scenario.game.state_interval;
            self.record_state()?;
        }
        Ok(())
    }

    fn record_state(&mut self) -> Result<(), GameError> {
        let sensors = self
            .sensors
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
            .filter(|t| {
                matches!(
                    t.run.mode,
                    TargetMode::Active | TargetMode::AvoidingObstacles
                )
            })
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

    pub(super) fn mode_record(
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

    // ---- sensors ------------------------------------------------------------

    fn step_sensors(&mut self, dt: f64) -> Result<(), GameError> {
        let setup = self.scenario.game;
        if self.t + 1e-9 >= self.next_refresh {
            self.next_refresh += setup.map_refresh;
            let (p, a) = {
                let fields = self.fresh_fields()?;
                (fields.p_track_k, fields.area_coverage)
            };
            self.coverage_samples.push((p, a));
            self.emit(&Record::Coverage {
                t: self.t,
                p_track_k: p,
                area_coverage: a,
            })?;
        }
        self.expire_tasks();
        // Motion: desired controls, then one-step look-ahead.
        let mut controls: Vec<Vec2> = Vec::with_capacity(self.sensors.len());
        for j in 0..self.sensors.len() {
            let u = self.control(j, dt)?;
            controls.push(u);
        }
        let next: Vec<Vec2> = self
            .sensors
            .iter()
            .zip(&controls)
            .map(|(s, u)| s.run.state.position + *u * dt as f32)
            .collect();
        let mut conflict = vec![false; self.sensors.len()];
        for i in 0..self.sensors.len() {
            for j in (i + 1)..self.sensors.len() {
                let moving = controls[i] != Vec2::ZERO || controls[j] != Vec2::ZERO;
                if moving && next[i].distance(next[j]) < setup.min_separation {
                    conflict[i] = true; // the lower id yields
                }
            }
        }
        let mut switches = Vec::new();
        for (j, sensor) in self.sensors.iter_mut().enumerate() {
            let u = if conflict[j] { Vec2::ZERO } else { controls[j] };
            let input = SensorInput {
                u,
                conflict: conflict[j],
                has_message: !sensor.outbox.is_empty(),
                task: sensor.task,
            };
            if let Some(s) = sensor.run.step(&sensor.automaton, &input, dt) {
                switches.push((j, s));
            }
            if u != Vec2::ZERO {
                // Consume the part of the route this step covered.
                while sensor
                    .route
                    .front()
                    .is_some_and(|w| w.distance(sensor.run.state.position) < 1e-3)
                {
                    sensor.route.pop_front();
                }
            }
        }
        for (j, (from, to)) in switches {
            self.mode_record("sensor", j as u64, from, to)?;
        }
        self.detect()?;
        let delivered = self.communicate();
        self.captures()?;
        if setup.strategy == SensorStrategy::Reward {
            for target in delivered {
                self.deploy(target)?;
            }
        }
        Ok(())
    }

    /// The control u of sensor j: along its route at full speed, never into
    /// a cell its kind may not enter.
    fn control(&mut self, j: usize, dt: f64) -> Result<Vec2, GameError> {
        let strategy = self.scenario.game.strategy;
        if strategy == SensorStrategy::Static {
            return Ok(Vec2::ZERO);
        }
        if self.sensors[j].route.is_empty() {
            let next_goal = self.sensors[j].goals.pop_front().or_else(|| {
                (strategy == SensorStrategy::RandomWalk && self.sensors[j].task == Task::Idle)
                    .then(|| {
                        let kind = self.sensors[j].automaton.kind;
                        let free: Vec<usize> = (0..self.grid.shape.len())
                            .filter(|&c| self.grid.is_free(kind, c))
                            .collect();
                        // A kind without free cells has nowhere to walk: it stays.
                        (!free.is_empty()).then(|| {
                            self.grid
                                .shape
                                .centre_of(free[self.rng.random_range(0..free.len())])
                        })
                    })
                    .flatten()
            });
            if let Some(goal) = next_goal {
                self.route_to(j, goal)?;
            }
        }
        // Terminal homing: a pursuer that senses its target heads straight for it.
        if let Task::Pursue { target } = self.sensors[j].task {
            let here = self.sensors[j].run.state.position;
            let seen = self.targets.iter().find(|t| {
                t.id == target
                    && matches!(
                        t.run.mode,
                        TargetMode::Active | TargetMode::AvoidingObstacles
                    )
                    && t.run.state.position.distance(here) <= self.sensors[j].radius
            });
            if let Some(t) = seen {
                let p = t.run.state.position;
                self.sensors[j].route = VecDeque::from([p]);
            }
        }
        // A route starts at the cell the sensor stands in; when it stands
        // exactly on that cell's centre (after placement, say) the first
        // point is already reached, and a zero step would never consume it.
        let here = self.sensors[j].run.state.position;
        while self.sensors[j]
            .route
            .front()
            .is_some_and(|w| w.distance(here) < 1e-3)
        {
            self.sensors[j].route.pop_front();
        }
        let sensor = &self.sensors[j];
        let Some(&waypoint) = sensor.route.front() else {
            return Ok(Vec2::ZERO);
        };
        let reach = sensor.speed * dt as f32;
        let offset = waypoint - here;
        let step = if offset.length() <= reach {
            offset
        } else {
            offset.normalize() * reach
        };
        let next = here + step;
        let kind = sensor.automaton.kind;
        if !self.scenario.world.is_free(kind, next, 0.0) {
            // Blocked geometry ahead: hold and replan from here next step.
            self.sensors[j].route.clear();
            return Ok(Vec2::ZERO);
        }
        Ok(step / dt as f32)
    }

    fn expire_tasks(&mut self) {
        for j in 0..self.sensors.len() {
            let task = self.sensors[j].task;
            let target = match task {
                Task::Idle => continue,
                Task::Investigate { target } | Task::Pursue { target } => target,
            };
            let gone = self.targets.iter().any(|t| {
                t.id == target && matches!(t.run.mode, TargetMode::Captured | TargetMode::Escaped)
            });
            if gone || self.t > self.sensors[j].task_until {
                self.set_idle(j);
                self.investigator.retain(|_, s| *s != j);
                self.pursuer.retain(|_, s| *s != j);
            }
        }
    }

    pub(super) fn set_idle(&mut self, j: usize) {
        let s = &mut self.sensors[j];
        s.task = Task::Idle;
        s.task_until = f64::INFINITY;
        s.route.clear();
        s.goals.clear();
    }

    pub(super) fn release_tasks(&mut self, target: u64) {
        for j in [
            self.investigator.remove(&target),
            self.pursuer.remove(&target),
        ]
        .into_iter()
        .flatten()
        {
            self.set_idle(j);
        }
    }

    /// First-entry detections along the sensing graph G_s, with noise σ_z.
    fn detect(&mut self) -> Result<(), GameError> {
        let active: Vec<(usize, Vec2)> = self
            .targets
            .iter()
            .enumerate()
            .filter(|(_, t)| {
                matches!(
                    t.run.mode,
                    TargetMode::Active | TargetMode::AvoidingObstacles
                )
            })
            .map(|(i, t)| (i, t.run.state.position))
            .collect();
        let network = self.network(&active.iter().map(|a| a.1).collect::<Vec<_>>());
        let noise = Normal::new(0.0, self.scenario.noise.detection.max(0.0)).expect("σ ≥ 0");
        for j in 0..self.sensors.len() {
            for &t in &network.sensing.out[j] {
                let (index, truth) = active[t];
                let id = self.targets[index].id;
                if !self.detected.insert((j, id)) {
                    continue;
                }
                let measured =
                    truth + Vec2::new(noise.sample(&mut self.rng), noise.sample(&mut self.rng));
                let detection = Detection {
                    t: self.t,
                    position: measured,
                    sensor: j,
                };
                self.sensors[j].outbox.push((id, detection));
                self.summary.detections += 1;
                let distinct = self.detected.iter().filter(|(_, tid)| *tid == id).count();
                // SPEC §6: an investigation succeeds when the investigating
                // sensor itself makes the k-th distinct detection in time
                // (tasks past their timeout were ended before this).
                if self.investigator.get(&id) == Some(&j)
                    && distinct == self.scenario.coverage.k as usize
                {
                    self.summary.investigations_succeeded += 1;
                }
                self.emit(&Record::Detection {
                    t: self.t,
                    sensor: j,
                    target: id,
                    position: measured.to_array(),
                    distinct,
                    observation: Observation::of(distinct, self.scenario.coverage.k),
                })?;
            }
        }
        Ok(())
    }

    fn network(&self, targets: &[Vec2]) -> Network {
        let discs: Vec<(Vec2, f32)> = self
            .sensors
            .iter()
            .map(|s| (s.run.state.position, s.radius))
            .collect();
        let kinds = self
            .sensors
            .iter()
            .map(|s| s.automaton.kind.name())
            .collect();
        let zones = &self.scenario.world.zones;
        Network::build(&discs, kinds, targets, self.scenario.game.comm_range, |p| {
            zones.iter().any(|z| z.contains(p))
        })
    }

    /// Event-triggered communication over G_c: a sensor with a neighbour (or
    /// alone in the team) delivers its detections. Returns the targets whose
    /// shared track changed.
    fn communicate(&mut self) -> BTreeSet<u64> {
        let mut changed = BTreeSet::new();
        if self.sensors.iter().all(|s| s.outbox.is_empty()) {
            return changed;
        }
        let network = self.network(&[]);
        for j in 0..self.sensors.len() {
            let connected = self.sensors.len() == 1 || !network.communication.out[j].is_empty();
            if !connected || self.sensors[j].outbox.is_empty() {
                continue;
            }
            for (target, detection) in std::mem::take(&mut self.sensors[j].outbox) {
                let track = self.known.entry(target).or_insert_with(|| Track {
                    target,
                    detections: Vec::new(),
                });
                let at = track.detections.partition_point(|d| d.t <= detection.t);
                track.detections.insert(at, detection);
                changed.insert(target);
            }
        }
        if !changed.is_empty() {
            self.knowledge_version += 1;
        }
        changed
    }

    /// Figure 3, lines 22–26: a UGV within the capture radius of a target
    /// removes it, pursued or not (`[pursuit] capture = "any"`), or only once
    /// the team knows it from k distinct sensors (`"observed"`).
    fn captures(&mut self) -> Result<(), GameError> {
        let radius = self.scenario.plan.pursuit.capture_radius;
        let rule = self.scenario.plan.pursuit.capture;
        let k = self.scenario.coverage.k as usize;
        for i in 0..self.targets.len() {
            let target = &self.targets[i];
            if !matches!(
                target.run.mode,
                TargetMode::Active | TargetMode::AvoidingObstacles
            ) || target.captured_by.is_some()
            {
                continue;
            }
            let (id, p) = (target.id, target.run.state.position);
            if rule == CaptureRule::Observed
                && self
                    .known
                    .get(&id)
                    .is_none_or(|track| track.distinct_sensors() < k)
            {
                continue;
            }
            let can_capture = |s: &SensorAgent| {
                s.automaton.kind.can_capture() && s.run.state.position.distance(p) <= radius
            };
            // The target's own pursuer, when it is within reach, made the
            // capture; otherwise the lowest-id UGV within reach.
            let pursuer = self
                .pursuer
                .get(&id)
                .copied()
                .filter(|&j| can_capture(&self.sensors[j]));
            let capturer = pursuer.or_else(|| self.sensors.iter().position(can_capture));
            if let Some(j) = capturer {
                let entry = target.run.state.entry_time;
                self.targets[i].captured_by = Some(j);
                self.summary.targets_captured += 1;
                if pursuer.is_some() {
                    self.summary.captures_by_pursuer += 1;
                }
                let time_to_capture = self.t - entry;
                self.summary.capture_times.push(time_to_capture);
                self.emit(&Record::Capture {
                    t: self.t,
                    sensor: j,
                    target: id,
                    time_to_capture,
                    by_pursuer: pursuer.is_some(),
                })?;
                self.release_tasks(id);
            }
        }
        Ok(())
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

impl SensorAutomaton {
    /// Whether an edge is one of this automaton's (for trace checks).
    pub fn has_edge(&self, from: SensorMode, to: SensorMode) -> bool {
        self.edges().contains(&(from, to))
    }
}
