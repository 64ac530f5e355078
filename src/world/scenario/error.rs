//! Errors raised while reading and validating a scenario: one
//! [`ScenarioError`] variant per kind of problem, each naming its field.
//!
//! A message is `field: problem`, the field named once. It never names the
//! file: every caller that reads one says which (the CLI's `invalid scenario
//! PATH: …`), so the name would otherwise appear twice. [`ScenarioError::problem`]
//! is the message without the field, for callers that show the field
//! separately (the service's `BadRequest` violations). This is not where
//! checks live: those are `validate.rs` and the scenario's sections.

use crate::world::PolygonError;
use std::fmt;
use std::path::PathBuf;

/// Everything that can be wrong with a scenario. Each message names the field.
#[derive(Debug)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    Read {
        /// File that failed (not in the message: the caller names it).
        path: PathBuf,
        /// Underlying I/O error.
        source: std::io::Error,
    },
    /// TOML syntax, an unknown key, a missing key or a wrong type. The message
    /// carries the line, column and excerpt.
    Syntax {
        /// The name given to the text (file name, `<string>`, …); not in the
        /// message, which the caller puts in the context of that name.
        origin: String,
        /// What is wrong, in a user's words (an unknown key with the
        /// nearest known one), without the position.
        message: String,
        /// 1-based line and column, where known.
        at: Option<(usize, usize)>,
        /// The line with a caret under the problem (empty without `at`).
        excerpt: String,
    },
    /// NaN or infinity where a number is due.
    NonFinite {
        /// Dotted path of the field.
        field: String,
        /// Offending value.
        value: f64,
    },
    /// A size, radius or speed that must be positive.
    NonPositive {
        /// Dotted path of the field.
        field: String,
        /// Offending value.
        value: f64,
    },
    /// A number outside its allowed range.
    OutOfRange {
        /// Dotted path of the field.
        field: String,
        /// Offending value.
        value: f64,
        /// The allowed range, in words.
        expected: &'static str,
    },
    /// A polygon that is not simple, not convex where it must be, or degenerate.
    Polygon {
        /// Dotted path of the field.
        field: String,
        /// What is wrong with it (its text is part of the message).
        source: PolygonError,
    },
    /// An obstacle vertex outside the game area.
    OutsideArea {
        /// Dotted path of the field.
        field: String,
        /// Index of the vertex in the obstacle's polygon.
        vertex: usize,
        /// The vertex's x in the world frame, m (as the f32 it became).
        x: f32,
        /// The vertex's y in the world frame, m.
        y: f32,
    },
    /// A sensor placed outside S.
    SensorOutsideArea {
        /// Dotted path of the field.
        field: String,
        /// The sensor's x in the world frame, m.
        x: f32,
        /// The sensor's y in the world frame, m.
        y: f32,
    },
    /// A sensor placed inside an obstacle or zone that blocks its kind.
    SensorBlocked {
        /// Dotted path of the field.
        field: String,
        /// Sensor kind name (`ugv`, `uav`).
        kind: &'static str,
        /// The sensor's x in the world frame, m.
        x: f32,
        /// The sensor's y in the world frame, m.
        y: f32,
        /// Which polygon, e.g. `obstacles[2]`.
        blocker: String,
    },
    /// The grid would need more memory than allowed: refused before allocating.
    GridTooLarge {
        /// Cell side h as the file wrote it, m.
        cell: f64,
        /// Columns across the area's bounding box.
        nx: f64,
        /// Rows across the area's bounding box.
        ny: f64,
        /// Cells in all, nx·ny.
        cells: f64,
        /// Estimated memory of one field set, MiB, rounded up.
        needed_mib: f64,
        /// The limit in force (`grid.max_memory_mib`).
        limit_mib: u64,
    },
    /// The line space's tables would need more memory than allowed.
    LineSpaceTooLarge {
        /// Line angles N_θ.
        n_theta: u32,
        /// Line offsets N_ρ.
        n_rho: u32,
        /// Estimated memory of the tables, MiB, rounded up.
        needed_mib: f64,
        /// The limit in force (`grid.max_memory_mib`).
        limit_mib: u64,
    },
    /// A track that cannot be used.
    InvalidTrack {
        /// Dotted path of the field.
        field: String,
        /// What is wrong, in words (without the field).
        reason: String,
    },
    /// A key that contradicts another one that implies its value (a preset).
    Contradiction {
        /// Dotted path of the field.
        field: String,
        /// Its value as written.
        written: String,
        /// The other key.
        other: String,
        /// The other key's value as written.
        other_written: String,
        /// What the other key's value means for this field.
        other_means: String,
    },
    /// No `[[sensors]]` at all.
    NoSensors,
    /// Targets are due but no point of ∂S lets one enter.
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
            | ScenarioError::InvalidTrack { field, .. }
            | ScenarioError::Contradiction { field, .. } => field,
            ScenarioError::GridTooLarge { .. } => "grid.cell",
            ScenarioError::LineSpaceTooLarge { .. } => "coverage.n_rho",
            ScenarioError::NoSensors => "sensors",
            ScenarioError::NoEntry { .. } => "targets",
            ScenarioError::Read { .. } | ScenarioError::Syntax { .. } => "scenario",
        }
    }

    /// What is wrong, without the field's name: the message is
    /// `field: problem` (file-level problems have no field prefix).
    pub fn problem(&self) -> String {
        match self {
            ScenarioError::Read { source, .. } => format!("cannot read the file: {source}"),
            ScenarioError::Syntax {
                message,
                at: Some((line, column)),
                excerpt,
                ..
            } => format!("TOML parse error at line {line}, column {column}\n{excerpt}\n{message}"),
            ScenarioError::Syntax { message, .. } => message.clone(),
            ScenarioError::NonFinite { value, .. } => format!("{value} is not a finite number"),
            ScenarioError::NonPositive { value, .. } => {
                format!("must be greater than 0, got {}", num(*value))
            }
            ScenarioError::OutOfRange {
                value, expected, ..
            } => format!("{} is out of range, expected {expected}", num(*value)),
            ScenarioError::Polygon { source, .. } => format!("polygon {source}"),
            ScenarioError::OutsideArea { vertex, x, y, .. } => {
                format!("vertex {vertex} at ({x}, {y}) lies outside the area")
            }
            ScenarioError::SensorOutsideArea { x, y, .. } => {
                format!("sensor position ({x}, {y}) lies outside the area")
            }
            ScenarioError::SensorBlocked {
                kind,
                x,
                y,
                blocker,
                ..
            } => {
                format!("{kind} sensor at ({x}, {y}) lies inside {blocker}, which blocks its kind")
            }
            ScenarioError::GridTooLarge {
                cell,
                nx,
                ny,
                cells,
                needed_mib,
                limit_mib,
            } => format!(
                "{cell} gives {nx} x {ny} = {cells} cells, whose fields need about \
                 {needed_mib} MiB, over the limit of {limit_mib} MiB (grid.max_memory_mib); \
                 use a larger cell"
            ),
            ScenarioError::LineSpaceTooLarge {
                n_theta,
                n_rho,
                needed_mib,
                limit_mib,
            } => format!(
                "{n_theta} x {n_rho} lines need about {needed_mib} MiB of tables, over the \
                 limit of {limit_mib} MiB (grid.max_memory_mib); use fewer lines"
            ),
            ScenarioError::InvalidTrack { reason, .. } => reason.clone(),
            ScenarioError::Contradiction {
                written,
                other,
                other_written,
                other_means,
                ..
            } => format!(
                "{written} contradicts {other} = {other_written}, which means {other_means}; \
                 set one of the two, or both alike"
            ),
            ScenarioError::NoSensors => {
                "the scenario has no sensors; add at least one [[sensors]] table".into()
            }
            ScenarioError::NoEntry { count, offset } => format!(
                "{count} targets are due but no point of the area's boundary (∂S) lets a \
                 target enter: every boundary point moved {offset} m inward lies inside an \
                 obstacle or outside the area (an obstacle covers the boundary, or the area \
                 is thinner than that); free part of the boundary or set targets.count = 0"
            ),
        }
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScenarioError::Read { .. } | ScenarioError::Syntax { .. } => {
                f.write_str(&self.problem())
            }
            _ => write!(f, "{}: {}", self.field(), self.problem()),
        }
    }
}

/// By hand rather than thiserror's derive: a derived `source()` would hand
/// out the I/O or polygon error whose text the message already carries, and
/// a chain printer (the CLI's `{:#}`) would then print it twice. The cause
/// stays in the variant for callers that match on it.
impl std::error::Error for ScenarioError {}
