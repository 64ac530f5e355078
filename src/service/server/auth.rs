//! Bearer tokens (`serve --auth-token-file`): the set of accepted tokens,
//! re-readable while the server runs, and the tower layer that refuses a
//! call without one of them.
//!
//! Every call needs `authorization: Bearer <token>` except the health
//! service (`grpc.health.v1`), which stays open so that load balancers and
//! Kubernetes probes need no secret. Reflection is guarded like the RPCs:
//! the schema is no secret (it is in the repository), but an open
//! reflection service tells a scanner what runs here.
//!
//! This is not TLS (`tls.rs`): a token over plaintext can be read off the
//! wire, so the two go together off loopback. Tokens are never logged.

use std::path::Path;
use std::pin::Pin;
use std::sync::{Arc, RwLock};
use std::task::{Context, Poll};
use subtle::ConstantTimeEq;
use tonic::body::Body;
use tonic::codegen::http;
use tonic::codegen::Service;
use tonic::Status;

/// What is wrong with a token file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TokenError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The file holds no token (only blank lines and comments).
    #[error("{path}: no token in it (one token a line; blank lines and # comments are ignored)")]
    Empty {
        /// The file.
        path: String,
    },
    /// A line is not a token an HTTP header can carry.
    #[error("{path}, line {line}: a token is printable ASCII without spaces")]
    Malformed {
        /// The file.
        path: String,
        /// The line, from 1.
        line: usize,
    },
}

/// The accepted tokens, shared by the server's connections; [`Tokens::reload`]
/// swaps them for a file's current contents.
#[derive(Clone)]
pub struct Tokens {
    set: Arc<RwLock<Arc<Vec<Vec<u8>>>>>,
}

impl std::fmt::Debug for Tokens {
    // Never the tokens themselves.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Tokens({} accepted)", self.len())
    }
}

impl Tokens {
    /// The tokens of `path`: one a line, blank lines and `#` comments
    /// ignored; none at all is an error.
    pub fn from_file(path: &Path) -> Result<Tokens, TokenError> {
        Ok(Tokens {
            set: Arc::new(RwLock::new(Arc::new(read_tokens(path)?))),
        })
    }

    /// Replaces the set with `path`'s tokens and says how many there are
    /// now; on an error the old set stays.
    pub fn reload(&self, path: &Path) -> Result<usize, TokenError> {
        let fresh = Arc::new(read_tokens(path)?);
        let n = fresh.len();
        *self.set.write().unwrap_or_else(|p| p.into_inner()) = fresh;
        Ok(n)
    }

    /// How many tokens are accepted.
    pub fn len(&self) -> usize {
        self.current().len()
    }

    /// Whether no token is accepted (never, for a set made by
    /// [`Tokens::from_file`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn current(&self) -> Arc<Vec<Vec<u8>>> {
        self.set.read().unwrap_or_else(|p| p.into_inner()).clone()
    }

    /// Whether `presented` is one of the tokens. It is compared with every
    /// token in constant time, without stopping at a match, so the time
    /// says nothing about which bytes or which token matched (only, as
    /// with any such comparison, about lengths).
    pub fn accepts(&self, presented: &[u8]) -> bool {
        let mut any = subtle::Choice::from(0);
        for token in self.current().iter() {
            any |= token.as_slice().ct_eq(presented);
        }
        any.into()
    }
}

fn read_tokens(path: &Path) -> Result<Vec<Vec<u8>>, TokenError> {
    let shown = || path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| TokenError::Read {
        path: shown(),
        source,
    })?;
    let mut tokens = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if !line.bytes().all(|b| b.is_ascii_graphic()) {
            return Err(TokenError::Malformed {
                path: shown(),
                line: i + 1,
            });
        }
        tokens.push(line.as_bytes().to_vec());
    }
    if tokens.is_empty() {
        return Err(TokenError::Empty { path: shown() });
    }
    Ok(tokens)
}

/// The first token of a client's token file (the first non-empty,
/// non-comment line), checked like the server's.
pub fn first_token(path: &Path) -> Result<String, TokenError> {
    let first = read_tokens(path)?.swap_remove(0);
    Ok(String::from_utf8(first).expect("checked to be ASCII"))
}

/// The tower layer that checks tokens in front of every service but
/// health; without tokens it lets everything through.
#[derive(Clone)]
pub(crate) struct AuthLayer {
    pub(crate) tokens: Option<Tokens>,
}

impl<S> tower_layer::Layer<S> for AuthLayer {
    type Service = Auth<S>;

    fn layer(&self, inner: S) -> Auth<S> {
        Auth {
            inner,
            layer: self.clone(),
        }
    }
}

/// [`AuthLayer`]'s service.
#[derive(Clone)]
pub(crate) struct Auth<S> {
    inner: S,
    layer: AuthLayer,
}

/// The health service's path prefix: open to all.
const HEALTH: &str = "/grpc.health.v1.Health/";

impl<S, B> Service<http::Request<B>> for Auth<S>
where
    S: Service<http::Request<B>, Response = http::Response<Body>>,
    S::Future: Send + 'static,
    S::Error: Send + 'static,
{
    type Response = http::Response<Body>;
    type Error = S::Error;
    type Future =
        Pin<Box<dyn std::future::Future<Output = Result<Self::Response, S::Error>> + Send>>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), S::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, request: http::Request<B>) -> Self::Future {
        match refusal(&self.layer, &request) {
            None => Box::pin(self.inner.call(request)),
            Some(status) => {
                let path = request.uri().path();
                // Debug, not info: anyone who can connect can make these,
                // and a scanner must not be able to flood the log. The
                // metrics layer in front counts the marcopolo services'
                // refusals.
                tracing::debug!(path, "refused: {}", status.message());
                Box::pin(std::future::ready(Ok(status.into_http())))
            }
        }
    }
}

/// Why `request` may not pass, if it may not.
fn refusal<B>(layer: &AuthLayer, request: &http::Request<B>) -> Option<Status> {
    let tokens = layer.tokens.as_ref()?;
    if request.uri().path().starts_with(HEALTH) {
        return None;
    }
    let Some(header) = request.headers().get(http::header::AUTHORIZATION) else {
        return Some(Status::unauthenticated(
            "missing `authorization: Bearer <token>` metadata",
        ));
    };
    // The scheme's name is case-insensitive (RFC 7235).
    let presented = header
        .as_bytes()
        .split_at_checked(7)
        .filter(|(scheme, _)| scheme.eq_ignore_ascii_case(b"bearer "))
        .map(|(_, token)| token.trim_ascii());
    match presented {
        Some(token) if tokens.accepts(token) => None,
        Some(_) => Some(Status::unauthenticated("the bearer token is not accepted")),
        None => Some(Status::unauthenticated(
            "the authorization metadata is not `Bearer <token>`",
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(text: &str) -> tempfile::NamedTempFile {
        let f = tempfile::NamedTempFile::new().expect("a temporary file");
        std::fs::write(f.path(), text).expect("written");
        f
    }

    #[test]
    fn comments_and_blank_lines_are_not_tokens() {
        let f = file("# the fleet\n\n  alpha-1 \nbeta.2\n#gamma\n");
        let tokens = Tokens::from_file(f.path()).unwrap();
        assert_eq!(tokens.len(), 2);
        assert!(tokens.accepts(b"alpha-1"));
        assert!(tokens.accepts(b"beta.2"));
        assert!(!tokens.accepts(b"#gamma"));
        assert!(!tokens.accepts(b"alpha-"));
        assert!(!tokens.accepts(b""));
        assert_eq!(first_token(f.path()).unwrap(), "alpha-1");
    }

    #[test]
    fn an_empty_or_malformed_file_is_refused_and_a_failed_reload_keeps_the_old_set() {
        let empty = file("# nothing\n\n");
        assert!(matches!(
            Tokens::from_file(empty.path()),
            Err(TokenError::Empty { .. })
        ));
        let spaced = file("good\nno spaces allowed\n");
        match Tokens::from_file(spaced.path()) {
            Err(TokenError::Malformed { line, .. }) => assert_eq!(line, 2),
            other => panic!("expected a malformed line, got {other:?}"),
        }
        let f = file("old\n");
        let tokens = Tokens::from_file(f.path()).unwrap();
        assert!(tokens.reload(empty.path()).is_err());
        assert!(tokens.accepts(b"old"));
        std::fs::write(f.path(), "new\nnewer\n").unwrap();
        assert_eq!(tokens.reload(f.path()).unwrap(), 2);
        assert!(!tokens.accepts(b"old"));
        assert!(tokens.accepts(b"newer"));
    }

    #[test]
    fn the_debug_form_shows_no_token() {
        let f = file("s3cret-value\n");
        let shown = format!("{:?}", Tokens::from_file(f.path()).unwrap());
        assert!(!shown.contains("s3cret"), "{shown}");
    }
}
