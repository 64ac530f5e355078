//! The sensor automaton (SPEC §1): Sensing, Communicating, Investigating,
//! Pursuing (UGV only) and AvoidingObstacles, with holonomic motion ṗ = u.
//!
//! The game's decision layer chooses the control u (following A* routes, one
//! step of look-ahead against collisions and blocked cells) and the task; the
//! automaton switches modes on them through guarded edges.

use crate::hybrid::HybridAutomaton;
use crate::world::SensorKind;
use glam::Vec2;
use serde::Serialize;

/// Sensor modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, strum::IntoStaticStr)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum SensorMode {
    /// Watching, from its place or walking as `[game] idle` says.
    Sensing,
    /// Sending new detections to the team (one step).
    Communicating,
    /// Deployed to a C-target to get the k-th detection.
    Investigating,
    /// Chasing a fully-observed target (UGVs only).
    Pursuing,
    /// Side-stepping (or holding) for a step to avoid a predicted collision.
    AvoidingObstacles,
}

/// A sensor's assignment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "task", rename_all = "snake_case")]
pub enum Task {
    /// No task: sensing where it stands (or walking at random).
    Idle,
    /// Investigate target `target`.
    Investigate {
        /// Target id.
        target: u64,
    },
    /// Pursue target `target`.
    Pursue {
        /// Target id.
        target: u64,
    },
}

/// Continuous state: the position and the odometer.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorState {
    /// Disc centre (x, y), m.
    pub position: Vec2,
    /// Distance travelled, m: an f64 odometer, since an f32 one stops
    /// growing by a step of a few centimetres after a few hundred km.
    pub distance: f64,
}

/// The step's inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorInput {
    /// Control: the velocity for this step, |u| ≤ v_max.
    pub u: Vec2,
    /// The route length the step covers, m: |u|·dt on a straight stretch,
    /// more where the step turns at a route point (the odometer counts it).
    pub length: f32,
    /// A collision with another sensor is predicted for this step.
    pub conflict: bool,
    /// Undelivered detections are waiting to be sent.
    pub has_message: bool,
    /// The current assignment.
    pub task: Task,
}

/// The sensor automaton of one platform kind.
#[derive(Debug, Clone, Copy)]
pub struct SensorAutomaton {
    /// UGV or UAV (UAVs have no Pursuing mode).
    pub kind: SensorKind,
}

use SensorMode::*;

const EDGES: [(SensorMode, SensorMode); 13] = [
    (Sensing, AvoidingObstacles),
    (Investigating, AvoidingObstacles),
    (Pursuing, AvoidingObstacles),
    (Sensing, Pursuing),
    (Investigating, Pursuing),
    (AvoidingObstacles, Pursuing),
    (Sensing, Investigating),
    (AvoidingObstacles, Investigating),
    (Investigating, Sensing),
    (Pursuing, Sensing),
    (AvoidingObstacles, Sensing),
    (Sensing, Communicating),
    (Communicating, Sensing),
];

impl HybridAutomaton for SensorAutomaton {
    type Mode = SensorMode;
    type State = SensorState;
    type Input = SensorInput;

    fn edges(&self) -> &[(SensorMode, SensorMode)] {
        &EDGES
    }

    fn guard(&self, from: SensorMode, to: SensorMode, _: &SensorState, i: &SensorInput) -> bool {
        let pursue = matches!(i.task, Task::Pursue { .. }) && self.kind.can_capture();
        let investigate = matches!(i.task, Task::Investigate { .. });
        let idle = i.task == Task::Idle;
        match (from, to) {
            (_, AvoidingObstacles) => i.conflict,
            (_, Pursuing) => pursue && !i.conflict,
            (_, Investigating) => investigate && !i.conflict,
            (Sensing, Communicating) => i.has_message && idle,
            (Communicating, Sensing) => !i.has_message || !idle,
            (_, Sensing) => idle && !i.conflict,
            _ => false,
        }
    }

    fn flow(&self, mode: SensorMode, s: &mut SensorState, i: &SensorInput, dt: f64) {
        // Avoiding, a sensor side-steps by u (zero when it holds).
        if mode == Communicating {
            return;
        }
        s.position += i.u * dt as f32;
        s.distance += i.length as f64;
    }
}
