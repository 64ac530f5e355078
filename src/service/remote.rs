//! A [`FieldBackend`] and game [`Planner`] that asks a marcopolo server: what
//! `sim --server` uses. Fields come from `ComputeFields`, routes from
//! `PlanPath` (by length) and deployments from `Deploy`, so the client
//! computes nothing itself.
//!
//! It needs the world, not only the plain-data problem (the service takes
//! snapshots), so it implements [`FieldBackend::compute_world`]; the server
//! runs the very same code as a local game, so fields come back bit for bit
//! and the decisions are the same.

use super::convert::snapshot_of;
use super::proto::{self, field_service_client::FieldServiceClient};
use crate::fields::{FieldBackend, FieldError, FieldProblem, FieldSet};
use crate::game::planner::{Planner, Situation};
use crate::game::GameError;
use crate::plan::task::{Assignment, TaskKind};
use crate::world::{Scenario, World};
use glam::Vec2;
use tonic::transport::Channel;

/// Field evaluation over gRPC.
pub struct RemoteBackend {
    runtime: tokio::runtime::Runtime,
    client: FieldServiceClient<Channel>,
    scenario: Scenario,
    address: String,
}

impl RemoteBackend {
    /// Connects to `address` (e.g. `http://127.0.0.1:50051`); `scenario`
    /// supplies the grid, coverage and reward settings of every snapshot.
    pub fn connect(address: &str, scenario: &Scenario) -> Result<RemoteBackend, FieldError> {
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| FieldError::Device(format!("tokio runtime: {e}")))?;
        let endpoint = Channel::from_shared(address.to_string())
            .map_err(|e| FieldError::Invalid(format!("server address {address:?}: {e}")))?
            .tcp_nodelay(true)
            .initial_stream_window_size(Some(8 << 20))
            .initial_connection_window_size(Some(16 << 20));
        let channel = runtime.block_on(endpoint.connect()).map_err(|e| {
            FieldError::Device(format!("cannot reach the server at {address}: {e}"))
        })?;
        let client = FieldServiceClient::new(channel)
            .max_decoding_message_size(usize::MAX)
            .max_encoding_message_size(usize::MAX);
        Ok(RemoteBackend {
            runtime,
            client,
            scenario: scenario.clone(),
            address: address.to_string(),
        })
    }
}

impl RemoteBackend {
    /// Runs one call to completion; a failed call names the server and the status.
    fn call<T>(
        &mut self,
        call: impl AsyncFnOnce(
            &mut FieldServiceClient<Channel>,
        ) -> Result<tonic::Response<T>, tonic::Status>,
    ) -> Result<T, FieldError> {
        let client = &mut self.client;
        self.runtime
            .block_on(call(client))
            .map(tonic::Response::into_inner)
            .map_err(|s| {
                FieldError::Device(format!(
                    "server {}: {}: {}",
                    self.address,
                    s.code(),
                    s.message()
                ))
            })
    }
}

fn point(p: &proto::Point) -> Vec2 {
    Vec2::new(p.x, p.y)
}

fn bytes(values: &[f32]) -> Vec<u8> {
    values.iter().map(|&v| (v != 0.0) as u8).collect()
}

impl FieldBackend for RemoteBackend {
    fn name(&self) -> &str {
        "remote"
    }

    fn compute_cancellable(
        &mut self,
        _problem: &FieldProblem,
        _cancel: &crate::fields::cancel::Cancel,
    ) -> Result<FieldSet, FieldError> {
        Err(FieldError::Invalid(
            "the remote backend sends world snapshots: call compute_world".into(),
        ))
    }

    fn compute_world(
        &mut self,
        world: &World,
        _problem: &FieldProblem,
    ) -> Result<FieldSet, FieldError> {
        // Fields do not depend on the time; `snapshot_of` raises 0 to the
        // last detection, which the server requires.
        let request = proto::ComputeFieldsRequest {
            snapshot: Some(snapshot_of(&self.scenario, world, 0.0)),
            gain: true,
            p_r: true,
            observation: true,
            ctarget: true,
        };
        let reply = self.call(async |c| c.compute_fields(request).await)?;
        let (nx, ny) = (reply.nx as usize, reply.ny as usize);
        let take = |f: Option<proto::Field>| f.map(|f| f.values).unwrap_or_default();
        let cells = (nx * ny).max(1);
        let gain = take(reply.gain);
        let p_r = take(reply.p_r);
        let n_sensors = gain.len() / cells;
        Ok(FieldSet {
            nx,
            ny,
            n_sensors,
            n_tracks: (p_r.len() / cells).checked_div(n_sensors).unwrap_or(0),
            p_track_k: reply.p_track_k,
            area_coverage: reply.area_coverage,
            gain,
            p_r,
            ctarget: bytes(&take(reply.ctarget)),
            observation: bytes(&take(reply.observation)),
        })
    }
}

impl Planner for RemoteBackend {
    fn name(&self) -> &str {
        "remote"
    }

    fn backend(&mut self) -> &mut dyn FieldBackend {
        self
    }

    fn route(
        &mut self,
        s: &mut Situation<'_>,
        sensor: usize,
        goal: Vec2,
    ) -> Result<Option<Vec<Vec2>>, GameError> {
        let request = proto::PlanPathRequest {
            snapshot: Some(snapshot_of(s.scenario, s.world, s.time)),
            sensor: sensor as u32,
            goal: Some(proto::Point {
                x: goal.x,
                y: goal.y,
            }),
            cost: proto::PathCost::Length.into(),
            nearest_free_goal: true,
        };
        let reply = self.call(async |c| c.plan_path(request).await)?;
        Ok(reply.found.then(|| reply.path.iter().map(point).collect()))
    }

    fn deploy(
        &mut self,
        s: &mut Situation<'_>,
        target: u64,
        busy: &[bool],
    ) -> Result<Option<Assignment>, GameError> {
        let request = proto::DeployRequest {
            snapshot: Some(snapshot_of(s.scenario, s.world, s.time)),
            target,
            busy: (0..busy.len() as u32)
                .filter(|&j| busy[j as usize])
                .collect(),
        };
        let reply = self.call(async |c| c.deploy(request).await)?;
        let kind = match reply.task.as_str() {
            "investigate" => TaskKind::Investigate,
            "pursue" => TaskKind::Pursue,
            _ => return Ok(None),
        };
        let Some(sensor) = reply.chosen else {
            return Ok(None);
        };
        Ok(Some(Assignment {
            kind,
            sensor: sensor as usize,
            path: reply.path.iter().map(point).collect(),
            length: reply.length,
            reward: reply.reward,
            candidates: reply.candidates.iter().filter(|c| c.has_path).count(),
            waypoints: reply.waypoints.iter().map(point).collect(),
        }))
    }
}
