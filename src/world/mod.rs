//! The world: game area S, convex obstacles, comm-poor zones, sensors and the
//! tracks observed so far (SPEC §2), and the scenario files that describe it.
//!
//! A [`World`] is geometry and state only; it is always valid because the only
//! ways to build one ([`Scenario::load`], [`Scenario::from_toml_str`] and the
//! service's snapshot conversion) validate. Grids and fields are built from it
//! elsewhere (`grid`, `fields`).

mod entry;
pub mod heading;
mod polygon;
mod scenario;
mod sensor;
pub mod synthetic;

pub use entry::{entry_offset, EntryStretch, EntryStretches, ENTRY_OFFSET_SHARE};
pub use polygon::{Polygon, PolygonError};
pub use scenario::{
    default_half_angle, locate, reword, AssociationMode, CaptureRule, ConeParams, CoverageParams,
    GameParams, GridParams, HeadingPrior, IdleMotion, InvestigationParams, NoiseParams, PlanParams,
    PursuitParams, PursuitStrategy, RewardWeights, Scenario, ScenarioError, SensingParams,
    SensorStrategy, TargetParams, DEFAULT_MAX_MEMORY_MIB, MAX_COORDINATE, MAX_FALSE_ALARM_RATE,
};
// The file format's structs, for the service's snapshot conversion.
pub(crate) use scenario::{association_gate, detections, file as scenario_file, grid_cells};
pub use sensor::{valid_sensor_ids, KindSpec, Sensor, SensorKind};

use crate::tracking::Track;
use glam::Vec2;

/// Area, obstacles, zones, sensors and tracks.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    /// The game area S (simple polygon, convex or not).
    pub area: Polygon,
    /// Convex obstacles O_i; they block UGVs and targets, not UAVs.
    pub obstacles: Vec<Polygon>,
    /// Comm-poor zones Z_i: virtual obstacles for every sensor, ignored by targets.
    pub zones: Vec<Polygon>,
    /// Sensors; a sensor's id is its index.
    pub sensors: Vec<Sensor>,
    /// Tracks observed so far.
    pub tracks: Vec<Track>,
}

impl World {
    /// The first polygon that blocks `kind` at `p`, counting points within
    /// `inflation` of its boundary as blocked, named like `obstacles[2]`.
    pub fn blocker_at(&self, kind: SensorKind, p: Vec2, inflation: f32) -> Option<String> {
        let hit = |poly: &Polygon| {
            poly.contains(p) || (inflation > 0.0 && poly.boundary_distance(p) < inflation)
        };
        if kind.blocked_by_obstacles() {
            if let Some(i) = self.obstacles.iter().position(hit) {
                return Some(format!("obstacles[{i}]"));
            }
        }
        self.zones
            .iter()
            .position(hit)
            .map(|i| format!("comm_zones[{i}]"))
    }

    /// Whether a sensor of `kind` may stand at `p`: inside S, unblocked.
    pub fn is_free(&self, kind: SensorKind, p: Vec2, inflation: f32) -> bool {
        self.area.contains(p) && self.blocker_at(kind, p, inflation).is_none()
    }

    /// Whether a target may be at `p`: inside S and outside every obstacle.
    pub fn is_target_free(&self, p: Vec2) -> bool {
        self.area.contains(p) && !self.obstacles.iter().any(|o| o.contains(p))
    }
}
