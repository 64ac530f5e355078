//! How a client reaches one or more marcopolo servers: the addresses, TLS
//! and the bearer token ([`RemoteOptions`]), and [`Servers`], the
//! connections to them with round robin and retries, which
//! [`RemotePlanner`](super::RemotePlanner) plans through.
//!
//! Calls go round robin over the servers. A call that fails because a
//! server is not there (`UNAVAILABLE`, or a transport failure this side
//! saw as `UNKNOWN`/`INTERNAL`) is tried again on the next server, after a
//! short backoff, a bounded number of times; the failed server is skipped
//! for a while, then tried again (a restarted replica gets calls back).
//! Every other code (`INVALID_ARGUMENT`, `RESOURCE_EXHAUSTED`,
//! `UNAUTHENTICATED`, …) is the answer and is not retried. Retrying is
//! safe because the service keeps no state between calls.
//!
//! (tonic's balanced channel is not used: a server that went away stays in
//! its rotation and fails the calls picked for it, with no way for the
//! caller to steer the retry elsewhere.)

use super::proto::field_service_client::FieldServiceClient;
use super::tls::ClientTls;
use crate::plan::PlanError;
use std::time::{Duration, Instant};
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
            .connect_timeout(Duration::from_secs(10))
            .initial_stream_window_size(Some(8 << 20))
            .initial_connection_window_size(Some(16 << 20));
        if endpoint.uri().scheme_str() == Some("https") {
            let tls = self.tls.as_ref().ok_or_else(|| {
                failed("https needs a CA to trust (--server-ca FILE)".to_string())
            })?;
            endpoint = endpoint
                .tls_config(tls.config())
                .map_err(|e| failed(format!("TLS: {}", super::error_chain(&e))))?;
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

fn remote_error(server: &str, code: Code, message: String) -> PlanError {
    PlanError::Remote {
        server: server.to_string(),
        code: format!("{code:?}"),
        message,
    }
}

/// Tries per call, on as many servers.
const ATTEMPTS: usize = 5;
/// The wait before the second try; it doubles each try after.
const FIRST_BACKOFF: Duration = Duration::from_millis(50);
/// How long a server that failed is passed over.
const PASS_OVER: Duration = Duration::from_secs(2);

/// One server.
struct Server {
    address: String,
    client: Client,
    /// Passed over until then, after a failure.
    down_until: Option<Instant>,
}

/// Connections to every server, on a runtime of their own; calls block.
pub(crate) struct Servers {
    runtime: tokio::runtime::Runtime,
    servers: Vec<Server>,
    next: usize,
}

impl Servers {
    /// Connects to each server. With several, one that cannot be reached
    /// now is connected lazily and passed over at first; none reachable is
    /// an error. A single server must be reachable.
    pub(crate) fn connect(options: &RemoteOptions) -> Result<Servers, PlanError> {
        let all = options.servers.join(",");
        if options.servers.is_empty() {
            return Err(remote_error(
                &all,
                Code::InvalidArgument,
                "no server".into(),
            ));
        }
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| remote_error(&all, Code::Internal, format!("tokio runtime: {e}")))?;
        let mut servers = Vec::new();
        let mut failures = Vec::new();
        for address in &options.servers {
            let endpoint = options.endpoint(address)?;
            let (channel, down_until) = match runtime.block_on(endpoint.connect()) {
                Ok(channel) => (channel, None),
                Err(e) => {
                    failures.push(format!("{address}: {}", super::error_chain(&e)));
                    let _entered = runtime.enter();
                    (endpoint.connect_lazy(), Some(Instant::now() + PASS_OVER))
                }
            };
            servers.push(Server {
                address: address.clone(),
                client: options.client(channel)?,
                down_until,
            });
        }
        if failures.len() == servers.len() {
            let message = format!("cannot connect: {}", failures.join("; "));
            return Err(remote_error(&all, Code::Unavailable, message));
        }
        Ok(Servers {
            runtime,
            servers,
            next: 0,
        })
    }

    /// The next server in the rotation that is not passed over (or, if all
    /// are, simply the next).
    fn pick(&mut self) -> usize {
        let n = self.servers.len();
        let now = Instant::now();
        let up = (0..n)
            .map(|k| (self.next + k) % n)
            .find(|&i| self.servers[i].down_until.is_none_or(|t| t <= now));
        let i = up.unwrap_or(self.next % n);
        self.next = (i + 1) % n;
        i
    }

    /// Runs `call` to completion on the next server, and again elsewhere
    /// while it fails because a server is not there; an answer, or the
    /// last failure, naming the server and the status.
    pub(crate) fn call<T>(
        &mut self,
        call: impl AsyncFn(&mut Client) -> Result<tonic::Response<T>, Status>,
    ) -> Result<T, PlanError> {
        let mut backoff = FIRST_BACKOFF;
        for attempt in 1..=ATTEMPTS {
            let i = self.pick();
            let server = &mut self.servers[i];
            match self.runtime.block_on(call(&mut server.client)) {
                Ok(reply) => {
                    server.down_until = None;
                    return Ok(reply.into_inner());
                }
                Err(status) if attempt < ATTEMPTS && server_went_away(&status) => {
                    server.down_until = Some(Instant::now() + PASS_OVER);
                    tracing::warn!(
                        server = %server.address,
                        code = ?status.code(),
                        attempt,
                        "{}; trying again", describe(&status)
                    );
                    // Made inside the runtime: tokio's timer needs its context.
                    self.runtime
                        .block_on(async { tokio::time::sleep(backoff).await });
                    backoff *= 2;
                }
                Err(status) => {
                    return Err(remote_error(
                        &server.address,
                        status.code(),
                        describe(&status),
                    ))
                }
            }
        }
        unreachable!("the last attempt returns")
    }
}

/// Whether `status` says the server was not there rather than answering:
/// UNAVAILABLE, or UNKNOWN / INTERNAL / CANCELLED that this side made from
/// a transport error (the connection closed or broke; a status the server
/// sent has no such source).
fn server_went_away(status: &Status) -> bool {
    match status.code() {
        Code::Unavailable => true,
        Code::Unknown | Code::Internal | Code::Cancelled => from_transport(status),
        _ => false,
    }
}

fn from_transport(status: &Status) -> bool {
    let mut source = std::error::Error::source(status);
    while let Some(e) = source {
        if e.is::<tonic::transport::Error>() {
            return true;
        }
        source = e.source();
    }
    false
}

/// The status's message, and the transport's reasons after it (tonic's
/// own message is often just "transport error").
fn describe(status: &Status) -> String {
    let mut text = status.message().to_string();
    let mut source = std::error::Error::source(status);
    while let Some(e) = source {
        let reason = e.to_string();
        if !text.contains(&reason) {
            text = format!("{text}: {reason}");
        }
        source = e.source();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_absence_is_retried() {
        assert!(server_went_away(&Status::unavailable("gone")));
        assert!(!server_went_away(&Status::unknown("the server said so")));
        assert!(!server_went_away(&Status::invalid_argument(
            "goal: missing"
        )));
        assert!(!server_went_away(&Status::unauthenticated("no token")));
        // A status the server sent carries no transport error.
        assert!(!server_went_away(&Status::cancelled("the server gave up")));
    }

    #[test]
    fn the_debug_form_shows_no_token() {
        let options = RemoteOptions {
            token: Some("s3cret".into()),
            ..RemoteOptions::plain("http://127.0.0.1:1")
        };
        assert!(!format!("{options:?}").contains("s3cret"));
    }
}
