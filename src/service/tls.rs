//! TLS for the service, through tonic's rustls support (the `ring`
//! provider): the server's certificate and key, optionally a CA whose
//! client certificates it requires (mutual TLS), and the client's side of
//! the same, a CA to trust and optionally its own certificate.
//!
//! Everything is PEM text already read; reading the files, and naming the
//! flag when one cannot be read, is the CLI's job. This is not token
//! checking (`auth.rs`).

use tonic::transport::{Certificate, ClientTlsConfig, Identity, ServerTlsConfig};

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
        let config =
            ServerTlsConfig::new().identity(Identity::from_pem(&self.cert_pem, &self.key_pem));
        match &self.client_ca_pem {
            Some(ca) => config.client_ca_root(Certificate::from_pem(ca)),
            None => config,
        }
    }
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
