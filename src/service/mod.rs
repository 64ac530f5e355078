//! The gRPC boundary (package `marcopolo.v1`, `proto/marcopolo/v1/`): world
//! snapshots in, fields, A* paths and deployments out, for clients in any
//! language; the `GameService`'s held games; and [`RemotePlanner`], a
//! [`Planner`](crate::plan::Planner) (not a field backend) that asks such a
//! server: what `sim --server` runs on.
//!
//! Three folders, one side each:
//! - `wire/`: the messages and the library's types, both ways — snapshots
//!   into validated scenarios (`convert`) and back (`snapshot`), the caps on
//!   a request (`limits`), field values on the wire (`field_encoding`,
//!   `field_message`), the proto's enums (`enums`), and the one mapping of
//!   errors to statuses (`status`);
//! - `server/`: the services ([`FieldServer`], [`GameServer`]) and what runs
//!   around them: metrics, tokens, the grids of recent maps, [`serve`];
//! - `client/`: what a client needs: its options ([`RemoteOptions`]), the
//!   connections and the retry policy, and [`RemotePlanner`].
//!
//! `tls.rs` is both sides' TLS; `error_text.rs` how an error and its causes
//! are written in one line.

mod client;
mod error_text;
mod server;
mod tls;
mod wire;

pub use client::{Bearer, Client, RemoteOptions, RemotePlanner, SERVICE_CONFIG};
pub use server::{
    first_token, serve, serve_secured, serve_with_metrics, FieldServer, GameLimits, GameServer,
    Security, ServiceConfig, TokenError, Tokens, MAX_ASSOCIATION_DETECTIONS, MAX_GAME_STEPS,
};
pub use tls::{ClientTls, ServerTls, TlsError};
pub use wire::{scenario_from_snapshot, snapshot_of, Limits, SnapshotError};

/// The generated messages and service stubs.
#[allow(missing_docs, clippy::all)]
pub mod proto {
    tonic::include_proto!("marcopolo.v1");

    /// Coded by hand for speed (`build.rs` maps the proto type to it).
    pub use super::wire::Field;

    /// The encoded descriptor set, for reflection.
    pub const FILE_DESCRIPTOR_SET: &[u8] =
        tonic::include_file_descriptor_set!("marcopolo_descriptor");
}

#[cfg(test)]
mod tests {
    use super::proto;
    use crate::world::SensorKind;

    #[test]
    fn the_kind_table_names_the_proto_values() {
        assert_eq!(SensorKind::Ugv.spec().proto, proto::SensorKind::Ugv as i32);
        assert_eq!(SensorKind::Uav.spec().proto, proto::SensorKind::Uav as i32);
    }
}
