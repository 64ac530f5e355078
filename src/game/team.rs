//! The sensor team in the game: each sensor's execution, route and task, and
//! what the team knows (the shared track database). Its steps — choosing a
//! goal, moving with one-step look-ahead, first-entry detections, delivery
//! over G_c — change only this state and return what happened, for the loop
//! in `run/` to record.
//!
//! Nothing here plans: routes and deployments come from the game's planner.

use super::sensing::Sensing;
use super::sensor::{SensorAutomaton, SensorInput, SensorMode, SensorState, Task};
use super::targets::TargetAgent;
use crate::grid::CellGrid;
use crate::hybrid::network::Network;
use crate::hybrid::Execution;
use crate::plan::Stamp;
use crate::tracking::{Association, Detection, Track};
use crate::world::{Scenario, SensorStrategy, World};
use glam::Vec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::collections::{BTreeMap, BTreeSet, VecDeque};

/// One sensor in the game.
pub(super) struct SensorAgent {
    pub(super) automaton: SensorAutomaton,
    pub(super) run: Execution<SensorAutomaton>,
    /// Sensing radius, m.
    pub(super) radius: f32,
    /// Maximum speed, m/s.
    pub(super) speed: f32,
    /// Cell centres still to visit on the current A* route.
    pub(super) route: VecDeque<Vec2>,
    /// Waypoints after the route (sweep legs, pursuit waypoints).
    pub(super) goals: VecDeque<Vec2>,
    pub(super) task: Task,
    /// When the task times out, s (infinite when idle).
    pub(super) task_until: f64,
    /// Detections not yet delivered over G_c, with their true source
    /// (`None`: a false alarm), which only the books read.
    pub(super) outbox: Vec<(Option<u64>, Detection)>,
}

impl SensorAgent {
    /// Drops the route points already reached (within 1 mm).
    fn drop_reached(&mut self) {
        let here = self.run.state.position;
        while self.route.front().is_some_and(|w| w.distance(here) < 1e-3) {
            self.route.pop_front();
        }
    }
}

/// A detection made this step: a first-entry detection of a target, or a
/// false alarm (`target` is `None`).
pub(super) struct Sighting {
    pub(super) sensor: usize,
    pub(super) target: Option<u64>,
    /// The measured position (truth plus noise σ_z).
    pub(super) position: Vec2,
    /// Distinct sensors that have now detected the target (0 for a false
    /// alarm).
    pub(super) distinct: usize,
}

/// A detection delivered to the team's database this step.
pub(super) struct Delivery {
    pub(super) sensor: usize,
    /// When it was made, s.
    pub(super) detected_at: f64,
    /// Its true source (`None`: a false alarm), for the books.
    pub(super) source: Option<u64>,
    /// Where it was filed.
    pub(super) filed: Association,
}

/// The sensors and the team's knowledge.
pub(super) struct Team {
    pub(super) agents: Vec<SensorAgent>,
    /// The team's shared track database, by track id (the target's id
    /// when ids are known).
    pub(super) known: BTreeMap<u64, Track>,
    /// Bumped whenever `known` changes (part of the field cache's stamp).
    knowledge_version: u64,
    /// (sensor, target) pairs that have detected.
    pub(super) detected: BTreeSet<(usize, u64)>,
    /// The sensor model and its books.
    pub(super) sensing: Sensing,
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

    /// Ends sensor j's task: idle, no route, no goals.
    pub(super) fn set_idle(&mut self, j: usize) {
        let s = &mut self.agents[j];
        s.task = Task::Idle;
        s.task_until = f64::INFINITY;
        s.route.clear();
        s.goals.clear();
    }

    /// Where sensor j heads next once its route is done: its next waypoint,
    /// or, walking at random while idle, a random free cell of its kind.
    pub(super) fn next_goal(
        &mut self,
        j: usize,
        strategy: SensorStrategy,
        grid: &CellGrid,
        rng: &mut ChaCha8Rng,
    ) -> Option<Vec2> {
        let sensor = &mut self.agents[j];
        if let Some(goal) = sensor.goals.pop_front() {
            return Some(goal);
        }
        if strategy != SensorStrategy::RandomWalk || sensor.task != Task::Idle {
            return None;
        }
        let kind = sensor.automaton.kind;
        let free: Vec<usize> = (0..grid.shape.len())
            .filter(|&c| grid.is_free(kind, c))
            .collect();
        // A kind without free cells has nowhere to walk: it stays.
        (!free.is_empty()).then(|| grid.shape.centre_of(free[rng.random_range(0..free.len())]))
    }

    /// Terminal homing: a pursuer that senses its target heads straight for
    /// it. Without ids it cannot tell its target from another, so it heads
    /// for the nearest target it senses.
    pub(super) fn home_in(&mut self, j: usize, targets: &[TargetAgent]) {
        let knows_ids = self.sensing.knows_ids();
        let sensor = &mut self.agents[j];
        let Task::Pursue { target } = sensor.task else {
            return;
        };
        let here = sensor.run.state.position;
        let sensed = targets.iter().filter(|t| {
            t.is_moving()
                && (!knows_ids || t.id == target)
                && t.run.state.position.distance(here) <= sensor.radius
        });
        let nearest = sensed.min_by(|a, b| {
            let d = |t: &TargetAgent| t.run.state.position.distance(here);
            d(a).total_cmp(&d(b))
        });
        if let Some(t) = nearest {
            sensor.route = VecDeque::from([t.run.state.position]);
        }
    }

    /// The control u of sensor j: along its route at full speed, never into
    /// a point its kind may not occupy (then it holds, and replans next step).
    pub(super) fn velocity(&mut self, j: usize, dt: f64, world: &World) -> Vec2 {
        // A route starts at the cell the sensor stands in; when it stands
        // exactly on that cell's centre (after placement, say) the first
        // point is already reached, and a zero step would never consume it.
        self.agents[j].drop_reached();
        let sensor = &mut self.agents[j];
        let Some(&waypoint) = sensor.route.front() else {
            return Vec2::ZERO;
        };
        let here = sensor.run.state.position;
        let reach = sensor.speed * dt as f32;
        let offset = waypoint - here;
        let step = if offset.length() <= reach {
            offset
        } else {
            offset.normalize() * reach
        };
        if !world.is_free(sensor.automaton.kind, here + step, 0.0) {
            sensor.route.clear();
            return Vec2::ZERO;
        }
        step / dt as f32
    }

    /// One-step collision look-ahead: of two sensors that would come closer
    /// than `min_separation` with one of them moving, the lower id yields.
    pub(super) fn conflicts(&self, controls: &[Vec2], dt: f64, min_separation: f32) -> Vec<bool> {
        let next: Vec<Vec2> = self
            .agents
            .iter()
            .zip(controls)
            .map(|(s, u)| s.run.state.position + *u * dt as f32)
            .collect();
        let mut conflict = vec![false; self.agents.len()];
        for i in 0..self.agents.len() {
            for j in (i + 1)..self.agents.len() {
                let moving = controls[i] != Vec2::ZERO || controls[j] != Vec2::ZERO;
                if moving && next[i].distance(next[j]) < min_separation {
                    conflict[i] = true;
                }
            }
        }
        conflict
    }

    /// Moves every sensor by its control (zero in conflict) and returns the
    /// mode switches (sensor, from, to).
    pub(super) fn advance(
        &mut self,
        controls: &[Vec2],
        conflict: &[bool],
        dt: f64,
    ) -> Vec<(usize, SensorMode, SensorMode)> {
        let mut switches = Vec::new();
        for (j, sensor) in self.agents.iter_mut().enumerate() {
            let u = if conflict[j] { Vec2::ZERO } else { controls[j] };
            let input = SensorInput {
                u,
                conflict: conflict[j],
                has_message: !sensor.outbox.is_empty(),
                task: sensor.task,
            };
            if let Some((from, to)) = sensor.run.step(&sensor.automaton, &input, dt) {
                switches.push((j, from, to));
            }
            if u != Vec2::ZERO {
                // Consume the part of the route this step covered.
                sensor.drop_reached();
            }
        }
        switches
    }

    /// The proximity graphs among the sensors and toward `targets`.
    fn network(&self, scenario: &Scenario, targets: &[Vec2]) -> Network {
        let discs: Vec<(Vec2, f32)> = self
            .agents
            .iter()
            .map(|s| (s.run.state.position, s.radius))
            .collect();
        let kinds = self
            .agents
            .iter()
            .map(|s| s.automaton.kind.name())
            .collect();
        let zones = &scenario.world.zones;
        Network::build(&discs, kinds, targets, scenario.game.comm_range, |p| {
            zones.iter().any(|z| z.contains(p))
        })
    }

    /// Detections along the sensing graph G_s, with noise σ_z: first-entry
    /// detections (each entry detected with probability `p_detect`), then
    /// each sensor's false alarms. Each lands in its sensor's outbox and is
    /// returned.
    pub(super) fn detect(
        &mut self,
        scenario: &Scenario,
        targets: &[TargetAgent],
        t: f64,
        rng: &mut ChaCha8Rng,
    ) -> Vec<Sighting> {
        let active: Vec<(u64, Vec2)> = targets
            .iter()
            .filter(|t| t.is_moving())
            .map(|t| (t.id, t.run.state.position))
            .collect();
        let points: Vec<Vec2> = active.iter().map(|a| a.1).collect();
        let network = self.network(scenario, &points);
        let noise = Normal::new(0.0, scenario.noise.detection.max(0.0)).expect("σ ≥ 0");
        let mut sightings = Vec::new();
        for j in 0..self.agents.len() {
            for &seen in &network.sensing.out[j] {
                let (id, truth) = active[seen];
                if self.detected.contains(&(j, id)) || !self.sensing.detects(j, id, rng) {
                    continue;
                }
                self.detected.insert((j, id));
                let measured = truth + Vec2::new(noise.sample(rng), noise.sample(rng));
                let detection = Detection {
                    t,
                    position: measured,
                    sensor: j,
                };
                self.agents[j].outbox.push((Some(id), detection));
                let distinct = self.detected.iter().filter(|(_, tid)| *tid == id).count();
                sightings.push(Sighting {
                    sensor: j,
                    target: Some(id),
                    position: measured,
                    distinct,
                });
            }
        }
        self.sensing.end_step();
        for j in 0..self.agents.len() {
            let (centre, radius) = (self.agents[j].run.state.position, self.agents[j].radius);
            for truth in self.sensing.false_alarms(centre, radius, rng) {
                let measured = truth + Vec2::new(noise.sample(rng), noise.sample(rng));
                let detection = Detection {
                    t,
                    position: measured,
                    sensor: j,
                };
                self.agents[j].outbox.push((None, detection));
                sightings.push(Sighting {
                    sensor: j,
                    target: None,
                    position: measured,
                    distinct: 0,
                });
            }
        }
        sightings
    }

    /// Event-triggered communication over G_c: a sensor with a neighbour (or
    /// alone in the team) delivers its detections, each filed into a track
    /// by the sensor model — without ids in time order (ties: lower sensor
    /// id), as the association rule asks. Returns the tracks that changed
    /// and the deliveries.
    pub(super) fn communicate(&mut self, scenario: &Scenario) -> (BTreeSet<u64>, Vec<Delivery>) {
        let mut changed = BTreeSet::new();
        if self.agents.iter().all(|s| s.outbox.is_empty()) {
            return (changed, Vec::new());
        }
        let network = self.network(scenario, &[]);
        let mut delivered = Vec::new();
        for j in 0..self.agents.len() {
            let connected = self.agents.len() == 1 || !network.communication.out[j].is_empty();
            if connected {
                let outbox = std::mem::take(&mut self.agents[j].outbox);
                delivered.extend(outbox.into_iter().map(|(source, d)| (j, source, d)));
            }
        }
        if !self.sensing.knows_ids() {
            delivered.sort_by(|a, b| a.2.t.total_cmp(&b.2.t).then(a.0.cmp(&b.0)));
        }
        let deliveries: Vec<Delivery> = delivered
            .into_iter()
            .map(|(sensor, source, detection)| {
                let filed = self.sensing.file(&mut self.known, source, detection);
                changed.insert(filed.track());
                Delivery {
                    sensor,
                    detected_at: detection.t,
                    source,
                    filed,
                }
            })
            .collect();
        if !changed.is_empty() {
            self.knowledge_version += 1;
        }
        (changed, deliveries)
    }
}
