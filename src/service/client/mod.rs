//! The client side: a client's servers, TLS and token ([`RemoteOptions`],
//! `options.rs`), the connections behind a remote planner with round robin
//! and retries (`servers.rs`) under the one retry policy both clients load
//! (`retry.rs`, from `proto/marcopolo/v1/service_config.json`), and [`RemotePlanner`], the
//! [`Planner`](crate::plan::Planner) that asks servers for fields, routes
//! and deployments (`remote.rs`).

mod options;
mod remote;
mod retry;
mod servers;

pub use options::{Bearer, Client, RemoteOptions};
pub use remote::RemotePlanner;
pub use retry::SERVICE_CONFIG;
