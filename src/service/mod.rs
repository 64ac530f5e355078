//! The gRPC boundary (package `marcopolo.v1`, `proto/marcopolo/v1/`): world
//! snapshots in, fields, A* paths and deployments out, for clients in any
//! language; and [`RemotePlanner`], a [`Planner`](crate::plan::Planner) (not
//! a field backend) that asks such a server: what `sim --server` runs on.
//!
//! `convert` turns snapshots into validated scenarios, `snapshot` scenarios
//! into snapshots, `limits` holds the caps on a request; `server`
//! implements the service; `metrics` keeps its Prometheus books; `tls`
//! and `auth` make it safe off loopback (certificates, bearer tokens);
//! [`serve`] runs it with health, reflection and graceful shutdown,
//! [`serve_with_metrics`] with the metrics on a second listener too, and
//! [`serve_secured`] with TLS and tokens as well.

mod associate;
mod auth;
mod client;
mod convert;
mod field_encoding;
mod field_message;
mod games;
mod grid_cache;
mod limits;
mod linger;
mod metrics;
mod planning;
mod remote;
mod server;
mod servers;
mod snapshot;
mod status;
mod tls;

pub use associate::MAX_ASSOCIATION_DETECTIONS;
pub use auth::{first_token, TokenError, Tokens};
pub use client::{Bearer, Client, RemoteOptions};
pub use convert::{scenario_from_snapshot, SnapshotError};
pub use games::{GameLimits, GameServer, MAX_GAME_STEPS};
pub use limits::Limits;
pub use remote::RemotePlanner;
pub use server::{FieldServer, ServiceConfig};
pub use snapshot::snapshot_of;
pub use tls::{ClientTls, ServerTls, TlsError};

/// The generated messages and service stubs.
#[allow(missing_docs, clippy::all)]
pub mod proto {
    tonic::include_proto!("marcopolo.v1");

    /// Coded by hand for speed (`build.rs` maps the proto type to it).
    pub use super::field_message::Field;

    /// The encoded descriptor set, for reflection.
    pub const FILE_DESCRIPTOR_SET: &[u8] =
        tonic::include_file_descriptor_set!("marcopolo_descriptor");
}

use proto::field_service_server::FieldServiceServer;
use proto::game_service_server::GameServiceServer;
use std::future::Future;

/// Serves on `listener` until `shutdown` completes: health turns NOT_SERVING
/// first, then new requests are refused while in-flight ones finish.
pub async fn serve(
    listener: tokio::net::TcpListener,
    config: ServiceConfig,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    serve_with_metrics(listener, None, config, shutdown).await
}

/// [`serve`], and Prometheus text on `GET /metrics` over plain HTTP on
/// `metrics` when given. The metrics stay up while in-flight requests
/// drain, and stop with the server.
pub async fn serve_with_metrics(
    listener: tokio::net::TcpListener,
    metrics: Option<tokio::net::TcpListener>,
    config: ServiceConfig,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    serve_secured(listener, metrics, config, Security::default(), shutdown).await
}

/// What guards the service: TLS on the listener, bearer tokens on every
/// call but health's. The default, neither, is for loopback.
#[derive(Debug, Clone, Default)]
pub struct Security {
    /// Serve TLS (and require client certificates if it has a client CA).
    pub tls: Option<ServerTls>,
    /// Require one of these tokens (`authorization: Bearer …`).
    pub tokens: Option<Tokens>,
}

/// [`serve_with_metrics`] behind `security`. A token refusal is counted in
/// the metrics like any other refusal. The metrics endpoint itself is
/// plain HTTP without tokens: bind it to a private address.
pub async fn serve_secured(
    listener: tokio::net::TcpListener,
    metrics: Option<tokio::net::TcpListener>,
    config: ServiceConfig,
    security: Security,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let max = config.max_message_bytes;
    let timeout = config.request_timeout;
    let (game_limits, snapshot_limits) = (config.games, config.limits);
    let server = FieldServer::new(config)?;
    let games = GameServer::new(game_limits, snapshot_limits, max, server.metrics());
    // Aborted when this function returns, whichever way.
    let _reaper = AbortOnDrop(tokio::spawn(games.reaper()));
    let auth = auth::AuthLayer {
        tokens: security.tokens,
        metrics: server.metrics(),
    };
    // Aborted when this function returns, whichever way.
    let _metrics_task = metrics.map(|listener| {
        AbortOnDrop(tokio::spawn(metrics::serve_metrics(
            listener,
            server.metrics(),
        )))
    });
    let service = FieldServiceServer::new(server)
        .max_decoding_message_size(max)
        .max_encoding_message_size(max);
    let games = GameServiceServer::new(games)
        .max_decoding_message_size(max)
        .max_encoding_message_size(max);
    let (health_reporter, health) = tonic_health::server::health_reporter();
    health_reporter
        .set_serving::<FieldServiceServer<FieldServer>>()
        .await;
    let reflection_v1 = tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(proto::FILE_DESCRIPTOR_SET)
        .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
        .build_v1()?;
    let reflection_v1alpha = tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(proto::FILE_DESCRIPTOR_SET)
        .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
        .build_v1alpha()?;
    let reporter = health_reporter.clone();
    let signal = async move {
        shutdown.await;
        reporter
            .set_not_serving::<FieldServiceServer<FieldServer>>()
            .await;
        tracing::info!("shutting down: NOT_SERVING, finishing in-flight requests");
    };
    // Field sets are megabytes: wide HTTP/2 windows and no Nagle delay keep a
    // reply from crawling through 64 KiB flow-control steps.
    let incoming = tonic::transport::server::TcpIncoming::from(listener).with_nodelay(Some(true));
    // Closing connections linger until the client has read everything.
    let incoming = tokio_stream::StreamExt::map(incoming, |accepted| {
        accepted.map(linger::LingeringClose::new)
    });
    let mut builder = tonic::transport::Server::builder();
    if let Some(tls) = &security.tls {
        tls.check()?;
        builder = builder
            .tls_config(tls.config())
            .map_err(|e| format!("TLS certificate or key: {}", error_chain(&e)))?;
    }
    if let Some(limit) = timeout {
        // Combined with each request's grpc-timeout: the earlier wins.
        builder = builder.timeout(limit);
    }
    builder
        .initial_stream_window_size(Some(8 << 20))
        .initial_connection_window_size(Some(16 << 20))
        .layer(auth)
        .add_service(health)
        .add_service(reflection_v1)
        .add_service(reflection_v1alpha)
        .add_service(service)
        .add_service(games)
        .serve_with_incoming_shutdown(incoming, signal)
        .await?;
    Ok(())
}

/// An error and its causes, `a: b: c` (tonic's transport errors say
/// little at the top).
pub(crate) fn error_chain(e: &(dyn std::error::Error + 'static)) -> String {
    with_causes(e.to_string(), e.source())
}

/// `text`, then each reason in the chain from `source` that it does not
/// already say (hyper repeats some reasons one level down): what
/// [`error_chain`] and the client's report of a failed call share.
pub(crate) fn with_causes(
    mut text: String,
    mut source: Option<&(dyn std::error::Error + 'static)>,
) -> String {
    while let Some(s) = source {
        let reason = s.to_string();
        if !text.contains(&reason) {
            text.push_str(": ");
            text.push_str(&reason);
        }
        source = s.source();
    }
    text
}

/// Aborts a task when dropped.
struct AbortOnDrop(tokio::task::JoinHandle<()>);

impl Drop for AbortOnDrop {
    fn drop(&mut self) {
        self.0.abort();
    }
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
