//! What can go wrong in a request, and the one place that turns it into
//! a gRPC status: the code, and a detail naming the field (`BadRequest`)
//! or the limit (`QuotaFailure`).

use super::snapshot_error::SnapshotError;
use crate::fields::FieldError;
use crate::plan::PlanError;
use tonic::{Code, Status};
use tonic_types::{ErrorDetails, StatusExt};

/// Domain errors of a request; `From<ServiceError> for Status` decides the codes.
#[derive(Debug, thiserror::Error)]
pub(crate) enum ServiceError {
    #[error(transparent)]
    Snapshot(#[from] SnapshotError),
    #[error("{field}: {message}")]
    Argument {
        field: &'static str,
        message: String,
    },
    /// A field whose name is built (`actions[2].goto.x`).
    #[error("{field}: {message}")]
    Field { field: String, message: String },
    /// A limit of the server, with the field to change.
    #[error("{field}: {message}")]
    Quota { field: String, message: String },
    #[error(transparent)]
    Fields(#[from] FieldError),
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error("internal error: {0}")]
    Internal(String),
}

impl From<ServiceError> for Status {
    fn from(e: ServiceError) -> Status {
        let message = e.to_string();
        // The message names the field once (`field: problem`, or a sentence
        // that says which); the violation carries the field and the problem
        // apart, so a client showing both does not repeat the name.
        let bad = |field: &str, description: String| {
            Status::with_error_details(
                Code::InvalidArgument,
                message.clone(),
                ErrorDetails::with_bad_request_violation(field, description),
            )
        };
        match &e {
            ServiceError::Snapshot(SnapshotError::Invalid {
                field,
                message: problem,
            }) => bad(field, problem.clone()),
            ServiceError::Snapshot(SnapshotError::TooLarge {
                field,
                asked,
                limit,
                unit,
            }) => quota(
                message.clone(),
                field,
                format!("{asked}, over the limit of {limit} {unit}"),
            ),
            ServiceError::Argument {
                field,
                message: problem,
            } => bad(field, problem.clone()),
            ServiceError::Field {
                field,
                message: problem,
            } => bad(field, problem.clone()),
            ServiceError::Quota {
                field,
                message: problem,
            } => quota(message.clone(), field, problem.clone()),
            ServiceError::Plan(p @ PlanError::NotFree { what, .. }) => bad(what, p.to_string()),
            ServiceError::Plan(p @ PlanError::UnknownSensor { .. }) => bad("sensor", p.to_string()),
            ServiceError::Plan(p @ PlanError::UnknownTrack(_)) => bad("target", p.to_string()),
            // The device's limit, not a cap of this service: the whole
            // snapshot (cells, sensors, tracks) makes the buffer.
            ServiceError::Fields(f @ FieldError::TooLarge { .. }) => {
                quota(message.clone(), "snapshot", f.to_string())
            }
            ServiceError::Fields(FieldError::Cancelled) => Status::cancelled(message),
            ServiceError::Fields(
                f @ (FieldError::Invalid(_) | FieldError::ShapeMismatch { .. }),
            ) => bad("snapshot", f.to_string()),
            _ => Status::internal(message),
        }
    }
}

/// RESOURCE_EXHAUSTED with a `QuotaFailure` detail: the field to change
/// (its `subject`) and the limit (in its `description`).
fn quota(message: String, subject: &str, description: String) -> Status {
    Status::with_error_details(
        Code::ResourceExhausted,
        message,
        ErrorDetails::with_quota_failure_violation(subject, description),
    )
}
