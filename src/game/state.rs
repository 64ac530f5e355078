//! What a game looks like from outside: each sensor and target as
//! [`Game::sensors`](super::Game::sensors) and
//! [`Game::targets`](super::Game::targets) show them, and the state a run
//! ends in (for rendering). Plain data: the game's own books are in `run/`
//! and its parts.

use super::sensor::{SensorMode, Task};
use super::target::{TargetMode, TargetState};
use crate::fields::ctarget::TrackCone;
use crate::fields::FieldSet;
use crate::world::SensorKind;
use glam::Vec2;

/// What a sensor looks like from outside.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorView {
    /// Platform kind.
    pub kind: SensorKind,
    /// Disc centre (x, y), m.
    pub position: Vec2,
    /// Sensing radius, m.
    pub radius: f32,
    /// Mode of its automaton.
    pub mode: SensorMode,
    /// The deployment it is on, if any.
    pub task: Task,
}

/// What a target looks like from outside.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetView {
    /// Target id (order of arrival, from 0).
    pub id: u64,
    /// Mode of its automaton.
    pub mode: TargetMode,
    /// State (position, velocity, entry heading).
    pub state: TargetState,
    /// Positions sampled along the way.
    pub trail: Vec<Vec2>,
}

/// The state at the end of a run, for rendering.
#[derive(Debug, Clone)]
pub struct FinalState {
    /// The seed the run was played with.
    pub seed: u64,
    /// Game time at the end, s.
    pub time: f64,
    /// Every sensor, by id.
    pub sensors: Vec<SensorView>,
    /// Targets that entered.
    pub targets: Vec<TargetView>,
    /// Measured positions of the detections in the team's track database.
    pub detections: Vec<Vec2>,
    /// Cones of the known partially-observed tracks.
    pub cones: Vec<TrackCone>,
    /// The latest fields, if any were computed.
    pub fields: Option<FieldSet>,
}
