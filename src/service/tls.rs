//! TLS for the service, through tonic's rustls support (the `ring`
//! provider): the server's certificate and key, optionally a CA whose
//! client certificates it requires (mutual TLS), and the client's side of
//! the same, a CA to trust and optionally its own certificate.
//!
//! Everything is PEM text already read; reading the files, and naming the
//! flag when one cannot be read, is the CLI's job. This is not token
//! checking (`auth.rs`).

use rustls_pki_types::pem::PemObject;
use rustls_pki_types::{CertificateDer, PrivateKeyDer};
use std::time::Duration;
use tonic::transport::{Certificate, ClientTlsConfig, Identity, ServerTlsConfig};

/// How long a client may take over its handshake: without a limit, a
/// client that opens connections and says nothing holds each one open.
const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(10);

/// What is wrong with a [`ServerTls`], by the file at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TlsError {
    /// The certificate chain holds no certificate, or one that cannot be
    /// parsed.
    #[error("the certificate chain: {0}")]
    Certificate(String),
    /// The private key cannot be parsed.
    #[error("the private key: {0}")]
    Key(String),
    /// The key and the certificate do not go together (or rustls refuses
    /// the pair for another reason).
    #[error("the key does not fit the certificate: {0}")]
    Mismatch(String),
    /// The client CA holds no certificate usable as a trust anchor.
    #[error("the client CA: {0}")]
    ClientCa(String),
}

/// The server's TLS: `serve --tls-cert --tls-key [--tls-client-ca]`.
#[derive(Clone)]
pub struct ServerTls {
    /// The certificate chain, PEM, leaf first.
    pub cert_pem: Vec<u8>,
    /// The certificate's private key, PEM.
    pub key_pem: Vec<u8>,
    /// With this CA (PEM), every client must present a certificate it signed.
    pub client_ca_pem: Option<Vec<u8>>,
}

impl std::fmt::Debug for ServerTls {
    // No key material in logs.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ServerTls")
            .field("mutual", &self.client_ca_pem.is_some())
            .finish_non_exhaustive()
    }
}

impl ServerTls {
    pub(crate) fn config(&self) -> ServerTlsConfig {
        let config = ServerTlsConfig::new()
            .identity(Identity::from_pem(&self.cert_pem, &self.key_pem))
            .timeout(HANDSHAKE_TIMEOUT);
        match &self.client_ca_pem {
            Some(ca) => config.client_ca_root(Certificate::from_pem(ca)),
            None => config,
        }
    }

    /// Builds the TLS configuration as serving would, so that bad PEM or a
    /// key that does not fit is found before the server says it listens;
    /// the error says which file is at fault.
    pub fn check(&self) -> Result<(), TlsError> {
        certificates(&self.cert_pem).map_err(TlsError::Certificate)?;
        PrivateKeyDer::from_pem_slice(&self.key_pem).map_err(|e| TlsError::Key(e.to_string()))?;
        let build = |config: ServerTlsConfig| {
            tonic::transport::Server::builder()
                .tls_config(config)
                .map(drop)
                .map_err(|e| {
                    // tonic calls every such error a "transport error";
                    // its causes say what is wrong.
                    let chain = crate::service::error_text::error_chain(&e);
                    chain
                        .strip_prefix("transport error: ")
                        .unwrap_or(&chain)
                        .to_string()
                })
        };
        // The pair alone first, so that a refusal is the pair's.
        let pair = ServerTls {
            client_ca_pem: None,
            ..self.clone()
        };
        build(pair.config()).map_err(TlsError::Mismatch)?;
        if let Some(ca) = &self.client_ca_pem {
            certificates(ca).map_err(TlsError::ClientCa)?;
            build(self.config()).map_err(TlsError::ClientCa)?;
        }
        Ok(())
    }
}

/// The certificates of `pem`: at least one, each parsed.
fn certificates(pem: &[u8]) -> Result<Vec<CertificateDer<'static>>, String> {
    let certs = CertificateDer::pem_slice_iter(pem)
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    if certs.is_empty() {
        return Err("no CERTIFICATE in it".into());
    }
    Ok(certs)
}

/// A client's TLS: `--server-ca [--client-cert --client-key]`.
#[derive(Clone)]
pub struct ClientTls {
    /// The CA (PEM) that signed the servers' certificates.
    pub ca_pem: Vec<u8>,
    /// The client's certificate and key (PEM), for servers that require one.
    pub identity: Option<(Vec<u8>, Vec<u8>)>,
}

impl std::fmt::Debug for ClientTls {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClientTls")
            .field("client_certificate", &self.identity.is_some())
            .finish_non_exhaustive()
    }
}

impl ClientTls {
    /// The config for a server whose certificate names the URL's host (tonic
    /// takes the name to check from the URL).
    pub(crate) fn config(&self) -> ClientTlsConfig {
        let config = ClientTlsConfig::new().ca_certificate(Certificate::from_pem(&self.ca_pem));
        match &self.identity {
            Some((cert, key)) => config.identity(Identity::from_pem(cert, key)),
            None => config,
        }
    }
}
