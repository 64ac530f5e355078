//! What the TLS and token tests share: certificates made on the spot (a CA,
//! a server certificate for localhost / 127.0.0.1 signed by it, a client CA
//! and a client certificate, an unrelated CA), PEM files of them, an
//! in-process server behind a [`Security`], and a bare TLS client that
//! reads why a server refused it.

use marcopolo::service::{serve_secured, Security, ServiceConfig};
use rcgen::{BasicConstraints, CertificateParams, CertifiedIssuer, IsCa, KeyPair};
use std::path::PathBuf;

/// A certificate and its key, PEM.
#[derive(Clone)]
pub struct Pem {
    pub cert: String,
    pub key: String,
}

/// Every certificate the tests need.
pub struct Pki {
    /// The CA that signed `server`.
    pub ca: String,
    /// For `localhost` and `127.0.0.1`.
    pub server: Pem,
    /// The CA that signed `client`.
    pub client_ca: String,
    pub client: Pem,
    /// A CA that signed nothing here.
    pub other_ca: String,
    /// A client certificate from `other_ca`.
    pub stranger: Pem,
}

fn new_ca(name: &str) -> CertifiedIssuer<'static, KeyPair> {
    let mut params = CertificateParams::new(Vec::<String>::new()).unwrap();
    params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    params
        .distinguished_name
        .push(rcgen::DnType::CommonName, name);
    CertifiedIssuer::self_signed(params, KeyPair::generate().unwrap()).unwrap()
}

fn leaf(names: &[&str], issuer: &CertifiedIssuer<'static, KeyPair>) -> Pem {
    let params =
        CertificateParams::new(names.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap();
    let key = KeyPair::generate().unwrap();
    let cert = params.signed_by(&key, issuer).unwrap();
    Pem {
        cert: cert.pem(),
        key: key.serialize_pem(),
    }
}

impl Pki {
    pub fn new() -> Pki {
        let ca = new_ca("marcopolo test CA");
        let client_ca = new_ca("marcopolo test client CA");
        let other = new_ca("someone else's CA");
        Pki {
            server: leaf(&["localhost", "127.0.0.1"], &ca),
            client: leaf(&["robot-7"], &client_ca),
            stranger: leaf(&["robot-7"], &other),
            ca: ca.pem(),
            client_ca: client_ca.pem(),
            other_ca: other.pem(),
        }
    }
}

/// Writes `text` to `dir/name` and gives its path.
pub fn write(dir: &std::path::Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The PEM files of a fresh [`Pki`] in `dir`.
pub struct Files {
    pub ca: String,
    pub cert: String,
    pub key: String,
    /// A key that is not `cert`'s (the client's).
    pub other_key: String,
}

pub fn files(dir: &std::path::Path) -> Files {
    let pki = Pki::new();
    let path = |name: &str, text: &str| write(dir, name, text).display().to_string();
    Files {
        ca: path("ca.pem", &pki.ca),
        cert: path("server.pem", &pki.server.cert),
        key: path("server.key", &pki.server.key),
        other_key: path("client.key", &pki.client.key),
    }
}

/// A server in this process behind `security`, on a free loopback port.
pub struct SecureServer {
    pub addr: std::net::SocketAddr,
    pub metrics_addr: std::net::SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<()>,
}

/// Starts a server (inside a tokio runtime) with its metrics on another
/// port; it is listening when this returns.
pub async fn start_secured(config: ServiceConfig, security: Security) -> SecureServer {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let metrics = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let metrics_addr = metrics.local_addr().unwrap();
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let task = tokio::spawn(async move {
        serve_secured(listener, Some(metrics), config, security, async {
            let _ = stopped.await;
        })
        .await
        .unwrap();
    });
    SecureServer {
        addr,
        metrics_addr,
        stop: Some(stop),
        task,
    }
}

impl SecureServer {
    /// Shuts the server down and waits for it.
    pub async fn stop(mut self) {
        let _ = self.stop.take().unwrap().send(());
        self.task.await.unwrap();
    }
}

/// `GET /metrics` at `addr`: the body.
pub fn scrape(addr: std::net::SocketAddr) -> String {
    use std::io::{Read, Write};
    let mut stream = std::net::TcpStream::connect(addr).unwrap();
    write!(
        stream,
        "GET /metrics HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut reply = String::new();
    stream.read_to_string(&mut reply).unwrap();
    reply
        .split_once("\r\n\r\n")
        .expect("an HTTP reply")
        .1
        .to_string()
}

/// The value of the sample line `name` (labels included, sorted) in `text`.
pub fn sample(text: &str, name: &str) -> Option<f64> {
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .find_map(|l| l.strip_prefix(name)?.strip_prefix(' ')?.parse().ok())
}

/// What a bare TLS client with `identity` reads from `addr` after its
/// handshake: the error, or what went wrong instead.
pub fn tls_refusal(addr: std::net::SocketAddr, ca: &str, identity: Option<&Pem>) -> String {
    use rustls::pki_types::pem::PemObject;
    use rustls::pki_types::{CertificateDer, PrivateKeyDer, ServerName};
    use std::io::Read;
    let certs = |pem: &str| {
        CertificateDer::pem_slice_iter(pem.as_bytes())
            .collect::<Result<Vec<_>, _>>()
            .unwrap()
    };
    let mut roots = rustls::RootCertStore::empty();
    roots.add_parsable_certificates(certs(ca));
    // The provider tonic's `tls-ring` uses; deprecated for its lack of
    // post-quantum key exchange, which is beside the point here.
    #[allow(deprecated)]
    let provider = std::sync::Arc::new(rustls::crypto::ring::default_provider());
    let builder = rustls::ClientConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .unwrap()
        .with_root_certificates(roots);
    let mut config = match identity {
        Some(p) => builder
            .with_client_auth_cert(
                certs(&p.cert),
                PrivateKeyDer::from_pem_slice(p.key.as_bytes()).unwrap(),
            )
            .unwrap(),
        None => builder.with_no_client_auth(),
    };
    config.alpn_protocols = vec![b"h2".to_vec()];
    let name = ServerName::try_from("localhost").unwrap();
    let connection = rustls::ClientConnection::new(config.into(), name).unwrap();
    let tcp = std::net::TcpStream::connect(addr).unwrap();
    // A server that accepted would wait for more: bounded, and said so.
    tcp.set_read_timeout(Some(std::time::Duration::from_secs(20)))
        .unwrap();
    // Only read, sending nothing after the handshake: the server then
    // closes with nothing of ours unread, so its alert is not lost to a
    // reset.
    let mut tls = rustls::StreamOwned::new(connection, tcp);
    let mut buf = [0u8; 4096];
    loop {
        match tls.read(&mut buf) {
            Ok(0) => return "closed without an alert".into(),
            Ok(_) => continue,
            Err(e) => return e.to_string(),
        }
    }
}
