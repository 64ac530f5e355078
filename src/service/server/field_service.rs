//! The `FieldService` implementation and the server around it: limits, a
//! global concurrency limit, request ids and timings, metrics, the grids of
//! recent maps (`grid_cache.rs`). The answers of PlanPath and Deploy are
//! `planning.rs`'s, Associate's `associate.rs`'s, the statuses of errors
//! `status.rs`'s, and how a reply's fields are encoded `field_encoding.rs`'s.

use super::compute::compute_fields;
use super::grid_cache::{GridCache, GRID_CACHE_ENTRIES};
use super::metrics::{Counted, Metrics};
use super::planning::{deploy, plan_path};
use crate::fields::cancel::{Cancel, CancelOnDrop};
use crate::fields::select::BackendChoice;
use crate::fields::{FieldBackend, FieldError};
use crate::service::proto::{self, field_service_server::FieldService};
use crate::service::wire::field_encoding::Encoding;
use crate::service::wire::limits::Limits;
use crate::service::wire::status::ServiceError;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use tokio::sync::Semaphore;
use tonic::{Request, Response, Status};

/// How the service runs.
#[derive(Debug, Clone)]
pub struct ServiceConfig {
    /// Field backend.
    pub backend: BackendChoice,
    /// Caps checked before any allocation.
    pub limits: Limits,
    /// Largest message in either direction, bytes.
    pub max_message_bytes: usize,
    /// Requests computing at once; the others wait.
    pub max_concurrent: usize,
    /// The longest any request may take, queueing included, whatever its
    /// client's deadline; the earlier of the two applies. `None`: only the
    /// client's.
    pub request_timeout: Option<std::time::Duration>,
    /// How many games the `GameService` holds, and for how long.
    pub games: super::games::GameLimits,
}

impl Default for ServiceConfig {
    fn default() -> Self {
        ServiceConfig {
            backend: BackendChoice::Cpu,
            limits: Limits::default(),
            // A 1024² field set for 64 sensors is 256 MiB of f32 gains.
            max_message_bytes: 512 << 20,
            max_concurrent: 4,
            request_timeout: None,
            games: super::games::GameLimits::default(),
        }
    }
}

/// The service.
pub struct FieldServer {
    config: ServiceConfig,
    shared: Option<Arc<Mutex<Box<dyn FieldBackend + Send>>>>,
    permits: Arc<Semaphore>,
    next_id: AtomicU64,
    metrics: Arc<Metrics>,
    grids: Arc<GridCache>,
}

impl FieldServer {
    /// A server with `config`; opens the backend now (so a bad choice fails at start).
    pub fn new(config: ServiceConfig) -> Result<FieldServer, FieldError> {
        // The CPU backend is stateless: each request makes its own and they run
        // in parallel. A GPU backend is one device, shared behind a lock.
        let shared = match config.backend {
            BackendChoice::Cpu => None,
            choice => Some(Arc::new(Mutex::new(choice.open()?))),
        };
        let permits = Arc::new(Semaphore::new(config.max_concurrent.max(1)));
        Ok(FieldServer {
            config,
            shared,
            permits,
            next_id: AtomicU64::new(1),
            metrics: Arc::new(Metrics::new()),
            grids: Arc::new(GridCache::new(GRID_CACHE_ENTRIES)),
        })
    }

    /// This server's metrics, for the `--metrics-addr` endpoint.
    pub(crate) fn metrics(&self) -> Arc<Metrics> {
        self.metrics.clone()
    }

    /// Runs `work` on the blocking pool under the concurrency limit, with a
    /// request id and timing in the log.
    ///
    /// The permit travels with the work, so the limit bounds computations,
    /// not waiting futures. If this future is dropped (the client went away,
    /// or tonic's `grpc-timeout` deadline passed), `work`'s [`Cancel`] is set
    /// and the field evaluation stops at its next check.
    async fn run<T: Send + 'static>(
        &self,
        method: &'static str,
        work: impl FnOnce(&mut dyn FieldBackend, &Cancel) -> Result<T, ServiceError> + Send + 'static,
    ) -> Result<T, Status> {
        self.run_on(method, self.shared.clone(), work).await
    }

    /// [`FieldServer::run`] for work that evaluates no field: it never
    /// waits for a shared GPU, and gets a (stateless) CPU backend.
    async fn run_without_fields<T: Send + 'static>(
        &self,
        method: &'static str,
        work: impl FnOnce() -> Result<T, ServiceError> + Send + 'static,
    ) -> Result<T, Status> {
        self.run_on(method, None, move |_, _| work()).await
    }

    async fn run_on<T: Send + 'static>(
        &self,
        method: &'static str,
        shared: Option<Arc<Mutex<Box<dyn FieldBackend + Send>>>>,
        work: impl FnOnce(&mut dyn FieldBackend, &Cancel) -> Result<T, ServiceError> + Send + 'static,
    ) -> Result<T, Status> {
        let id = self.next_id.fetch_add(1, Ordering::Relaxed);
        let started = std::time::Instant::now();
        let waiting = self.metrics.waiting();
        let permit = self
            .permits
            .clone()
            .acquire_owned()
            .await
            .map_err(|_| Status::unavailable("shutting down"))?;
        drop(waiting);
        // Like the permit, this travels with the work: an abandoned
        // computation is in flight until it has really stopped.
        let in_flight = self.metrics.in_flight();
        let cells_sensors = self.metrics.cells_sensors();
        let cancel = Cancel::new();
        let _cancel_on_drop = CancelOnDrop(cancel.clone());
        let result = tokio::task::spawn_blocking(move || {
            let _permit = permit;
            let _in_flight = in_flight;
            let mut cpu;
            let mut guard;
            let inner: &mut dyn FieldBackend = match &shared {
                Some(backend) => {
                    guard = backend.lock().unwrap_or_else(|p| p.into_inner());
                    guard.as_mut()
                }
                None => {
                    cpu = crate::fields::cpu::CpuBackend::new();
                    &mut cpu
                }
            };
            let mut counted = Counted {
                inner,
                cells_sensors: &cells_sensors,
            };
            let result = work(&mut counted, &cancel);
            if cancel.is_cancelled() {
                // Nobody is left to answer; say so here, the future is gone.
                let ms = millis(started);
                let stage = match &result {
                    Err(ServiceError::Fields(FieldError::Cancelled)) => "stopped part-way",
                    _ => "finished",
                };
                tracing::info!(
                    request = id,
                    method,
                    ms,
                    "abandoned ({stage}): the client went away or its deadline passed"
                );
            }
            result
        })
        .await
        .map_err(|e| ServiceError::Internal(e.to_string()))
        .and_then(|r| r);
        let ms = millis(started);
        match &result {
            Ok(_) => tracing::info!(request = id, method, ms, "ok"),
            Err(e) => tracing::info!(request = id, method, ms, error = %e, "refused"),
        }
        result.map_err(Status::from)
    }
}

/// Milliseconds since `t`, to 0.1 ms, for the request log.
fn millis(t: std::time::Instant) -> f64 {
    (t.elapsed().as_secs_f64() * 1e4).round() / 10.0
}

fn snapshot(s: Option<proto::WorldSnapshot>) -> Result<proto::WorldSnapshot, Status> {
    s.ok_or_else(|| {
        ServiceError::Argument {
            field: "snapshot",
            message: "missing".into(),
        }
        .into()
    })
}

#[tonic::async_trait]
impl FieldService for FieldServer {
    async fn compute_fields(
        &self,
        request: Request<proto::ComputeFieldsRequest>,
    ) -> Result<Response<proto::ComputeFieldsResponse>, Status> {
        self.fields_reply(request.into_inner())
            .await
            .map(Response::new)
    }

    async fn plan_path(
        &self,
        request: Request<proto::PlanPathRequest>,
    ) -> Result<Response<proto::PlanPathResponse>, Status> {
        self.path_reply(request.into_inner())
            .await
            .map(Response::new)
    }

    async fn deploy(
        &self,
        request: Request<proto::DeployRequest>,
    ) -> Result<Response<proto::DeployResponse>, Status> {
        self.deploy_reply(request.into_inner())
            .await
            .map(Response::new)
    }

    async fn associate(
        &self,
        request: Request<proto::AssociateRequest>,
    ) -> Result<Response<proto::AssociateResponse>, Status> {
        self.associate_reply(request.into_inner())
            .await
            .map(Response::new)
    }
}

/// Each RPC's work (the metrics layer books every way out, an early `?`
/// included, with its code).
impl FieldServer {
    async fn fields_reply(
        &self,
        mut req: proto::ComputeFieldsRequest,
    ) -> Result<proto::ComputeFieldsResponse, Status> {
        let encoding = Encoding::of(&req)?;
        let snap = snapshot(req.snapshot.take())?;
        let (limits, grids) = (self.config.limits, self.grids.clone());
        self.run("ComputeFields", move |backend, cancel| {
            compute_fields(&req, &snap, encoding, &limits, &grids, backend, cancel)
        })
        .await
    }

    async fn path_reply(
        &self,
        mut req: proto::PlanPathRequest,
    ) -> Result<proto::PlanPathResponse, Status> {
        let snap = snapshot(req.snapshot.take())?;
        let goal = req.goal.ok_or_else(|| {
            Status::from(ServiceError::Argument {
                field: "goal",
                message: "missing".into(),
            })
        })?;
        let (limits, grids) = (self.config.limits, self.grids.clone());
        self.run("PlanPath", move |backend, cancel| {
            plan_path(&req, &snap, goal, &limits, &grids, backend, cancel)
        })
        .await
    }

    async fn deploy_reply(
        &self,
        mut req: proto::DeployRequest,
    ) -> Result<proto::DeployResponse, Status> {
        let snap = snapshot(req.snapshot.take())?;
        let (limits, grids) = (self.config.limits, self.grids.clone());
        self.run("Deploy", move |backend, cancel| {
            deploy(&req, &snap, &limits, &grids, backend, cancel)
        })
        .await
    }

    async fn associate_reply(
        &self,
        req: proto::AssociateRequest,
    ) -> Result<proto::AssociateResponse, Status> {
        self.run_without_fields("Associate", move || {
            super::associate::associate(&req).map_err(ServiceError::Snapshot)
        })
        .await
    }
}
