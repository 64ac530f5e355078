//! The flags by which `sim`, `batch` and `bench load` reach marcopolo
//! servers (`--server URL[,URL…]`, `--server-ca`, `--client-cert`,
//! `--client-key`, `--token-file`), checked together and read into the
//! library's [`RemoteOptions`].

use super::serve::read_pem;
use anyhow::{bail, Context};
use marcopolo::service::{first_token, ClientTls, RemoteOptions};
use std::path::PathBuf;

/// How to reach the servers.
#[derive(Debug, Clone, clap::Args)]
pub struct ServerArgs {
    /// Marcopolo servers to ask instead of computing in this process: one
    /// URL or several, comma-separated (http:// or https://). sim and batch
    /// spread their calls round robin and retry a call whose server went
    /// away on another.
    // `sim` and `batch` refuse it beside --backend (their own flag says so).
    #[arg(long, value_name = "URL[,URL…]")]
    pub server: Option<String>,
    /// The CA (PEM) that signed the https:// servers' certificates.
    #[arg(long, value_name = "FILE", requires = "server")]
    pub server_ca: Option<PathBuf>,
    /// This client's certificate (PEM), for servers that require one
    /// (mutual TLS); needs --client-key.
    #[arg(
        long,
        value_name = "FILE",
        requires = "client_key",
        requires = "server"
    )]
    pub client_cert: Option<PathBuf>,
    /// The private key (PEM) of --client-cert.
    #[arg(
        long,
        value_name = "FILE",
        requires = "client_cert",
        requires = "server"
    )]
    pub client_key: Option<PathBuf>,
    /// Send the bearer token in this file (its first line that is neither
    /// blank nor a # comment) with every call.
    #[arg(long, value_name = "FILE", requires = "server")]
    pub token_file: Option<PathBuf>,
}

impl ServerArgs {
    /// The servers and how to reach them, or `None` without `--server`;
    /// a bad combination is an error naming the flag.
    pub fn options(&self) -> anyhow::Result<Option<RemoteOptions>> {
        let Some(list) = &self.server else {
            return Ok(None);
        };
        let servers: Vec<String> = list.split(',').map(|s| s.trim().to_string()).collect();
        for url in &servers {
            if url.is_empty() {
                bail!("--server {list:?}: an empty address in the list");
            }
            if !(url.starts_with("http://") || url.starts_with("https://")) {
                bail!("--server {url:?}: expected http://HOST:PORT or https://HOST:PORT");
            }
        }
        let any_https = servers.iter().any(|u| u.starts_with("https://"));
        if !any_https {
            for (flag, given) in [
                ("--server-ca", self.server_ca.is_some()),
                ("--client-cert", self.client_cert.is_some()),
            ] {
                if given {
                    bail!("{flag} is for https:// servers, and every --server URL is http://");
                }
            }
        }
        let tls = match &self.server_ca {
            Some(ca) => Some(ClientTls {
                ca_pem: read_pem("--server-ca", ca)?,
                identity: match (&self.client_cert, &self.client_key) {
                    (Some(cert), Some(key)) => Some((
                        read_pem("--client-cert", cert)?,
                        read_pem("--client-key", key)?,
                    )),
                    _ => None,
                },
            }),
            None if any_https => {
                bail!("--server: https:// needs --server-ca FILE, the CA that signed the server's certificate")
            }
            None => None,
        };
        let token = self
            .token_file
            .as_deref()
            .map(|path| first_token(path).context("--token-file"))
            .transpose()?;
        if token.is_some() {
            for url in servers.iter().filter(|u| plaintext_beyond_loopback(u)) {
                tracing::warn!(
                    server = %url,
                    "--token-file with a plaintext http:// server beyond loopback: \
                     the token travels readable by anyone on the path; use https://"
                );
            }
        }
        Ok(Some(RemoteOptions {
            servers,
            tls,
            token,
        }))
    }
}

/// Whether `url` is `http://` to a host that is not this machine's
/// loopback (`localhost`, 127.0.0.0/8, `::1`).
fn plaintext_beyond_loopback(url: &str) -> bool {
    let Some(rest) = url.strip_prefix("http://") else {
        return false;
    };
    let authority = rest.split('/').next().unwrap_or_default();
    let host = match authority.strip_prefix('[') {
        // [v6]:port
        Some(v6) => v6.split(']').next().unwrap_or_default(),
        None => authority.rsplit_once(':').map_or(authority, |(h, _)| h),
    };
    let loopback = host.eq_ignore_ascii_case("localhost")
        || host
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback());
    !loopback
}
