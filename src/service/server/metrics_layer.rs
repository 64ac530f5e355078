//! The one place every RPC is booked: a tower layer in front of all the
//! services, keyed by the gRPC path (`/marcopolo.v1.FieldService/Deploy`
//! books as `Deploy`). It counts each call's code, its time to the answer,
//! and the encoded size of its request and reply messages (the gRPC
//! frames' payloads, as `prost::Message::encoded_len` counts them), so a
//! handler books nothing itself and a new RPC is booked without a line of
//! its own. A refusal before a handler (a missing token) is booked with its
//! code like any answer; health and reflection are not booked.
//!
//! A call is booked once: when its answer carries its status in the
//! headers (every refusal), when the reply's trailers pass, or, if neither
//! happens (the client went away, the deadline passed), as CANCELLED, which
//! is what tonic answers then.

use super::metrics::Metrics;
use http_body::{Body as HttpBody, Frame, SizeHint};
use hyper::body::Bytes;
use std::future::Future;
use std::pin::Pin;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::{Duration, Instant};
use tonic::body::Body;
use tonic::codegen::http;
use tonic::codegen::Service;
use tonic::Code;

/// Books every call to a marcopolo service in `metrics`.
#[derive(Clone)]
pub(crate) struct MetricsLayer {
    metrics: Arc<Metrics>,
}

impl MetricsLayer {
    pub(crate) fn new(metrics: Arc<Metrics>) -> MetricsLayer {
        MetricsLayer { metrics }
    }
}

impl<S> tower_layer::Layer<S> for MetricsLayer {
    type Service = Booked<S>;

    fn layer(&self, inner: S) -> Booked<S> {
        Booked {
            inner,
            metrics: self.metrics.clone(),
        }
    }
}

/// [`MetricsLayer`]'s service.
#[derive(Clone)]
pub(crate) struct Booked<S> {
    inner: S,
    metrics: Arc<Metrics>,
}

impl<S> Service<http::Request<Body>> for Booked<S>
where
    S: Service<http::Request<Body>, Response = http::Response<Body>>,
    S::Future: Send + 'static,
    S::Error: Send + 'static,
{
    type Response = http::Response<Body>;
    type Error = S::Error;
    type Future = Pin<Box<dyn Future<Output = Result<Self::Response, S::Error>> + Send>>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), S::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, request: http::Request<Body>) -> Self::Future {
        let Some(method) = self.metrics.method_of(request.uri().path()) else {
            return Box::pin(self.inner.call(request));
        };
        let request_bytes = Arc::new(AtomicU64::new(0));
        let (parts, body) = request.into_parts();
        let counted = Counted {
            inner: body,
            frames: Frames::default(),
            total: request_bytes.clone(),
            on_trailers: None,
        };
        let request = http::Request::from_parts(parts, Body::new(counted));
        let mut pending = Pending {
            metrics: self.metrics.clone(),
            method,
            started: Instant::now(),
            answered: None,
            request_bytes,
            booked: false,
        };
        let answer = self.inner.call(request);
        Box::pin(async move {
            let response = answer.await?;
            pending.answered = Some(pending.started.elapsed());
            // A refusal carries its status in the headers, with no message.
            if let Some(code) = status_of(response.headers()) {
                pending.book(code, 0);
                return Ok(response);
            }
            let (parts, body) = response.into_parts();
            let counted = Counted {
                inner: body,
                frames: Frames::default(),
                total: Arc::new(AtomicU64::new(0)),
                on_trailers: Some(pending),
            };
            Ok(http::Response::from_parts(parts, Body::new(counted)))
        })
    }
}

/// A call not yet booked; dropped unbooked, it books as CANCELLED.
struct Pending {
    metrics: Arc<Metrics>,
    method: &'static str,
    started: Instant,
    /// The time to the answer, once the answer's headers were made.
    answered: Option<Duration>,
    request_bytes: Arc<AtomicU64>,
    booked: bool,
}

impl Pending {
    fn book(&mut self, code: Code, response_bytes: u64) {
        if std::mem::replace(&mut self.booked, true) {
            return;
        }
        let seconds = self.answered.unwrap_or_else(|| self.started.elapsed());
        let request_bytes = self.request_bytes.load(Ordering::Relaxed);
        (self.metrics).book(self.method, code, seconds, request_bytes, response_bytes);
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        self.book(Code::Cancelled, 0);
    }
}

/// The status a set of headers or trailers carries, if any.
fn status_of(headers: &http::HeaderMap) -> Option<Code> {
    let value = headers
        .get("grpc-status")?
        .to_str()
        .ok()?
        .parse::<i32>()
        .ok()?;
    Some(Code::from(value))
}

/// The gRPC message payloads in a stream of bytes: each message is a
/// 5-byte prefix (a compression flag and a big-endian length) and that
/// many bytes.
#[derive(Default)]
struct Frames {
    prefix: [u8; 5],
    have: usize,
    remaining: u64,
}

impl Frames {
    /// Reads `data`; returns the payload bytes of the messages it starts.
    fn feed(&mut self, mut data: &[u8]) -> u64 {
        let mut started = 0;
        while !data.is_empty() {
            if self.remaining > 0 {
                let skip = (self.remaining.min(data.len() as u64)) as usize;
                self.remaining -= skip as u64;
                data = &data[skip..];
                continue;
            }
            let take = (5 - self.have).min(data.len());
            self.prefix[self.have..self.have + take].copy_from_slice(&data[..take]);
            self.have += take;
            data = &data[take..];
            if self.have == 5 {
                let length = u32::from_be_bytes(self.prefix[1..5].try_into().expect("4 bytes"));
                self.remaining = length as u64;
                started += length as u64;
                self.have = 0;
            }
        }
        started
    }
}

/// A body whose message payload bytes are counted into `total`; a reply's
/// body also books its call when the trailers pass (`on_trailers`).
struct Counted {
    inner: Body,
    frames: Frames,
    total: Arc<AtomicU64>,
    on_trailers: Option<Pending>,
}

impl HttpBody for Counted {
    type Data = Bytes;
    type Error = tonic::Status;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, Self::Error>>> {
        let this = &mut *self;
        let polled = Pin::new(&mut this.inner).poll_frame(cx);
        if let Poll::Ready(Some(Ok(frame))) = &polled {
            if let Some(data) = frame.data_ref() {
                this.total
                    .fetch_add(this.frames.feed(data), Ordering::Relaxed);
            }
            if let Some(trailers) = frame.trailers_ref() {
                if let Some(mut pending) = this.on_trailers.take() {
                    let code = status_of(trailers).unwrap_or(Code::Unknown);
                    pending.book(code, this.total.load(Ordering::Relaxed));
                }
            }
        }
        polled
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        self.inner.size_hint()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn payloads_are_counted_across_chunks_and_prefixes_split_anywhere() {
        let message = |n: usize| {
            let mut m = vec![0u8];
            m.extend((n as u32).to_be_bytes());
            m.extend(std::iter::repeat_n(7u8, n));
            m
        };
        let stream: Vec<u8> = [message(3), message(0), message(300)].concat();
        for split in [1, 2, 5, 7, 64, stream.len()] {
            let mut frames = Frames::default();
            let total: u64 = stream.chunks(split).map(|c| frames.feed(c)).sum();
            assert_eq!(total, 303, "chunks of {split}");
        }
    }
}
