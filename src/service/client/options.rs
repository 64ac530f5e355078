//! How a client reaches marcopolo servers: the addresses, TLS and the
//! bearer token ([`RemoteOptions`]), the endpoint of each server, and the
//! client that sends the token. Spreading calls over several servers and
//! retrying them is `servers.rs`.

use crate::plan::PlanError;
use crate::service::proto::field_service_client::FieldServiceClient;
use crate::service::tls::ClientTls;
use std::time::Duration;
use tonic::metadata::{Ascii, MetadataValue};
use tonic::service::interceptor::InterceptedService;
use tonic::transport::{Channel, Endpoint};
use tonic::{Code, Status};

/// Where the servers are and how to talk to them.
#[derive(Clone, Default)]
pub struct RemoteOptions {
    /// Server URLs, `http://host:port` or `https://host:port`.
    pub servers: Vec<String>,
    /// TLS for the `https://` servers.
    pub tls: Option<ClientTls>,
    /// Sent as `authorization: Bearer <token>` with every call.
    pub token: Option<String>,
}

impl std::fmt::Debug for RemoteOptions {
    // Never the token.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RemoteOptions")
            .field("servers", &self.servers)
            .field("tls", &self.tls)
            .field("token", &self.token.as_ref().map(|_| "…"))
            .finish()
    }
}

/// How long a connection may take to open.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(3);
/// How often an open connection with calls in flight pings its server.
const KEEP_ALIVE_INTERVAL: Duration = Duration::from_secs(5);
/// How long an unanswered ping may wait before the connection is dropped.
const KEEP_ALIVE_TIMEOUT: Duration = Duration::from_secs(10);

/// A client of the field service that sends the bearer token.
pub type Client = FieldServiceClient<InterceptedService<Channel, Bearer>>;

/// Adds `authorization: Bearer <token>` to each call, when there is a token.
#[derive(Clone)]
pub struct Bearer(Option<MetadataValue<Ascii>>);

impl tonic::service::Interceptor for Bearer {
    fn call(&mut self, mut request: tonic::Request<()>) -> Result<tonic::Request<()>, Status> {
        if let Some(value) = &self.0 {
            request
                .metadata_mut()
                .insert("authorization", value.clone());
        }
        Ok(request)
    }
}

impl RemoteOptions {
    /// One plaintext server, no token.
    pub fn plain(address: &str) -> RemoteOptions {
        RemoteOptions {
            servers: vec![address.to_string()],
            ..RemoteOptions::default()
        }
    }

    /// The endpoint of `address`, with TLS if it is `https://`.
    pub fn endpoint(&self, address: &str) -> Result<Endpoint, PlanError> {
        let failed = |message: String| remote_error(address, Code::InvalidArgument, message);
        let mut endpoint = Channel::from_shared(address.to_string())
            .map_err(|e| failed(format!("not a server address: {e}")))?
            .tcp_nodelay(true)
            // Short: with several servers an unreachable one only delays the
            // call that is then retried elsewhere.
            .connect_timeout(CONNECT_TIMEOUT)
            // A server that vanished without a reset (power, network) would
            // otherwise hang its calls until the kernel gives up, which is
            // many minutes: an unanswered ping ends them as UNAVAILABLE,
            // which is retried. Pings go only while calls are open (the
            // default): an idle connection hangs nothing, and servers or
            // proxies that police pings (gRPC's `too_many_pings`) would
            // close one that pings while idle.
            .http2_keep_alive_interval(KEEP_ALIVE_INTERVAL)
            .keep_alive_timeout(KEEP_ALIVE_TIMEOUT)
            .initial_stream_window_size(Some(8 << 20))
            .initial_connection_window_size(Some(16 << 20));
        if endpoint.uri().scheme_str() == Some("https") {
            let tls = self.tls.as_ref().ok_or_else(|| {
                failed("https needs a CA to trust (--server-ca FILE)".to_string())
            })?;
            endpoint = endpoint.tls_config(tls.config()).map_err(|e| {
                failed(format!(
                    "TLS: {}",
                    crate::service::error_text::error_chain(&e)
                ))
            })?;
        }
        Ok(endpoint)
    }

    /// The interceptor that sends this token.
    pub fn bearer(&self) -> Result<Bearer, PlanError> {
        let Some(token) = &self.token else {
            return Ok(Bearer(None));
        };
        let value = format!("Bearer {token}").parse().map_err(|_| {
            let servers = self.servers.join(",");
            remote_error(
                &servers,
                Code::InvalidArgument,
                "the token is not printable ASCII".into(),
            )
        })?;
        Ok(Bearer(Some(value)))
    }

    /// A client over `channel` that sends the token.
    pub fn client(&self, channel: Channel) -> Result<Client, PlanError> {
        Ok(
            FieldServiceClient::with_interceptor(channel, self.bearer()?)
                .max_decoding_message_size(usize::MAX)
                .max_encoding_message_size(usize::MAX),
        )
    }
}

pub(super) fn remote_error(server: &str, code: Code, message: String) -> PlanError {
    PlanError::Remote {
        server: server.to_string(),
        code: format!("{code:?}"),
        message,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_debug_form_shows_no_token() {
        let options = RemoteOptions {
            token: Some("s3cret".into()),
            ..RemoteOptions::plain("http://127.0.0.1:1")
        };
        assert!(!format!("{options:?}").contains("s3cret"));
    }
}
