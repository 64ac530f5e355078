//! Sensor platforms: their kind (UGV or UAV), position, sensing disc and speed.
//!
//! This is the static description of a sensor that a scenario or a snapshot
//! gives; the sensor's behaviour (modes, motion) belongs to the game.

use glam::Vec2;
use serde::{Deserialize, Serialize};

/// The two platform kinds of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorKind {
    /// Ground vehicle: small disc, slow, blocked by obstacles and zones, can capture.
    Ugv,
    /// Aerial vehicle: large disc, fast, flies over obstacles, blocked by zones only.
    Uav,
}

impl SensorKind {
    /// Every kind, in the order used for per-kind arrays (free masks, `free.npy`).
    pub const ALL: [SensorKind; 2] = [SensorKind::Ugv, SensorKind::Uav];

    /// Index of this kind in per-kind arrays.
    pub fn index(self) -> usize {
        match self {
            SensorKind::Ugv => 0,
            SensorKind::Uav => 1,
        }
    }

    /// Whether obstacles block this kind (zones block both).
    pub fn blocked_by_obstacles(self) -> bool {
        matches!(self, SensorKind::Ugv)
    }

    /// Whether this kind may capture a target.
    pub fn can_capture(self) -> bool {
        matches!(self, SensorKind::Ugv)
    }

    /// Lower-case name as used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            SensorKind::Ugv => "ugv",
            SensorKind::Uav => "uav",
        }
    }
}

impl std::fmt::Display for SensorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One sensor as a scenario describes it. Its id is its index in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensor {
    /// Platform kind.
    pub kind: SensorKind,
    /// Position of the disc centre.
    pub position: Vec2,
    /// Sensing radius r_j.
    pub radius: f32,
    /// Maximum speed v_max (holonomic: |u| ≤ v_max).
    pub speed: f32,
}
