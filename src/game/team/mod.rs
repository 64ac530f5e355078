//! The sensor team in the game: each sensor's execution, route and task, and
//! what the team knows (the shared track database). Its steps — choosing a
//! goal, moving with one-step look-ahead, first-entry detections, delivery
//! over G_c — change only this state and return what happened, for the loop
//! in `run/` to record.
//!
//! Nothing here plans: routes and deployments come from the game's planner.
//! This file holds the state and what reads or assigns it; `motion.rs` the
//! sensors' motion (goals, homing, the control along a route, the
//! look-ahead), `detections.rs` detection and delivery.

mod detections;
mod lookahead;
mod motion;

use super::sensing::Sensing;
use super::sensor::{SensorAutomaton, SensorMode, SensorState, Task};
use crate::hybrid::Execution;
use crate::plan::Stamp;
use crate::tracking::{Detection, Track};
use crate::world::{Scenario, SensorKind, World};
use glam::Vec2;
use std::collections::{BTreeMap, BTreeSet, VecDeque};

/// One sensor in the game.
pub(super) struct SensorAgent {
    automaton: SensorAutomaton,
    run: Execution<SensorAutomaton>,
    /// Sensing radius, m.
    radius: f32,
    /// Maximum speed, m/s.
    speed: f32,
    /// Cell centres still to visit on the current A* route.
    route: VecDeque<Vec2>,
    /// Waypoints after the route (sweep legs, pursuit waypoints).
    goals: VecDeque<Vec2>,
    task: Task,
    /// When the task times out, s (infinite when idle).
    task_until: f64,
    /// Detections not yet delivered over G_c, with their true source
    /// (`None`: a false alarm), which only the books read.
    outbox: Vec<(Option<u64>, Detection)>,
    /// This step's planned stride along the route (set with the control).
    stride: Stride,
    /// Steps in a row the look-ahead made it yield, and to whom.
    held: (u32, Option<usize>),
}

/// A step's walk along the route: the route points it passes and the
/// length it covers (the route's, not the chord's, where it turns).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Stride {
    passed: usize,
    length: f32,
}

impl SensorAgent {
    /// Where the sensor is.
    pub(super) fn position(&self) -> Vec2 {
        self.run.state.position
    }

    /// Its mode now.
    pub(super) fn mode(&self) -> SensorMode {
        self.run.mode
    }

    /// Its kind.
    pub(super) fn kind(&self) -> SensorKind {
        self.automaton.kind
    }

    /// Sensing radius, m.
    pub(super) fn radius(&self) -> f32 {
        self.radius
    }

    /// Maximum speed, m/s.
    pub(super) fn speed(&self) -> f32 {
        self.speed
    }

    /// Its task.
    pub(super) fn task(&self) -> Task {
        self.task
    }

    /// The track it pursues, if it pursues one.
    pub(super) fn pursued(&self) -> Option<u64> {
        match self.task {
            Task::Pursue { target } => Some(target),
            _ => None,
        }
    }

    /// When its task times out, s (infinite when idle).
    pub(super) fn task_until(&self) -> f64 {
        self.task_until
    }

    /// The cell centres still to visit on its route.
    pub(super) fn route(&self) -> &VecDeque<Vec2> {
        &self.route
    }

    /// Metres travelled so far (accumulated in f64).
    pub(super) fn distance(&self) -> f64 {
        self.run.state.distance
    }

    /// Its hybrid execution.
    pub(super) fn execution(&self) -> &Execution<SensorAutomaton> {
        &self.run
    }

    /// Whether it holds an undelivered detection whose true source is
    /// `target` (only a team that knows ids can tell).
    pub(super) fn holds_detection_of(&self, target: u64) -> bool {
        self.outbox
            .iter()
            .any(|(source, _)| *source == Some(target))
    }

    /// Whether it is of a kind that captures and within `radius` of `p`.
    pub(super) fn can_capture(&self, p: Vec2, radius: f32) -> bool {
        self.automaton.kind.can_capture() && self.position().distance(p) <= radius
    }

    /// Drops the route points already reached (within 1 mm).
    fn drop_reached(&mut self) {
        let here = self.run.state.position;
        while self.route.front().is_some_and(|w| w.distance(here) < 1e-3) {
            self.route.pop_front();
        }
    }
}

/// The sensors and the team's knowledge.
pub(super) struct Team {
    agents: Vec<SensorAgent>,
    /// The team's shared track database, by track id (the target's id
    /// when ids are known).
    known: BTreeMap<u64, Track>,
    /// Bumped whenever `known` changes (part of the field cache's stamp).
    knowledge_version: u64,
    /// The truth: (sensor, target) pairs that have detected.
    detected: BTreeSet<(usize, u64)>,
    /// The sensor model.
    sensing: Sensing,
}

impl Team {
    /// The scenario's sensors at `positions`, idle, knowing nothing.
    pub(super) fn new(scenario: &Scenario, positions: &[Vec2]) -> Team {
        let agents = scenario
            .world
            .sensors
            .iter()
            .zip(positions)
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
                stride: Stride::default(),
                held: (0, None),
            })
            .collect();
        Team {
            agents,
            known: BTreeMap::new(),
            knowledge_version: 0,
            detected: BTreeSet::new(),
            sensing: Sensing::new(scenario),
        }
    }

    /// How many sensors.
    pub(super) fn len(&self) -> usize {
        self.agents.len()
    }

    /// Sensor j.
    pub(super) fn sensor(&self, j: usize) -> &SensorAgent {
        &self.agents[j]
    }

    /// Every sensor, by id.
    pub(super) fn sensors(&self) -> &[SensorAgent] {
        &self.agents
    }

    /// The team's track `id`, if it has one.
    pub(super) fn track(&self, id: u64) -> Option<&Track> {
        self.known.get(&id)
    }

    /// The team's tracks, by id.
    pub(super) fn tracks(&self) -> impl Iterator<Item = &Track> {
        self.known.values()
    }

    /// The sensor model.
    pub(super) fn sensing(&self) -> &Sensing {
        &self.sensing
    }

    /// The team takes `track`'s target for caught: no more detections or
    /// tasks for that track (without ids; with ids the truth says).
    pub(super) fn close_track(&mut self, track: u64) {
        self.sensing.close(track);
    }

    /// Puts sensor j on `route` (cell centres to visit), keeping its task
    /// and goals.
    pub(super) fn set_route(&mut self, j: usize, route: impl IntoIterator<Item = Vec2>) {
        self.agents[j].route = route.into_iter().collect();
    }

    /// Gives sensor j `task` until `until` (s): `route` to its start, then
    /// `goals`.
    pub(super) fn assign(
        &mut self,
        j: usize,
        task: Task,
        until: f64,
        route: impl IntoIterator<Item = Vec2>,
        goals: impl IntoIterator<Item = Vec2>,
    ) {
        let s = &mut self.agents[j];
        s.task = task;
        s.task_until = until;
        s.route = route.into_iter().collect();
        s.goals = goals.into_iter().collect();
    }

    /// Metres travelled so far, per sensor.
    pub(super) fn odometers(&self) -> Vec<f64> {
        self.agents.iter().map(SensorAgent::distance).collect()
    }

    /// The world as the team knows it now: sensors where they are, the
    /// tracks with a line.
    pub(super) fn snapshot(&self, scenario: &Scenario) -> World {
        let mut world = scenario.world.clone();
        for (s, agent) in world.sensors.iter_mut().zip(&self.agents) {
            s.position = agent.run.state.position;
        }
        world.tracks = self
            .known
            .values()
            .filter(|t| t.line().is_some())
            .cloned()
            .collect();
        world
    }

    /// What the current knowledge is: sensor positions and knowledge version.
    pub(super) fn stamp(&self) -> Stamp {
        (
            self.agents
                .iter()
                .map(|s| s.run.state.position.to_array().map(f32::to_bits))
                .collect(),
            self.knowledge_version,
        )
    }

    /// The truth's count of the distinct sensors that have detected
    /// `target`.
    fn detectors(&self, target: u64) -> usize {
        self.detected.iter().filter(|(_, t)| *t == target).count()
    }

    /// Ends sensor j's task: idle, no route, no goals.
    pub(super) fn set_idle(&mut self, j: usize) {
        let s = &mut self.agents[j];
        s.task = Task::Idle;
        s.task_until = f64::INFINITY;
        s.route.clear();
        s.goals.clear();
    }
}

#[cfg(test)]
mod motion_tests;
