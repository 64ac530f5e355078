//! A server-side TCP stream that closes politely ("lingering close"): on
//! shutdown it sends FIN, then reads and discards whatever the client still
//! sends until the client closes too, or [`LINGER`] passes.
//!
//! Why: HTTP/2 clients keep sending WINDOW_UPDATE frames while they read a
//! large reply. If the server closes its socket while such frames are unread
//! or still arriving, Linux answers with RST, and the client loses the tail
//! of a reply the server had fully written. Without this, a `ComputeFields`
//! reply in flight at SIGTERM was cut off in about one run in four.
//!
//! It is not a timeout on requests; it only governs the last moments of a
//! connection that is already closing.

use std::future::Future;
use std::io;
use std::pin::Pin;
use std::task::{ready, Context, Poll};
use std::time::Duration;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::TcpStream;
use tonic::transport::server::{Connected, TcpConnectInfo};

/// The longest a closing connection waits for its client to close.
pub const LINGER: Duration = Duration::from_secs(5);

/// A [`TcpStream`] whose `poll_shutdown` lingers (see the module docs).
pub struct LingeringClose {
    inner: TcpStream,
    /// Set once FIN is sent: when to stop waiting for the client.
    closing: Option<Pin<Box<tokio::time::Sleep>>>,
}

impl LingeringClose {
    /// Wraps an accepted connection.
    pub fn new(inner: TcpStream) -> LingeringClose {
        LingeringClose {
            inner,
            closing: None,
        }
    }
}

impl Connected for LingeringClose {
    type ConnectInfo = TcpConnectInfo;

    fn connect_info(&self) -> TcpConnectInfo {
        self.inner.connect_info()
    }
}

impl AsyncRead for LingeringClose {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        Pin::new(&mut self.inner).poll_read(cx, buf)
    }
}

impl AsyncWrite for LingeringClose {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        Pin::new(&mut self.inner).poll_write(cx, buf)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        Pin::new(&mut self.inner).poll_write_vectored(cx, bufs)
    }

    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.inner).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        if self.closing.is_none() {
            ready!(Pin::new(&mut self.inner).poll_shutdown(cx))?;
            self.closing = Some(Box::pin(tokio::time::sleep(LINGER)));
        }
        let mut scratch = [0u8; 4096];
        loop {
            let mut buf = ReadBuf::new(&mut scratch);
            match Pin::new(&mut self.inner).poll_read(cx, &mut buf) {
                // The client closed (or the connection is gone): done.
                Poll::Ready(Ok(())) if buf.filled().is_empty() => return Poll::Ready(Ok(())),
                Poll::Ready(Err(_)) => return Poll::Ready(Ok(())),
                Poll::Ready(Ok(())) => continue,
                Poll::Pending => {
                    let timer = self.closing.as_mut().expect("set above");
                    ready!(timer.as_mut().poll(cx));
                    return Poll::Ready(Ok(()));
                }
            }
        }
    }
}
