//! Why a snapshot was refused, in the snapshot's own words: a scenario
//! file's field path renamed into the proto's.

use crate::world::ScenarioError;

/// Why a snapshot was refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SnapshotError {
    /// A field is missing or invalid.
    #[error("{field}: {message}")]
    Invalid {
        /// Path of the field in the snapshot (`sensors[2].radius`).
        field: String,
        /// What is wrong, without the field's name (the message adds it).
        message: String,
    },
    /// A size over the service's caps ([`Limits`](super::limits::Limits)).
    #[error("{field}: {asked}, over the limit of {limit} {unit}")]
    TooLarge {
        /// The field to change (`grid.cell`, `sensors`, …).
        field: &'static str,
        /// What the request asks for, in words (`3 x 3 = 9 cells`).
        asked: String,
        /// The cap in force.
        limit: u64,
        /// What the cap counts (`cells`, `MiB`, …).
        unit: &'static str,
    },
}

impl From<ScenarioError> for SnapshotError {
    fn from(e: ScenarioError) -> Self {
        let message = match e {
            // The file's advice (`[[sensors]]` tables) is no help here.
            ScenarioError::NoSensors => "the snapshot has no sensors; add at least one".into(),
            _ => e.problem(),
        };
        SnapshotError::Invalid {
            field: snapshot_field(e.field()),
            message,
        }
    }
}

/// A scenario file's field path in the snapshot's words: a polygon's
/// `polygon` is its `vertices`, `coverage.hypotheses[0]` and `[1]` are
/// `coverage.hypothesis_offsets` and `hypothesis_angles`; every other name
/// is the same in both.
pub(crate) fn snapshot_field(file: &str) -> String {
    match file {
        "coverage.hypotheses[0]" => "coverage.hypothesis_offsets".into(),
        "coverage.hypotheses[1]" => "coverage.hypothesis_angles".into(),
        _ => file.replacen(".polygon", ".vertices", 1),
    }
}

pub(crate) fn invalid(field: &str, message: impl Into<String>) -> SnapshotError {
    SnapshotError::Invalid {
        field: field.into(),
        message: message.into(),
    }
}
