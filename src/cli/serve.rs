//! `marcopolo serve` (the gRPC service) and `marcopolo snapshot` (a scenario
//! as a binary `WorldSnapshot`).

use super::BackendArg;
use anyhow::Context;
use marcopolo::service::{
    serve_secured, snapshot_of, GameLimits, Limits, Security, ServerTls, ServiceConfig, TlsError,
    Tokens,
};
use prost::Message;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `marcopolo serve`.
#[derive(Debug, clap::Args)]
pub struct ServeArgs {
    /// Address to listen on (port 0 picks a free one; the chosen address is printed).
    #[arg(long, default_value = "127.0.0.1:50051")]
    pub addr: std::net::SocketAddr,
    /// Field backend.
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: BackendArg,
    /// Largest request or response, MiB (a 1024² field set for 64 sensors needs 256).
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub max_message_mib: u32,
    /// Most grid cells a snapshot may ask for.
    #[arg(long, default_value_t = 1 << 20)]
    pub max_cells: u64,
    /// Most sensors in a snapshot.
    #[arg(long, default_value_t = 256)]
    pub max_sensors: usize,
    /// Most tracks in a snapshot.
    #[arg(long, default_value_t = 64)]
    pub max_tracks: usize,
    /// Most lines (coverage.n_theta × coverage.n_rho) in a snapshot.
    #[arg(long, default_value_t = 1 << 22)]
    pub max_lines: u64,
    /// Largest memory budget (grid.max_memory_mib) a snapshot may give itself, MiB.
    #[arg(long, default_value_t = marcopolo::world::DEFAULT_MAX_MEMORY_MIB)]
    pub max_memory_mib: u64,
    /// Requests computing at once; others wait (keeps the GPU queue bounded).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub max_concurrent: u32,
    /// Longest time any request may take, queueing included (seconds); a
    /// client's shorter deadline still wins. Default: only the client's.
    #[arg(long, value_name = "SECONDS", value_parser = positive_seconds)]
    pub request_timeout: Option<f64>,
    /// Serve Prometheus metrics (`GET /metrics`, plain HTTP) on this address
    /// (port 0 picks a free one; the chosen address is printed). Default: none.
    #[arg(long, value_name = "ADDR")]
    pub metrics_addr: Option<std::net::SocketAddr>,
    /// Serve TLS with this certificate chain (PEM); needs --tls-key.
    #[arg(long, value_name = "FILE", requires = "tls_key")]
    pub tls_cert: Option<PathBuf>,
    /// The private key (PEM) of --tls-cert.
    #[arg(long, value_name = "FILE", requires = "tls_cert")]
    pub tls_key: Option<PathBuf>,
    /// Require client certificates signed by this CA (PEM): mutual TLS.
    #[arg(long, value_name = "FILE", requires = "tls_cert")]
    pub tls_client_ca: Option<PathBuf>,
    /// Require `authorization: Bearer <token>` on every call but health's,
    /// with a token from this file (one a line; blank lines and # comments
    /// ignored). SIGHUP re-reads it.
    #[arg(long, value_name = "FILE")]
    pub auth_token_file: Option<PathBuf>,
    /// Most games the GameService holds at once; CreateGame beyond is
    /// RESOURCE_EXHAUSTED until one is closed.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub max_games: u32,
    /// Close a held game after this long without a call (seconds).
    #[arg(long, value_name = "SECONDS", default_value_t = 600.0, value_parser = positive_seconds)]
    pub game_idle_timeout: f64,
    /// Stop when standard input closes (reaches its end): a parent that gives
    /// the server a pipe as stdin stops it by exiting, however it exits
    /// (Python's `marcopolo.local_server()` does).
    #[arg(long)]
    pub stop_when_stdin_closes: bool,
}

fn positive_seconds(text: &str) -> Result<f64, String> {
    let s: f64 = text
        .parse()
        .map_err(|_| format!("{text:?} is not a number of seconds"))?;
    if s.is_finite() && s > 0.0 && s <= 86_400.0 {
        Ok(s)
    } else {
        Err(format!("{text} must be > 0 and at most 86400 (one day)"))
    }
}

/// Arguments of `marcopolo snapshot`.
#[derive(Debug, clap::Args)]
pub struct SnapshotArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Output: the binary protobuf `marcopolo.v1.WorldSnapshot`.
    #[arg(long, value_name = "FILE.binpb")]
    pub out: PathBuf,
}

pub fn run_serve(args: ServeArgs) -> anyhow::Result<ExitCode> {
    let config = ServiceConfig {
        backend: args.backend.choice(),
        limits: Limits {
            max_cells: args.max_cells,
            max_sensors: args.max_sensors,
            max_tracks: args.max_tracks,
            max_lines: args.max_lines,
            max_memory_mib: args.max_memory_mib,
        },
        max_message_bytes: (args.max_message_mib as usize) << 20,
        max_concurrent: args.max_concurrent as usize,
        request_timeout: args.request_timeout.map(std::time::Duration::from_secs_f64),
        games: GameLimits {
            max_games: args.max_games as usize,
            idle_timeout: std::time::Duration::from_secs_f64(args.game_idle_timeout),
        },
    };
    let security = Security {
        tls: server_tls(&args)?,
        tokens: args
            .auth_token_file
            .as_deref()
            .map(|path| Tokens::from_file(path).context("--auth-token-file"))
            .transpose()?,
    };
    if let Some(tokens) = &security.tokens {
        tracing::info!(tokens = tokens.len(), "bearer tokens loaded");
    }
    if !args.addr.ip().is_loopback() && security.tls.is_none() {
        tracing::warn!(
            addr = %args.addr,
            "listening beyond loopback without TLS: requests{} travel in plaintext; \
             see --tls-cert and --tls-key",
            if security.tokens.is_some() { " and their tokens" } else { "" }
        );
    }
    let runtime = tokio::runtime::Runtime::new()?;
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(args.addr)
            .await
            .with_context(|| format!("cannot listen on {}", args.addr))?;
        let metrics = match args.metrics_addr {
            Some(addr) => Some(
                tokio::net::TcpListener::bind(addr)
                    .await
                    .with_context(|| format!("--metrics-addr {addr}: cannot listen"))?,
            ),
            None => None,
        };
        // The handlers exist before the address is printed: a signal sent
        // as soon as a script has read it must not find the default action
        // (which for SIGTERM and SIGHUP ends the process uncleanly).
        use tokio::signal::unix::{signal, SignalKind};
        let mut term = signal(SignalKind::terminate()).context("SIGTERM handler")?;
        let mut interrupt = signal(SignalKind::interrupt()).context("SIGINT handler")?;
        let hangup = signal(SignalKind::hangup()).context("SIGHUP handler")?;
        let reload = security.tokens.clone().zip(args.auth_token_file.clone());
        tokio::spawn(reload_on_hangup(hangup, reload));
        // Scripts and tests read these lines to find the ports.
        eprintln!("listening on {}", listener.local_addr()?);
        if let Some(m) = &metrics {
            eprintln!("metrics on {}", m.local_addr()?);
        }
        let stdin_closed = stdin_closes(args.stop_when_stdin_closes);
        let shutdown = async move {
            tokio::select! {
                _ = interrupt.recv() => {}
                _ = term.recv() => {}
                _ = stdin_closed => {}
            }
        };
        serve_secured(listener, metrics, config, security, shutdown)
            .await
            .map_err(|e| anyhow::anyhow!("server failed: {e}"))
    })?;
    eprintln!("stopped");
    Ok(ExitCode::SUCCESS)
}

/// Resolves once standard input reaches its end, when `watch` is set (else
/// never). The read runs on a thread of its own, not tokio's blocking pool:
/// a runtime waits for its blocking reads at shutdown, and this one would
/// never return while the pipe stays open.
fn stdin_closes(watch: bool) -> impl std::future::Future<Output = ()> {
    let on_close = watch.then(|| {
        let (closed, on_close) = tokio::sync::oneshot::channel::<()>();
        std::thread::spawn(move || {
            let _ = std::io::copy(&mut std::io::stdin().lock(), &mut std::io::sink());
            let _ = closed.send(());
        });
        on_close
    });
    async move {
        match on_close {
            Some(on_close) => {
                let _ = on_close.await;
            }
            None => std::future::pending().await,
        }
    }
}

/// The TLS files of `serve`, read and checked (before the server says it
/// listens, so that a script never sees it ready and then gone); a file
/// that cannot be read or used is an error naming its flag.
fn server_tls(args: &ServeArgs) -> anyhow::Result<Option<ServerTls>> {
    let (Some(cert), Some(key)) = (&args.tls_cert, &args.tls_key) else {
        return Ok(None);
    };
    let tls = ServerTls {
        cert_pem: read_pem("--tls-cert", cert)?,
        key_pem: read_pem("--tls-key", key)?,
        client_ca_pem: args
            .tls_client_ca
            .as_deref()
            .map(|ca| read_pem("--tls-client-ca", ca))
            .transpose()?,
    };
    let shown = |flag: &str, path: &Path| format!("{flag} {}", path.display());
    tls.check().map_err(|e| {
        let at_fault = match &e {
            TlsError::Certificate(_) => shown("--tls-cert", cert),
            TlsError::Key(_) => shown("--tls-key", key),
            TlsError::Mismatch(_) => format!(
                "{} (with {})",
                shown("--tls-key", key),
                shown("--tls-cert", cert)
            ),
            TlsError::ClientCa(_) => match &args.tls_client_ca {
                Some(ca) => shown("--tls-client-ca", ca),
                None => "--tls-client-ca".to_string(),
            },
            _ => "--tls-cert / --tls-key".to_string(),
        };
        anyhow::anyhow!("{at_fault}: {e}")
    })?;
    Ok(Some(tls))
}

/// A PEM file given by `flag`: readable, and PEM at all.
pub(crate) fn read_pem(flag: &str, path: &Path) -> anyhow::Result<Vec<u8>> {
    let pem = std::fs::read(path).with_context(|| format!("{flag} {}", path.display()))?;
    if !pem.windows(11).any(|w| w == b"-----BEGIN ") {
        anyhow::bail!(
            "{flag} {}: not a PEM file (no -----BEGIN line)",
            path.display()
        );
    }
    Ok(pem)
}

/// Re-reads the token file on each SIGHUP; a failed read keeps the old
/// tokens. Logs the count, never a token. Without a token file there is
/// nothing to reload, and SIGHUP (which a supervisor may send to every
/// process it runs) is logged rather than left to its default action,
/// which would end the server.
async fn reload_on_hangup(
    mut hangup: tokio::signal::unix::Signal,
    reload: Option<(Tokens, PathBuf)>,
) {
    while hangup.recv().await.is_some() {
        let Some((tokens, path)) = &reload else {
            tracing::info!("SIGHUP: nothing to reload (no --auth-token-file)");
            continue;
        };
        // A blocking read, off the threads that serve calls (the file may
        // sit on a slow or network file system).
        let (fresh, file) = (tokens.clone(), path.clone());
        let read = tokio::task::spawn_blocking(move || fresh.reload(&file)).await;
        match read {
            Ok(Ok(n)) => tracing::info!(tokens = n, "SIGHUP: bearer tokens reloaded"),
            Ok(Err(e)) => tracing::error!(
                error = %e,
                kept = tokens.len(),
                "SIGHUP: cannot reload the bearer tokens; keeping the old ones"
            ),
            Err(e) => tracing::error!(
                error = %e,
                kept = tokens.len(),
                "SIGHUP: the reload failed; keeping the old tokens"
            ),
        }
    }
}

pub fn run_snapshot(args: SnapshotArgs) -> anyhow::Result<ExitCode> {
    let scenario = crate::cli::load_scenario(&args.scenario)?;
    let snapshot = snapshot_of(&scenario, &scenario.world, 0.0);
    std::fs::write(&args.out, snapshot.encode_to_vec())
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    crate::cli::outputs::wrote(&args.out);
    Ok(ExitCode::SUCCESS)
}
