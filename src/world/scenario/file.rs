//! The scenario file as serde reads it: one struct per table, numbers as
//! written (f64, i64), unknown keys rejected, defaults filled in.
//!
//! These structs are the format and nothing more: no checks beyond TOML's
//! types, no conversion to f32. They are also what a gRPC snapshot becomes
//! (`service/convert.rs` builds them directly), so files and snapshots go
//! through the one validation in `scenario/assemble.rs`.

pub(crate) use super::game_params::{GameFile, NoiseFile, TargetsFile};
pub(crate) use super::plan_params::{InvestigationFile, PursuitFile, RewardFile};
pub(crate) use super::sensing::SensingFile;
use crate::world::SensorKind;
use serde::Deserialize;

/// Default budget for one field set (`grid.max_memory_mib`).
pub const DEFAULT_MAX_MEMORY_MIB: u64 = 4096;

/// A whole scenario file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ScenarioFile {
    pub(crate) area: PolygonFile,
    pub(crate) grid: GridFile,
    #[serde(default)]
    pub(crate) coverage: CoverageFile,
    #[serde(default)]
    pub(crate) obstacles: Vec<PolygonFile>,
    #[serde(default)]
    pub(crate) comm_zones: Vec<PolygonFile>,
    #[serde(default)]
    pub(crate) sensors: Vec<SensorFile>,
    #[serde(default)]
    pub(crate) tracks: Vec<TrackFile>,
    #[serde(default)]
    pub(crate) reward: RewardFile,
    #[serde(default)]
    pub(crate) pursuit: PursuitFile,
    #[serde(default)]
    pub(crate) investigation: InvestigationFile,
    #[serde(default)]
    pub(crate) targets: TargetsFile,
    #[serde(default)]
    pub(crate) game: GameFile,
    #[serde(default)]
    pub(crate) noise: NoiseFile,
    #[serde(default)]
    pub(crate) sensing: SensingFile,
}

/// `[area]`, `[[obstacles]]`, `[[comm_zones]]`: vertices `[x, y]` in the
/// world frame, m, in order around the boundary.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PolygonFile {
    pub(crate) polygon: Vec<[f64; 2]>,
}

/// The `[grid]` section as written in the file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct GridFile {
    pub(crate) cell: f64,
    #[serde(default)]
    pub(crate) inflation: f64,
    #[serde(default = "default_max_memory")]
    pub(crate) max_memory_mib: u64,
}

fn default_max_memory() -> u64 {
    DEFAULT_MAX_MEMORY_MIB
}

/// `[coverage]`; integers are i64 so that a negative one reaches
/// validation (and its field-naming message) instead of a type error.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct CoverageFile {
    #[serde(default = "default_k")]
    pub(crate) k: i64,
    #[serde(default = "default_epsilon")]
    pub(crate) epsilon: f64,
    #[serde(default = "default_n_theta")]
    pub(crate) n_theta: i64,
    #[serde(default = "default_n_rho")]
    pub(crate) n_rho: i64,
    #[serde(default)]
    pub(crate) min_area_coverage: f64,
    pub(crate) ctarget_apex_half_width: Option<f64>,
    pub(crate) ctarget_half_angle_deg: Option<f64>,
    #[serde(default = "default_hypotheses")]
    pub(crate) hypotheses: [i64; 2],
    pub(crate) heading_prior: Option<HeadingPriorFile>,
}

/// No `[coverage]` section: every key's default.
impl Default for CoverageFile {
    fn default() -> Self {
        CoverageFile {
            k: default_k(),
            epsilon: default_epsilon(),
            n_theta: default_n_theta(),
            n_rho: default_n_rho(),
            min_area_coverage: 0.0,
            ctarget_apex_half_width: None,
            ctarget_half_angle_deg: None,
            hypotheses: default_hypotheses(),
            heading_prior: None,
        }
    }
}

/// `[coverage.heading_prior]`, in degrees.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct HeadingPriorFile {
    pub(crate) direction_deg: f64,
    pub(crate) spread_deg: f64,
}

pub(crate) fn default_k() -> i64 {
    3
}
pub(crate) fn default_epsilon() -> f64 {
    0.2
}
pub(crate) fn default_n_theta() -> i64 {
    360
}
pub(crate) fn default_n_rho() -> i64 {
    1024
}
/// `[N_s, N_δ]`: hypothesis offsets across the apex, angles across the cone.
pub(crate) fn default_hypotheses() -> [i64; 2] {
    [9, 17]
}

/// One `[[sensors]]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SensorFile {
    pub(crate) kind: SensorKind,
    pub(crate) position: [f64; 2],
    pub(crate) radius: f64,
    pub(crate) speed: f64,
}

/// One `[[tracks]]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct TrackFile {
    pub(crate) target: u64,
    pub(crate) detections: Vec<DetectionFile>,
}

/// One detection of a track: time (s), position (world frame, m) and the
/// id (index) of the sensor that made it.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct DetectionFile {
    pub(crate) t: f64,
    pub(crate) position: [f64; 2],
    pub(crate) sensor: i64,
}
