//! A [`Planner`] that asks a marcopolo server: what `sim --server` and
//! `batch --server` use. Fields come from `ComputeFields`, routes from
//! `PlanPath` (by length) and deployments from `Deploy`, so the client
//! computes nothing itself.
//!
//! The server runs the very same code as a local game, so fields come back
//! bit for bit and the decisions are the same. This is not a field backend:
//! the service takes world snapshots, not plain-data problems.

use super::client::RemoteOptions;
use super::proto;
use super::servers::Servers;
use super::snapshot::snapshot_of;
use crate::fields::FieldSet;
use crate::plan::task::{Assignment, TaskKind};
use crate::plan::{FieldCache, PlanError, Planner, Situation};
use glam::Vec2;
use std::sync::{Arc, Mutex, MutexGuard};

/// Planning over gRPC.
pub struct RemotePlanner {
    /// Shared with the planner's siblings ([`RemotePlanner::sibling`]).
    servers: Arc<Mutex<Servers>>,
    cache: FieldCache,
}

impl RemotePlanner {
    /// Connects to `address` (e.g. `http://127.0.0.1:50051`), plaintext and
    /// without a token; every request carries the situation's scenario
    /// (grid, coverage and reward settings).
    pub fn connect(address: &str) -> Result<RemotePlanner, PlanError> {
        RemotePlanner::connect_to(&RemoteOptions::plain(address))
    }

    /// Connects to the servers of `options`, which share the calls round
    /// robin and take over each other's when one goes away (`servers.rs`).
    pub fn connect_to(options: &RemoteOptions) -> Result<RemotePlanner, PlanError> {
        Ok(RemotePlanner {
            servers: Arc::new(Mutex::new(Servers::connect(options)?)),
            cache: FieldCache::default(),
        })
    }

    /// A planner over the same connections with a cache of its own, for
    /// another game: a batch connects once per worker instead of once per
    /// run, and keeps what it learnt of a server that went away.
    pub fn sibling(&self) -> RemotePlanner {
        RemotePlanner {
            servers: self.servers.clone(),
            cache: FieldCache::default(),
        }
    }

    fn servers(&self) -> MutexGuard<'_, Servers> {
        // A panic while a call was made leaves nothing half-done in the
        // rotation worth refusing the next call for.
        self.servers.lock().unwrap_or_else(|p| p.into_inner())
    }
}

fn point(p: &proto::Point) -> Vec2 {
    Vec2::new(p.x, p.y)
}

fn bytes(values: &[f32]) -> Vec<u8> {
    values.iter().map(|&v| (v != 0.0) as u8).collect()
}

/// The fields of `world` from `ComputeFields`.
fn fields_from_reply(reply: proto::ComputeFieldsResponse) -> FieldSet {
    let (nx, ny) = (reply.nx as usize, reply.ny as usize);
    let take = |f: Option<proto::Field>| f.map(|f| f.values).unwrap_or_default();
    let cells = (nx * ny).max(1);
    let gain = take(reply.gain);
    let p_r = take(reply.p_r);
    let n_sensors = gain.len() / cells;
    FieldSet {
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
    }
}

impl Planner for RemotePlanner {
    fn name(&self) -> &str {
        "remote"
    }

    fn fields(&mut self, s: &Situation<'_>) -> Result<&FieldSet, PlanError> {
        let servers = &self.servers;
        let scenario = s.scenario;
        let (_, fields) = self.cache.get(s, |_| {
            // Fields do not depend on the time; `snapshot_of` raises 0 to the
            // last detection, which the server requires.
            let request = proto::ComputeFieldsRequest {
                snapshot: Some(snapshot_of(scenario, s.world, 0.0)),
                gain: true,
                p_r: true,
                observation: true,
                ctarget: true,
            };
            let reply = servers
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .call(async |c| c.compute_fields(request.clone()).await)?;
            Ok(fields_from_reply(reply))
        })?;
        Ok(fields)
    }

    fn latest_fields(&self) -> Option<&FieldSet> {
        self.cache.latest()
    }

    fn route(
        &mut self,
        s: &Situation<'_>,
        sensor: usize,
        goal: Vec2,
    ) -> Result<Option<Vec<Vec2>>, PlanError> {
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
        let reply = self
            .servers()
            .call(async |c| c.plan_path(request.clone()).await)?;
        Ok(reply.found.then(|| reply.path.iter().map(point).collect()))
    }

    fn deploy(
        &mut self,
        s: &Situation<'_>,
        target: u64,
        busy: &[bool],
    ) -> Result<Option<Assignment>, PlanError> {
        // The snapshot's sensors are all sensing: the game's own rule of who
        // may take the task is `busy`, which holds every sensor that a mode
        // would make busy (server.rs, `busy_in_mode`) and more.
        let request = proto::DeployRequest {
            snapshot: Some(snapshot_of(s.scenario, s.world, s.time)),
            target,
            busy: (0..busy.len() as u32)
                .filter(|&j| busy[j as usize])
                .collect(),
        };
        let reply = self
            .servers()
            .call(async |c| c.deploy(request.clone()).await)?;
        let kind = match reply.task() {
            proto::Task::Investigate => TaskKind::Investigate,
            proto::Task::Pursue => TaskKind::Pursue,
            proto::Task::None => return Ok(None),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unreachable_server_is_a_remote_error_naming_it() {
        // A port nobody listens on: bound, then released.
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a loopback port")
            .port();
        let address = format!("http://127.0.0.1:{port}");
        match RemotePlanner::connect(&address) {
            Err(PlanError::Remote { server, code, .. }) => {
                assert_eq!(server, address);
                assert_eq!(code, "Unavailable");
            }
            Err(other) => panic!("expected a remote error, got {other}"),
            Ok(_) => panic!("connected to a closed port"),
        }
    }
}
