//! The messages of `marcopolo.v1` and the library's types, both ways:
//! snapshots into validated scenarios (`convert`, refusals in
//! `snapshot_error`) and back (`snapshot`), a game's sections beside its
//! world (`game_settings`), the caps checked on a request before anything
//! is allocated (`limits`), the proto's enums (`enums`, one table each),
//! each field of the field table on the wire (`field_table`), field values
//! as packed floats or little-endian bytes (`field_encoding`, and the
//! `Field` message coded by hand in `field_message`), and the one
//! mapping of the service's errors to gRPC statuses (`status`). Nothing
//! here serves or calls: the server and the client both use it.

pub(crate) mod convert;
pub(crate) mod enums;
pub(crate) mod field_encoding;
mod field_message;
pub(crate) mod field_table;
pub(crate) mod game_settings;
pub(crate) mod limits;
pub(crate) mod snapshot;
pub(crate) mod snapshot_error;
pub(crate) mod status;

pub use convert::scenario_from_snapshot;
pub use field_message::Field;
pub use limits::Limits;
pub use snapshot::snapshot_of;
pub use snapshot_error::SnapshotError;
