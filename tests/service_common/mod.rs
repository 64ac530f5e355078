//! What the service tests share: the bundled scenario as a snapshot, a
//! full `ComputeFields` request, and an in-process server on a free
//! loopback port (with its metrics on another, if asked); `secure.rs` the
//! certificates and the server behind TLS and tokens, `serve.rs` the
//! `serve` binary as a child process.
#![allow(dead_code)]

pub mod secure;
pub mod serve;

use marcopolo::service::proto::field_service_client::FieldServiceClient;
use marcopolo::service::proto::{ComputeFieldsRequest, WorldSnapshot};
use marcopolo::service::{serve_with_metrics, snapshot_of, ServiceConfig};
use marcopolo::world::Scenario;
use tonic::transport::Channel;

/// The bundled scenario file.
pub const FIGURE2: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/figure2.toml");

/// The bundled scenario.
pub fn figure2() -> Scenario {
    Scenario::load(std::path::Path::new(FIGURE2)).unwrap()
}

/// The bundled scenario as a snapshot at t = 0.
pub fn good() -> WorldSnapshot {
    let s = figure2();
    snapshot_of(&s, &s.world, 0.0)
}

/// `ComputeFields` for `snapshot`, every optional field asked for.
pub fn request(snapshot: WorldSnapshot) -> ComputeFieldsRequest {
    ComputeFieldsRequest {
        snapshot: Some(snapshot),
        gain: true,
        p_r: true,
        observation: true,
        ctarget: true,
    }
}

/// A server in this process and a client connected to it.
pub struct TestServer {
    pub client: FieldServiceClient<Channel>,
    pub addr: std::net::SocketAddr,
    /// Where `GET /metrics` answers, for a server from [`start_with_metrics`].
    pub metrics_addr: Option<std::net::SocketAddr>,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<()>,
}

/// Starts a server with `config` (inside a tokio runtime).
pub async fn start(config: ServiceConfig) -> TestServer {
    start_on(config, false).await
}

/// [`start`], with the metrics served on another free loopback port.
pub async fn start_with_metrics(config: ServiceConfig) -> TestServer {
    start_on(config, true).await
}

async fn start_on(config: ServiceConfig, with_metrics: bool) -> TestServer {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let metrics = match with_metrics {
        true => Some(tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap()),
        false => None,
    };
    let metrics_addr = metrics.as_ref().map(|m| m.local_addr().unwrap());
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let task = tokio::spawn(async move {
        serve_with_metrics(listener, metrics, config, async {
            let _ = stopped.await;
        })
        .await
        .unwrap();
    });
    let client = loop {
        if let Ok(c) = FieldServiceClient::connect(format!("http://{addr}")).await {
            break c.max_decoding_message_size(usize::MAX);
        }
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    };
    TestServer {
        client,
        addr,
        metrics_addr,
        stop: Some(stop),
        task,
    }
}

impl TestServer {
    /// A new channel to the server, for the other services on it.
    pub async fn channel(&self) -> Channel {
        Channel::from_shared(format!("http://{}", self.addr))
            .unwrap()
            .connect()
            .await
            .unwrap()
    }

    /// Shuts the server down and waits for it.
    pub async fn stop(mut self) {
        let _ = self.stop.take().unwrap().send(());
        self.task.await.unwrap();
    }
}
