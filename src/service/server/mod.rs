//! The server side: the `FieldService` ([`FieldServer`], `field_service.rs`,
//! with its answers in `compute.rs`, `planning.rs` and `associate.rs`), the
//! `GameService` ([`GameServer`], `games/`), and what runs around them — the
//! Prometheus books and endpoint (`metrics.rs`), the one tower layer that
//! books every RPC (`metrics_layer.rs`), bearer tokens (`auth.rs`), the grids of recent maps
//! (`grid_cache.rs`), polite connection close (`linger.rs`) — and [`serve`],
//! which runs it all with health, reflection and graceful shutdown.

mod associate;
mod auth;
mod compute;
mod field_service;
mod games;
mod grid_cache;
mod linger;
mod metrics;
mod metrics_layer;
mod planning;

pub use associate::MAX_ASSOCIATION_DETECTIONS;
pub use auth::{first_token, TokenError, Tokens};
pub use field_service::{FieldServer, ServiceConfig};
pub use games::{GameLimits, GameServer, MAX_GAME_STEPS};

use crate::service::error_text::error_chain;
use crate::service::proto;
use crate::service::proto::field_service_server::FieldServiceServer;
use crate::service::proto::game_service_server::GameServiceServer;
use crate::service::ServerTls;
use std::future::Future;

/// What a server run may fail with.
type ServeError = Box<dyn std::error::Error + Send + Sync>;

/// Serves on `listener` until `shutdown` completes: health turns NOT_SERVING
/// first, then new requests are refused while in-flight ones finish.
pub async fn serve(
    listener: tokio::net::TcpListener,
    config: ServiceConfig,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> Result<(), ServeError> {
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
) -> Result<(), ServeError> {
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
) -> Result<(), ServeError> {
    let max = config.max_message_bytes;
    let timeout = config.request_timeout;
    let (game_limits, snapshot_limits) = (config.games, config.limits);
    let server = FieldServer::new(config)?;
    let books = server.metrics();
    let games = GameServer::new(game_limits, snapshot_limits, max);
    // Both aborted when this function returns, whichever way.
    let _reaper = AbortOnDrop(tokio::spawn(games.reaper()));
    let _metrics_task = metrics.map(|listener| {
        AbortOnDrop(tokio::spawn(metrics::serve_metrics(
            listener,
            books.clone(),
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
    let (reflection_v1, reflection_v1alpha) = reflection()?;
    let signal = async move {
        shutdown.await;
        health_reporter
            .set_not_serving::<FieldServiceServer<FieldServer>>()
            .await;
        tracing::info!("shutting down: NOT_SERVING, finishing in-flight requests");
    };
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
    // The metrics outside the token check: every call is booked, a token
    // refusal included.
    let auth = auth::AuthLayer {
        tokens: security.tokens,
    };
    let layers = tower_layer::Stack::new(auth, metrics_layer::MetricsLayer::new(books));
    builder
        .initial_stream_window_size(Some(8 << 20))
        .initial_connection_window_size(Some(16 << 20))
        .layer(layers)
        .add_service(health)
        .add_service(reflection_v1)
        .add_service(reflection_v1alpha)
        .add_service(service)
        .add_service(games)
        .serve_with_incoming_shutdown(incoming(listener), signal)
        .await?;
    Ok(())
}

/// The reflection services, v1 and v1alpha, over this crate's and health's
/// descriptors.
fn reflection() -> Result<
    (
        tonic_reflection::server::v1::ServerReflectionServer<
            impl tonic_reflection::server::v1::ServerReflection,
        >,
        tonic_reflection::server::v1alpha::ServerReflectionServer<
            impl tonic_reflection::server::v1alpha::ServerReflection,
        >,
    ),
    ServeError,
> {
    let builder = || {
        tonic_reflection::server::Builder::configure()
            .register_encoded_file_descriptor_set(proto::FILE_DESCRIPTOR_SET)
            .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
    };
    Ok((builder().build_v1()?, builder().build_v1alpha()?))
}

/// The listener's connections: no Nagle delay (field sets are megabytes,
/// and wide HTTP/2 windows keep a reply from crawling through 64 KiB
/// flow-control steps), and closes that linger until the client has read
/// everything.
fn incoming(
    listener: tokio::net::TcpListener,
) -> impl tokio_stream::Stream<Item = std::io::Result<linger::LingeringClose>> {
    let incoming = tonic::transport::server::TcpIncoming::from(listener).with_nodelay(Some(true));
    tokio_stream::StreamExt::map(incoming, |accepted| {
        accepted.map(linger::LingeringClose::new)
    })
}

/// Aborts a task when dropped.
struct AbortOnDrop(tokio::task::JoinHandle<()>);

impl Drop for AbortOnDrop {
    fn drop(&mut self) {
        self.0.abort();
    }
}
