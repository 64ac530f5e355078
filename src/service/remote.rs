//! A [`FieldBackend`] that asks a marcopolo server: what `sim --server` uses.
//!
//! It needs the world, not only the plain-data problem (the service takes
//! snapshots), so it implements [`FieldBackend::compute_world`]; the server's
//! CPU backend runs the very same code, so the fields come back bit for bit.

use super::convert::snapshot_of;
use super::proto::{self, field_service_client::FieldServiceClient};
use crate::fields::{FieldBackend, FieldError, FieldProblem, FieldSet};
use crate::world::{Scenario, World};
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

fn bytes(values: &[f32]) -> Vec<u8> {
    values.iter().map(|&v| (v != 0.0) as u8).collect()
}

impl FieldBackend for RemoteBackend {
    fn name(&self) -> &str {
        "remote"
    }

    fn compute(&mut self, _problem: &FieldProblem) -> Result<FieldSet, FieldError> {
        Err(FieldError::Invalid(
            "the remote backend sends world snapshots: call compute_world".into(),
        ))
    }

    fn compute_world(
        &mut self,
        world: &World,
        _problem: &FieldProblem,
    ) -> Result<FieldSet, FieldError> {
        let request = proto::ComputeFieldsRequest {
            snapshot: Some(snapshot_of(&self.scenario, world, 0.0)),
            gain: true,
            p_r: true,
            observation: true,
            ctarget: true,
        };
        let reply = self
            .runtime
            .block_on(self.client.compute_fields(request))
            .map_err(|s| {
                FieldError::Device(format!(
                    "server {}: {}: {}",
                    self.address,
                    s.code(),
                    s.message()
                ))
            })?
            .into_inner();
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
