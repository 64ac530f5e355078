//! [`Servers`]: connections to one or more marcopolo servers, with round
//! robin and retries, which [`RemotePlanner`](crate::service::RemotePlanner) plans
//! through; how to reach each server is `client.rs`.
//!
//! Calls go round robin over the servers. A call that fails because a
//! server is not there (the clients' one retry policy, `retry.rs`) is tried
//! again on the next server, after the policy's backoff, as many times as
//! it allows; the failed server is skipped for a while, then tried again
//! (a restarted replica gets calls back). Every other code
//! (`INVALID_ARGUMENT`, `RESOURCE_EXHAUSTED`, `UNAUTHENTICATED`, …) is the
//! answer and is not retried. Retrying is safe because the service keeps
//! no state between calls.
//!
//! (tonic's balanced channel is not used: a server that went away stays in
//! its rotation and fails the calls picked for it, with no way for the
//! caller to steer the retry elsewhere.)

use super::options::{remote_error, Client, RemoteOptions};
use super::retry::POLICY;
use crate::plan::PlanError;
use std::time::{Duration, Instant};
use tonic::{Code, Status};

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
        // Whether every failure so far made no connection at all.
        let mut nothing_there = true;
        for address in &options.servers {
            let endpoint = options.endpoint(address)?;
            let (channel, down_until) = match runtime.block_on(endpoint.connect()) {
                Ok(channel) => (channel, None),
                Err(e) => {
                    nothing_there &= never_connected(&e);
                    failures.push((address.as_str(), e));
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
            return Err(connect_error(&all, &failures, nothing_there));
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
        let mut backoff = POLICY.initial_backoff;
        let attempts = POLICY.max_attempts.max(1);
        for attempt in 1..=attempts {
            let i = self.pick();
            let server = &mut self.servers[i];
            match self.runtime.block_on(call(&mut server.client)) {
                Ok(reply) => {
                    server.down_until = None;
                    return Ok(reply.into_inner());
                }
                Err(status) if attempt < attempts && POLICY.server_went_away(&status) => {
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
                    backoff = POLICY.next_backoff(backoff);
                }
                // A server that went away for good: nothing answers there now.
                Err(status)
                    if status.code() == Code::Unavailable
                        && std::error::Error::source(&status).is_some_and(never_connected) =>
                {
                    return Err(PlanError::NoServer {
                        servers: server.address.clone(),
                        reason: root_cause(&status),
                    })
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

/// The error of connecting to no server at all: [`PlanError::NoServer`]
/// when no connection was made to any (`nothing_there`), else each
/// server's failure (a TLS handshake refused, ...) as UNAVAILABLE.
fn connect_error(
    all: &str,
    failures: &[(&str, tonic::transport::Error)],
    nothing_there: bool,
) -> PlanError {
    if nothing_there {
        let reason = match failures {
            [(_, e)] => root_cause(e),
            _ => failures
                .iter()
                .map(|(address, e)| format!("{address}: {}", root_cause(e)))
                .collect::<Vec<_>>()
                .join("; "),
        };
        return PlanError::NoServer {
            servers: all.to_string(),
            reason,
        };
    }
    let each = failures
        .iter()
        .map(|(address, e)| format!("{address}: {}", crate::service::error_text::error_chain(e)))
        .collect::<Vec<_>>();
    let message = format!("cannot connect: {}", each.join("; "));
    remote_error(all, Code::Unavailable, message)
}

/// Whether `error` says that no connection was made at all: the TCP
/// connect failed (refused, unreachable, timed out) or the host name did
/// not resolve. A refused TLS handshake or a broken HTTP/2 preface is not
/// that: something listens there.
fn never_connected(error: &(dyn std::error::Error + 'static)) -> bool {
    use std::io::ErrorKind::{
        AddrNotAvailable, ConnectionRefused, HostUnreachable, NetworkUnreachable, TimedOut,
    };
    let mut next = Some(error);
    while let Some(e) = next {
        if let Some(io) = e.downcast_ref::<std::io::Error>() {
            let kind = io.kind();
            if matches!(
                kind,
                ConnectionRefused
                    | HostUnreachable
                    | NetworkUnreachable
                    | AddrNotAvailable
                    | TimedOut
            ) {
                return true;
            }
        }
        // hyper-util's connector error, which it does not export: its
        // message is what it failed at (a failed lookup's io::Error has
        // no kind of its own).
        if matches!(e.to_string().as_str(), "tcp connect error" | "dns error") {
            return true;
        }
        next = e.source();
    }
    false
}

/// The last reason in `error`'s chain ("Connection refused (os error 111)").
fn root_cause(error: &(dyn std::error::Error + 'static)) -> String {
    let mut last = error;
    while let Some(next) = last.source() {
        last = next;
    }
    last.to_string()
}

/// The status's message, and the reasons of its source after it (tonic's
/// own message is often just "transport error").
fn describe(status: &Status) -> String {
    crate::service::error_text::with_causes(
        status.message().to_string(),
        std::error::Error::source(status),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failure_made_on_this_side_names_its_cause() {
        // What tonic's decoder makes of a reply body that broke off: the
        // error as the source of an UNKNOWN status.
        let broken = std::io::Error::new(std::io::ErrorKind::ConnectionReset, "reset by peer");
        let status = Status::from_error(Box::new(broken));
        assert_eq!(status.code(), Code::Unknown);
        assert!(POLICY.server_went_away(&status));
        assert_eq!(describe(&status), "reset by peer");
    }

    /// A server that vanished without a reset: its port takes connections
    /// (the kernel completes them) and nothing ever answers. The call
    /// picked for it ends by keepalive as UNAVAILABLE and goes to the
    /// other server, whose answer (INVALID_ARGUMENT for an empty request)
    /// shows it got there.
    #[test]
    fn a_silent_server_is_found_by_keepalive_and_the_call_goes_elsewhere() {
        let silent = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let runtime = tokio::runtime::Runtime::new().unwrap();
        let listener = runtime
            .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
            .unwrap();
        let addr = listener.local_addr().unwrap();
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let served = runtime.spawn(crate::service::serve(
            listener,
            crate::service::ServiceConfig::default(),
            async {
                let _ = stopped.await;
            },
        ));
        let options = RemoteOptions {
            servers: vec![
                format!("http://{}", silent.local_addr().unwrap()),
                format!("http://{addr}"),
            ],
            ..RemoteOptions::default()
        };
        let mut servers = Servers::connect(&options).unwrap();
        // On a thread of its own, so that a hang fails the test instead of
        // stalling it: the bound is far above keepalive's 15 s.
        let (done, result) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let request = crate::service::proto::ComputeFieldsRequest::default();
            let _ = done.send(servers.call(async |c| c.compute_fields(request.clone()).await));
        });
        let got = result
            .recv_timeout(Duration::from_secs(120))
            .expect("the call to a silent server hung");
        match got {
            Err(PlanError::Remote { server, code, .. }) => {
                assert_eq!(server, options.servers[1]);
                assert_eq!(code, "InvalidArgument");
            }
            Err(other) => panic!("expected the other server's answer, got {other}"),
            Ok(_) => panic!("an empty request was answered"),
        }
        let _ = stop.send(());
        runtime.block_on(served).unwrap().unwrap();
    }
}
