//! Errors raised while reading and validating a scenario.

use super::polygon::PolygonError;
use std::path::PathBuf;

/// Everything that can be wrong with a scenario. Each message names the field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario {path}: {source}")]
    Read {
        /// File that failed.
        path: PathBuf,
        /// Underlying I/O error.
        source: std::io::Error,
    },
    /// TOML syntax, an unknown key, a missing key or a wrong type. The message
    /// carries toml's line, column and excerpt.
    #[error("{origin}: {message}")]
    Syntax {
        /// File name (or `<string>`).
        origin: String,
        /// toml's message, with position.
        message: String,
    },
    /// NaN or infinity.
    #[error("{field}: {value} is not a finite number")]
    NonFinite {
        /// Dotted path of the field.
        field: String,
        /// Offending value.
        value: f64,
    },
    /// A size, radius or speed that must be positive.
    #[error("{field}: must be greater than 0, got {}", num(*value))]
    NonPositive {
        /// Dotted path of the field.
        field: String,
        /// Offending value.
        value: f64,
    },
    /// A number outside its allowed range.
    #[error("{field}: {} is out of range, expected {expected}", num(*value))]
    OutOfRange {
        /// Dotted path of the field.
        field: String,
        /// Offending value.
        value: f64,
        /// The allowed range, in words.
        expected: &'static str,
    },
    /// A polygon that is not simple, not convex where it must be, or degenerate.
    #[error("{field}: polygon {source}")]
    Polygon {
        /// Dotted path of the field.
        field: String,
        /// What is wrong with it.
        source: PolygonError,
    },
    /// An obstacle vertex outside the game area.
    #[error("{field}: vertex {vertex} at ({x}, {y}) lies outside the area")]
    OutsideArea {
        /// Dotted path of the field.
        field: String,
        /// Vertex index.
        vertex: usize,
        /// Vertex x.
        x: f32,
        /// Vertex y.
        y: f32,
    },
    /// A sensor placed outside S.
    #[error("{field}: sensor position ({x}, {y}) lies outside the area")]
    SensorOutsideArea {
        /// Dotted path of the field.
        field: String,
        /// Position x.
        x: f32,
        /// Position y.
        y: f32,
    },
    /// A sensor placed inside an obstacle or zone that blocks its kind.
    #[error("{field}: {kind} sensor at ({x}, {y}) lies inside {blocker}, which blocks its kind")]
    SensorBlocked {
        /// Dotted path of the field.
        field: String,
        /// Sensor kind name.
        kind: &'static str,
        /// Position x.
        x: f32,
        /// Position y.
        y: f32,
        /// Which polygon, e.g. `obstacles[2]`.
        blocker: String,
    },
    /// The grid would need more memory than allowed: refused before allocating.
    #[error(
        "grid.cell: {cell} gives {nx} x {ny} = {cells} cells, whose fields need about \
         {needed_mib} MiB, over the limit of {limit_mib} MiB (grid.max_memory_mib); \
         use a larger cell"
    )]
    GridTooLarge {
        /// Cell side.
        cell: f64,
        /// Columns.
        nx: f64,
        /// Rows.
        ny: f64,
        /// nx·ny.
        cells: f64,
        /// Estimated memory.
        needed_mib: f64,
        /// The limit in force.
        limit_mib: u64,
    },
    /// The line space's tables would need more memory than allowed.
    #[error(
        "coverage.n_rho: {n_theta} x {n_rho} lines need about {needed_mib} MiB of tables, \
         over the limit of {limit_mib} MiB (grid.max_memory_mib); use fewer lines"
    )]
    LineSpaceTooLarge {
        /// N_θ.
        n_theta: u32,
        /// N_ρ.
        n_rho: u32,
        /// Estimated memory.
        needed_mib: f64,
        /// The limit in force.
        limit_mib: u64,
    },
    /// A track that cannot be used.
    #[error("{field}: {reason}")]
    InvalidTrack {
        /// Dotted path of the field.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// No `[[sensors]]` at all.
    #[error("sensors: the scenario has no sensors; add at least one [[sensors]] table")]
    NoSensors,
    /// Targets are due but no point of ∂S lets one enter.
    #[error(
        "targets: {count} targets are due but no point of the area's boundary (∂S) lets a \
         target enter: every boundary point moved {offset} m inward lies inside an obstacle \
         or outside the area (an obstacle covers the boundary, or the area is thinner \
         than that); free part of the boundary or set targets.count = 0"
    )]
    NoEntry {
        /// `targets.count`.
        count: u32,
        /// The inward offset δ tried, m.
        offset: f64,
    },
}

/// A number as a message shows it: plain in the everyday range, in
/// scientific notation beyond it (1e300 rather than 301 digits).
fn num(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e16).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

impl ScenarioError {
    /// The dotted path of the offending field (`"scenario"` for file-level problems).
    pub fn field(&self) -> &str {
        match self {
            ScenarioError::NonFinite { field, .. }
            | ScenarioError::NonPositive { field, .. }
            | ScenarioError::OutOfRange { field, .. }
            | ScenarioError::Polygon { field, .. }
            | ScenarioError::OutsideArea { field, .. }
            | ScenarioError::SensorOutsideArea { field, .. }
            | ScenarioError::SensorBlocked { field, .. }
            | ScenarioError::InvalidTrack { field, .. } => field,
            ScenarioError::GridTooLarge { .. } => "grid.cell",
            ScenarioError::LineSpaceTooLarge { .. } => "coverage.n_rho",
            ScenarioError::NoSensors => "sensors",
            ScenarioError::NoEntry { .. } => "targets",
            ScenarioError::Read { .. } | ScenarioError::Syntax { .. } => "scenario",
        }
    }
}
