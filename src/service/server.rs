//! The `FieldService` implementation and the server around it: limits,
//! validation with `BadRequest` details, a global concurrency limit, health,
//! reflection, request ids and timings, metrics, graceful shutdown.

use super::convert::{scenario_from_snapshot, SnapshotError};
use super::limits::Limits;
use super::metrics::{Counted, Metrics};
use super::proto::{self, field_service_server::FieldService};
use crate::fields::cancel::{Cancel, CancelOnDrop};
use crate::fields::select::BackendChoice;
use crate::fields::{FieldBackend, FieldError, FieldProblem, FieldSet};
use crate::grid::CellGrid;
use crate::plan::deploy::{Bid, PlanContext};
use crate::plan::task::{plan_task, TaskKind};
use crate::plan::{free_cell_at, nearest_free_cell, shortest_route};
use crate::plan::{GridSearch, PlanError, SearchOutcome};
use crate::world::{valid_sensor_ids, Scenario};
use prost::Message;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use tokio::sync::Semaphore;
use tonic::{Code, Request, Response, Status};
use tonic_types::{ErrorDetails, StatusExt};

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
        }
    }
}

/// Domain errors of a request; `From<ServiceError> for Status` decides the codes.
#[derive(Debug, thiserror::Error)]
enum ServiceError {
    #[error(transparent)]
    Snapshot(#[from] SnapshotError),
    #[error("{field}: {message}")]
    Argument {
        field: &'static str,
        message: String,
    },
    #[error(transparent)]
    Fields(#[from] FieldError),
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error("internal error: {0}")]
    Internal(String),
}

impl From<ServiceError> for Status {
    fn from(e: ServiceError) -> Status {
        let message = e.to_string();
        // The message names the field once (`field: problem`, or a sentence
        // that says which); the violation carries the field and the problem
        // apart, so a client showing both does not repeat the name.
        let bad = |field: &str, description: String| {
            Status::with_error_details(
                Code::InvalidArgument,
                message.clone(),
                ErrorDetails::with_bad_request_violation(field, description),
            )
        };
        match &e {
            ServiceError::Snapshot(SnapshotError::Invalid {
                field,
                message: problem,
            }) => bad(field, problem.clone()),
            ServiceError::Snapshot(SnapshotError::TooLarge {
                field,
                asked,
                limit,
                unit,
            }) => quota(
                message.clone(),
                field,
                format!("{asked}, over the limit of {limit} {unit}"),
            ),
            ServiceError::Argument {
                field,
                message: problem,
            } => bad(field, problem.clone()),
            ServiceError::Plan(p @ PlanError::NotFree { what, .. }) => bad(what, p.to_string()),
            ServiceError::Plan(p @ PlanError::UnknownSensor { .. }) => bad("sensor", p.to_string()),
            ServiceError::Plan(p @ PlanError::UnknownTrack(_)) => bad("target", p.to_string()),
            // The device's limit, not a cap of this service: the whole
            // snapshot (cells, sensors, tracks) makes the buffer.
            ServiceError::Fields(f @ FieldError::TooLarge { .. }) => {
                quota(message.clone(), "snapshot", f.to_string())
            }
            ServiceError::Fields(FieldError::Cancelled) => Status::cancelled(message),
            ServiceError::Fields(
                f @ (FieldError::Invalid(_) | FieldError::ShapeMismatch { .. }),
            ) => bad("snapshot", f.to_string()),
            _ => Status::internal(message),
        }
    }
}

/// RESOURCE_EXHAUSTED with a `QuotaFailure` detail: the field to change
/// (its `subject`) and the limit (in its `description`).
fn quota(message: String, subject: &str, description: String) -> Status {
    Status::with_error_details(
        Code::ResourceExhausted,
        message,
        ErrorDetails::with_quota_failure_violation(subject, description),
    )
}

/// The service.
pub struct FieldServer {
    config: ServiceConfig,
    shared: Option<Arc<Mutex<Box<dyn FieldBackend + Send>>>>,
    permits: Arc<Semaphore>,
    next_id: AtomicU64,
    metrics: Arc<Metrics>,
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

fn field(shape: Vec<u32>, values: Vec<f32>) -> proto::Field {
    proto::Field { shape, values }
}

fn fields_for(
    snapshot: &proto::WorldSnapshot,
    limits: &Limits,
    backend: &mut dyn FieldBackend,
    cancel: &Cancel,
) -> Result<(Scenario, CellGrid, FieldProblem, FieldSet), ServiceError> {
    let scenario = scenario_from_snapshot(snapshot, limits)?;
    let grid = CellGrid::new(&scenario);
    let problem = FieldProblem::new(&scenario, &grid);
    let fields = backend.compute_cancellable(&problem, cancel)?;
    Ok((scenario, grid, problem, fields))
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

fn points(ps: &[glam::Vec2]) -> Vec<proto::Point> {
    ps.iter().map(|p| proto::Point { x: p.x, y: p.y }).collect()
}

#[tonic::async_trait]
impl FieldService for FieldServer {
    async fn compute_fields(
        &self,
        request: Request<proto::ComputeFieldsRequest>,
    ) -> Result<Response<proto::ComputeFieldsResponse>, Status> {
        let call = self
            .metrics
            .call("ComputeFields", request.get_ref().encoded_len());
        call.finish(self.fields_reply(request.into_inner()).await)
    }

    async fn plan_path(
        &self,
        request: Request<proto::PlanPathRequest>,
    ) -> Result<Response<proto::PlanPathResponse>, Status> {
        let call = self
            .metrics
            .call("PlanPath", request.get_ref().encoded_len());
        call.finish(self.path_reply(request.into_inner()).await)
    }

    async fn deploy(
        &self,
        request: Request<proto::DeployRequest>,
    ) -> Result<Response<proto::DeployResponse>, Status> {
        let call = self.metrics.call("Deploy", request.get_ref().encoded_len());
        call.finish(self.deploy_reply(request.into_inner()).await)
    }

    async fn associate(
        &self,
        request: Request<proto::AssociateRequest>,
    ) -> Result<Response<proto::AssociateResponse>, Status> {
        let call = self
            .metrics
            .call("Associate", request.get_ref().encoded_len());
        call.finish(self.associate_reply(request.into_inner()).await)
    }
}

/// Each RPC's work, apart from the books kept around it (above), so that
/// every way out, an early `?` included, is counted with its code.
impl FieldServer {
    async fn fields_reply(
        &self,
        req: proto::ComputeFieldsRequest,
    ) -> Result<proto::ComputeFieldsResponse, Status> {
        let snap = snapshot(req.snapshot)?;
        let limits = self.config.limits;
        self.run("ComputeFields", move |backend, cancel| {
            let name = backend.name().to_string();
            let (_, grid, _, f) = fields_for(&snap, &limits, backend, cancel)?;
            let (n, t, ny, nx) = (
                f.n_sensors as u32,
                f.n_tracks as u32,
                f.ny as u32,
                f.nx as u32,
            );
            let bytes = |v: &[u8]| v.iter().map(|&b| b as f32).collect::<Vec<f32>>();
            Ok(proto::ComputeFieldsResponse {
                backend: name,
                p_track_k: f.p_track_k,
                area_coverage: f.area_coverage,
                nx,
                ny,
                cell: grid.shape.cell,
                origin: Some(proto::Point {
                    x: grid.shape.origin.x,
                    y: grid.shape.origin.y,
                }),
                gain: req.gain.then(|| field(vec![n, ny, nx], f.gain.clone())),
                p_r: req.p_r.then(|| field(vec![t, n, ny, nx], f.p_r.clone())),
                observation: req
                    .observation
                    .then(|| field(vec![n, ny, nx], bytes(&f.observation))),
                ctarget: req
                    .ctarget
                    .then(|| field(vec![t, n, ny, nx], bytes(&f.ctarget))),
            })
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
        let limits = self.config.limits;
        self.run("PlanPath", move |backend, cancel| {
            plan_path(&req, &snap, goal, &limits, backend, cancel)
        })
        .await
    }

    async fn deploy_reply(
        &self,
        mut req: proto::DeployRequest,
    ) -> Result<proto::DeployResponse, Status> {
        let snap = snapshot(req.snapshot.take())?;
        let limits = self.config.limits;
        self.run("Deploy", move |backend, cancel| {
            deploy(&req, &snap, &limits, backend, cancel)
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

fn plan_path(
    req: &proto::PlanPathRequest,
    snap: &proto::WorldSnapshot,
    goal: proto::Point,
    limits: &Limits,
    backend: &mut dyn FieldBackend,
    cancel: &Cancel,
) -> Result<proto::PlanPathResponse, ServiceError> {
    let (goal, cost) = goal_and_cost(req, goal)?;
    let j = req.sensor as usize;
    let by_length = cost == proto::PathCost::Length;
    // The shortest path needs the grid alone: no fields.
    let (scenario, grid, fields) = if by_length {
        let scenario = scenario_from_snapshot(snap, limits)?;
        let grid = CellGrid::new(&scenario);
        (scenario, grid, None)
    } else {
        let (scenario, grid, problem, fields) = fields_for(snap, limits, backend, cancel)?;
        (scenario, grid, Some((problem, fields)))
    };
    let count = scenario.world.sensors.len();
    let sensor = scenario
        .world
        .sensors
        .get(j)
        .ok_or(PlanError::UnknownSensor { id: j, count })?;
    let goal = if req.nearest_free_goal {
        match nearest_free_cell(&grid, sensor.kind, goal) {
            Some(cell) => grid.shape.centre_of(cell),
            None => return Ok(proto::PlanPathResponse::default()),
        }
    } else {
        grid.shape
            .centre_of(free_cell_at(&grid, sensor.kind, goal, "goal")?)
    };
    let mut search = GridSearch::new(grid.shape.len());
    let (outcome, reward) = match &fields {
        None => match shortest_route(&grid, &mut search, sensor.kind, sensor.position, goal)? {
            Some(path) => (SearchOutcome::Found(path), 0.0),
            None => (SearchOutcome::NoPath { expansions: 0 }, 0.0),
        },
        Some((problem, fields)) => {
            let ctx = PlanContext::for_scenario(&scenario, &grid, problem, fields);
            ctx.path_to(&mut search, j, goal, "goal")?
        }
    };
    Ok(path_response(outcome, reward))
}

/// The request's goal as a finite point and its path cost, checked in that order.
fn goal_and_cost(
    req: &proto::PlanPathRequest,
    goal: proto::Point,
) -> Result<(glam::Vec2, proto::PathCost), ServiceError> {
    let goal = glam::Vec2::new(goal.x, goal.y);
    if !goal.is_finite() {
        return Err(ServiceError::Argument {
            field: "goal",
            message: "not a finite point".into(),
        });
    }
    let cost = proto::PathCost::try_from(req.cost).map_err(|_| ServiceError::Argument {
        field: "cost",
        message: format!("unknown path cost {}", req.cost),
    })?;
    Ok((goal, cost))
}

/// A search's outcome as the reply: the path with its reward, or how many
/// cells were expanded without reaching the goal.
fn path_response(outcome: SearchOutcome, reward: f32) -> proto::PlanPathResponse {
    match outcome {
        SearchOutcome::Found(path) => proto::PlanPathResponse {
            found: true,
            reward,
            path: points(&path.points),
            cost: path.cost,
            length: path.length,
            expansions: path.expansions as u64,
        },
        SearchOutcome::NoPath { expansions } => proto::PlanPathResponse {
            found: false,
            expansions: expansions as u64,
            ..Default::default()
        },
    }
}

fn deploy(
    req: &proto::DeployRequest,
    snap: &proto::WorldSnapshot,
    limits: &Limits,
    backend: &mut dyn FieldBackend,
    cancel: &Cancel,
) -> Result<proto::DeployResponse, ServiceError> {
    let (scenario, grid, problem, fields) = fields_for(snap, limits, backend, cancel)?;
    let n = scenario.world.sensors.len();
    let mut busy = vec![false; n];
    for &b in &req.busy {
        *busy
            .get_mut(b as usize)
            .ok_or_else(|| ServiceError::Argument {
                field: "busy",
                message: format!("unknown sensor id {b} ({})", valid_sensor_ids(n)),
            })? = true;
    }
    let ctx = PlanContext::for_scenario(&scenario, &grid, &problem, &fields);
    let k = ctx.problem.k;
    let Some(task) = TaskKind::needed(ctx.track(req.target)?.observation(k), k) else {
        return Ok(proto::DeployResponse::default());
    };
    for (j, sensor) in snap.sensors.iter().enumerate() {
        busy[j] |= busy_in_mode(sensor.mode, task);
    }
    let mut search = GridSearch::new(grid.shape.len());
    let Some(plan) = plan_task(&ctx, &mut search, req.target, &busy, snap.time)? else {
        return Ok(proto::DeployResponse::default());
    };
    let candidates = plan
        .deployment
        .bids
        .iter()
        .enumerate()
        .map(|(j, bid)| {
            let (eligible, has_path, reward, reason) = match bid {
                Bid::Path { reward, .. } => (true, true, *reward, String::new()),
                Bid::NoFeasibleGoal => (true, false, 0.0, "no feasible goal".into()),
                Bid::Ineligible(why) => (false, false, 0.0, why.to_string()),
            };
            proto::Candidate {
                sensor: j as u32,
                eligible,
                has_path,
                reward,
                reason,
            }
        })
        .collect();
    let mut reply = proto::DeployResponse {
        task: to_task(plan.kind).into(),
        waypoints: points(&plan.waypoints),
        candidates,
        ..Default::default()
    };
    if let Some((j, path, reward)) = plan.deployment.chosen_path() {
        reply.chosen = Some(j as u32);
        reply.path = points(&path.points);
        reply.length = path.length;
        reply.reward = reward;
    }
    Ok(reply)
}

/// Whether a sensor in `mode` is busy for `task`, as the game decides: a
/// pursuer for either task, an investigator for another investigation. An
/// investigator may be given a pursuit (pursuit takes over), unless the
/// request lists it in `busy`. (Modes were checked with the snapshot.)
fn busy_in_mode(mode: i32, task: TaskKind) -> bool {
    match proto::SensorMode::try_from(mode) {
        Ok(proto::SensorMode::Pursuing) => true,
        Ok(proto::SensorMode::Investigating) => task == TaskKind::Investigate,
        _ => false,
    }
}

fn to_task(kind: TaskKind) -> proto::Task {
    match kind {
        TaskKind::Investigate => proto::Task::Investigate,
        TaskKind::Pursue => proto::Task::Pursue,
    }
}
