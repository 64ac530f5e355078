//! The service's Prometheus metrics and the plain-HTTP endpoint that serves
//! them (`serve --metrics-addr`, `GET /metrics`).
//!
//! Every server has its own [`Registry`], not the crate's global default, so
//! several servers in one process (the tests) keep their counts apart.
//!
//! | metric | labels | what |
//! |---|---|---|
//! | `marcopolo_requests_total` | method, code | answered requests, refusals (a missing or wrong token too) included |
//! | `marcopolo_request_seconds` | method | time to the answer, waiting included |
//! | `marcopolo_requests_in_flight` | | computations holding a slot |
//! | `marcopolo_requests_waiting` | | requests waiting for a slot |
//! | `marcopolo_cells_sensors_computed_total` | | cells × sensors of each field evaluation |
//! | `marcopolo_request_bytes_total` | method | encoded request messages |
//! | `marcopolo_response_bytes_total` | method | encoded reply messages |

use crate::fields::cancel::Cancel;
use crate::fields::{FieldBackend, FieldError, FieldProblem, FieldSet};
use http_body_util::Full;
use hyper::body::{Bytes, Incoming};
use hyper::{Method, Request, Response, StatusCode};
use prometheus::{
    HistogramOpts, HistogramVec, IntCounter, IntCounterVec, IntGauge, Opts, Registry, TextEncoder,
};
use std::sync::Arc;
use tonic::Code;

/// The marcopolo services' RPCs, read from the proto's descriptor set:
/// each path (`/marcopolo.v1.FieldService/Deploy`) and the method name its
/// books are labelled with. Every method's histogram and byte counters
/// exist (at 0) from the start: a rate over a series that appears late
/// misses its first step.
static METHODS: std::sync::LazyLock<Vec<(String, &'static str)>> = std::sync::LazyLock::new(|| {
    use prost::Message as _;
    let set = prost_types::FileDescriptorSet::decode(crate::service::proto::FILE_DESCRIPTOR_SET)
        .expect("the build's own descriptor set decodes");
    let mut methods = Vec::new();
    for file in set.file {
        let package = file.package.unwrap_or_default();
        for service in file.service {
            let service_name = service.name.unwrap_or_default();
            for method in service.method {
                let name = method.name.unwrap_or_default();
                let path = format!("/{package}.{service_name}/{name}");
                // Label values must outlive every registry: leaked once per
                // process, a few dozen bytes.
                methods.push((path, &*Box::leak(name.into_boxed_str())));
            }
        }
    }
    methods
});

/// Upper bounds of the latency buckets, seconds: a refusal takes
/// microseconds, a large field set on the CPU a minute.
const BUCKETS: [f64; 16] = [
    0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0, 60.0, 120.0,
];

/// One server's metrics.
pub(crate) struct Metrics {
    registry: Registry,
    requests: IntCounterVec,
    seconds: HistogramVec,
    in_flight: IntGauge,
    waiting: IntGauge,
    cells_sensors: IntCounter,
    request_bytes: IntCounterVec,
    response_bytes: IntCounterVec,
}

impl Metrics {
    pub(crate) fn new() -> Metrics {
        let registry = Registry::new();
        // The names and labels are constants and the registry is new, so
        // registration fails only on a programming error (a unit test runs it).
        fn register<M: prometheus::core::Collector + Clone + 'static>(r: &Registry, m: M) -> M {
            r.register(Box::new(m.clone()))
                .expect("metric names are valid and distinct");
            m
        }
        let counter_vec = |name: &str, help: &str, labels: &[&str]| {
            let vec = IntCounterVec::new(Opts::new(name, help), labels).expect("valid counter");
            register(&registry, vec)
        };
        let requests = counter_vec(
            "marcopolo_requests_total",
            "Requests answered, by method and gRPC status code (refusals included).",
            &["method", "code"],
        );
        let request_bytes = counter_vec(
            "marcopolo_request_bytes_total",
            "Encoded size of the request messages, bytes.",
            &["method"],
        );
        let response_bytes = counter_vec(
            "marcopolo_response_bytes_total",
            "Encoded size of the reply messages, bytes (0 for an error status).",
            &["method"],
        );
        let seconds = register(
            &registry,
            HistogramVec::new(
                HistogramOpts::new(
                    "marcopolo_request_seconds",
                    "Time from a request's arrival to its answer, waiting for a slot included.",
                )
                .buckets(BUCKETS.to_vec()),
                &["method"],
            )
            .expect("valid histogram"),
        );
        let gauge = |name: &str, help: &str| {
            register(&registry, IntGauge::new(name, help).expect("valid gauge"))
        };
        let in_flight = gauge(
            "marcopolo_requests_in_flight",
            "Computations holding one of the --max-concurrent slots.",
        );
        let waiting = gauge(
            "marcopolo_requests_waiting",
            "Requests waiting for a --max-concurrent slot.",
        );
        let cells_sensors = register(
            &registry,
            IntCounter::new(
                "marcopolo_cells_sensors_computed_total",
                "Grid cells times sensors of every completed field evaluation.",
            )
            .expect("valid counter"),
        );
        for &(_, m) in METHODS.iter() {
            seconds.with_label_values(&[m]);
            request_bytes.with_label_values(&[m]);
            response_bytes.with_label_values(&[m]);
        }
        Metrics {
            registry,
            requests,
            seconds,
            in_flight,
            waiting,
            cells_sensors,
            request_bytes,
            response_bytes,
        }
    }

    /// The method a request path books as: one of the marcopolo services'
    /// RPCs (never a name a client makes up, so a scanner cannot grow the
    /// label set).
    pub(crate) fn method_of(&self, path: &str) -> Option<&'static str> {
        METHODS.iter().find(|(p, _)| p == path).map(|&(_, m)| m)
    }

    /// Books one answered call: its code, its time to the answer, and the
    /// encoded sizes of its request and reply messages.
    pub(crate) fn book(
        &self,
        method: &'static str,
        code: Code,
        seconds: std::time::Duration,
        request_bytes: u64,
        response_bytes: u64,
    ) {
        self.requests
            .with_label_values(&[method, code_name(code)])
            .inc();
        self.seconds
            .with_label_values(&[method])
            .observe(seconds.as_secs_f64());
        self.request_bytes
            .with_label_values(&[method])
            .inc_by(request_bytes);
        self.response_bytes
            .with_label_values(&[method])
            .inc_by(response_bytes);
    }

    /// Counts a request waiting for a slot until the guard drops.
    pub(crate) fn waiting(&self) -> Held {
        Held::new(&self.waiting)
    }

    /// Counts a computation holding a slot until the guard drops.
    pub(crate) fn in_flight(&self) -> Held {
        Held::new(&self.in_flight)
    }

    /// The counter a [`Counted`] backend adds its evaluations to.
    pub(crate) fn cells_sensors(&self) -> IntCounter {
        self.cells_sensors.clone()
    }

    /// Everything, in the Prometheus text format.
    pub(crate) fn render(&self) -> String {
        TextEncoder::new()
            .encode_to_string(&self.registry.gather())
            .unwrap_or_else(|e| format!("# encoding failed: {e}\n"))
    }
}

/// A gauge raised while this lives; dropping it lowers the gauge again, so
/// a future dropped mid-wait or a panicking computation cannot leave it high.
pub(crate) struct Held(IntGauge);

impl Held {
    fn new(gauge: &IntGauge) -> Held {
        gauge.inc();
        Held(gauge.clone())
    }
}

impl Drop for Held {
    fn drop(&mut self) {
        self.0.dec();
    }
}

/// A backend that adds the cells × sensors of each completed evaluation to
/// a counter: wrapping the backend counts every RPC that evaluates fields
/// without each one having to remember.
pub(crate) struct Counted<'a> {
    pub(crate) inner: &'a mut dyn FieldBackend,
    pub(crate) cells_sensors: &'a IntCounter,
}

impl FieldBackend for Counted<'_> {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn compute_cancellable(
        &mut self,
        problem: &FieldProblem,
        cancel: &Cancel,
    ) -> Result<FieldSet, FieldError> {
        let fields = self.inner.compute_cancellable(problem, cancel)?;
        self.cells_sensors
            .inc_by((fields.nx * fields.ny * fields.n_sensors) as u64);
        Ok(fields)
    }
}

/// The code's name as the gRPC spec writes it (`OK`, `INVALID_ARGUMENT`):
/// what grpcurl, grpcio and dashboards show.
fn code_name(code: Code) -> &'static str {
    match code {
        Code::Ok => "OK",
        Code::Cancelled => "CANCELLED",
        Code::Unknown => "UNKNOWN",
        Code::InvalidArgument => "INVALID_ARGUMENT",
        Code::DeadlineExceeded => "DEADLINE_EXCEEDED",
        Code::NotFound => "NOT_FOUND",
        Code::AlreadyExists => "ALREADY_EXISTS",
        Code::PermissionDenied => "PERMISSION_DENIED",
        Code::ResourceExhausted => "RESOURCE_EXHAUSTED",
        Code::FailedPrecondition => "FAILED_PRECONDITION",
        Code::Aborted => "ABORTED",
        Code::OutOfRange => "OUT_OF_RANGE",
        Code::Unimplemented => "UNIMPLEMENTED",
        Code::Internal => "INTERNAL",
        Code::Unavailable => "UNAVAILABLE",
        Code::DataLoss => "DATA_LOSS",
        Code::Unauthenticated => "UNAUTHENTICATED",
    }
}

/// Serves `GET /metrics` on `listener` until the task is dropped or aborted.
pub(crate) async fn serve_metrics(listener: tokio::net::TcpListener, metrics: Arc<Metrics>) {
    loop {
        let stream = match listener.accept().await {
            Ok((stream, _)) => stream,
            Err(e) => {
                // Out of descriptors and the like pass; do not spin on them.
                tracing::warn!(error = %e, "metrics listener: accept failed");
                tokio::time::sleep(std::time::Duration::from_millis(100)).await;
                continue;
            }
        };
        let metrics = metrics.clone();
        tokio::spawn(async move {
            let service = hyper::service::service_fn(move |req| {
                let reply = answer(&req, &metrics);
                async move { Ok::<_, std::convert::Infallible>(reply) }
            });
            let io = hyper_util::rt::TokioIo::new(stream);
            if let Err(e) = hyper::server::conn::http1::Builder::new()
                .serve_connection(io, service)
                .await
            {
                tracing::debug!(error = %e, "metrics connection ended");
            }
        });
    }
}

fn answer(req: &Request<Incoming>, metrics: &Metrics) -> Response<Full<Bytes>> {
    let (status, content_type, body) = match (req.method(), req.uri().path()) {
        (&Method::GET, "/metrics") => (StatusCode::OK, prometheus::TEXT_FORMAT, metrics.render()),
        (_, "/metrics") => (
            StatusCode::METHOD_NOT_ALLOWED,
            "text/plain",
            "GET only\n".into(),
        ),
        _ => (
            StatusCode::NOT_FOUND,
            "text/plain",
            "the metrics are at /metrics\n".into(),
        ),
    };
    Response::builder()
        .status(status)
        .header(hyper::header::CONTENT_TYPE, content_type)
        .body(Full::new(Bytes::from(body)))
        .expect("a valid response")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The value of the sample line `name` (labels included) in `text`.
    fn sample(text: &str, name: &str) -> Option<f64> {
        text.lines()
            .filter(|l| !l.starts_with('#'))
            .find_map(|l| l.strip_prefix(name)?.strip_prefix(' ')?.parse().ok())
    }

    #[test]
    fn calls_are_booked_and_the_gauges_fall_back_to_zero() {
        let m = Metrics::new();
        {
            let _w = m.waiting();
            let _f = m.in_flight();
            let text = m.render();
            assert_eq!(sample(&text, "marcopolo_requests_waiting"), Some(1.0));
            assert_eq!(sample(&text, "marcopolo_requests_in_flight"), Some(1.0));
        }
        let ms = std::time::Duration::from_millis(1);
        m.book("PlanPath", Code::Ok, ms, 10, 2);
        m.book("PlanPath", Code::InvalidArgument, ms, 3, 0);
        m.book("Deploy", Code::Cancelled, ms, 0, 0);
        let text = m.render();
        let get = |name: &str| sample(&text, name).unwrap_or_else(|| panic!("{name} in\n{text}"));
        assert_eq!(get("marcopolo_requests_waiting"), 0.0);
        assert_eq!(get("marcopolo_requests_in_flight"), 0.0);
        assert_eq!(
            get(r#"marcopolo_requests_total{code="OK",method="PlanPath"}"#),
            1.0
        );
        assert_eq!(
            get(r#"marcopolo_requests_total{code="INVALID_ARGUMENT",method="PlanPath"}"#),
            1.0
        );
        assert_eq!(
            get(r#"marcopolo_requests_total{code="CANCELLED",method="Deploy"}"#),
            1.0
        );
        assert_eq!(
            get(r#"marcopolo_request_seconds_count{method="PlanPath"}"#),
            2.0
        );
        assert_eq!(
            get(r#"marcopolo_request_bytes_total{method="PlanPath"}"#),
            13.0
        );
        assert_eq!(
            get(r#"marcopolo_response_bytes_total{method="PlanPath"}"#),
            2.0
        );
        assert_eq!(
            get(r#"marcopolo_request_seconds_count{method="Associate"}"#),
            0.0
        );
    }

    #[test]
    fn the_methods_are_the_protos_and_nothing_else() {
        let m = Metrics::new();
        let field = "/marcopolo.v1.FieldService/";
        let game = "/marcopolo.v1.GameService/";
        for name in ["ComputeFields", "PlanPath", "Deploy", "Associate"] {
            assert_eq!(m.method_of(&format!("{field}{name}")), Some(name));
        }
        for name in ["CreateGame", "Step", "CloseGame", "RenderGame"] {
            assert_eq!(m.method_of(&format!("{game}{name}")), Some(name));
        }
        assert_eq!(m.method_of("/grpc.health.v1.Health/Check"), None);
        assert_eq!(m.method_of(&format!("{field}Made_Up")), None);
        assert_eq!(METHODS.len(), 8, "every RPC of the proto");
    }
}
