//! A [`Planner`] that asks a marcopolo server: what `sim --server` and
//! `batch --server` use. Fields come from `ComputeFields`, routes from
//! `PlanPath` (by length) and deployments from `Deploy`, so the client
//! computes nothing itself.
//!
//! The server runs the very same code as a local game, so fields come back
//! bit for bit and the decisions are the same. A map refresh asks only for
//! what the game reads of its fields: the gain (placement, the trace's and
//! the rendering's heat maps) with P_S^k and the area coverage, and P_R
//! only when asked to ([`RemotePlanner::asking_p_r`]); the C-target and
//! observation masks never (deployments are planned on the server). They
//! come as little-endian bytes. This is not a field backend: the service
//! takes world snapshots, not plain-data problems.

use super::options::RemoteOptions;
use super::servers::Servers;
use crate::fields::{FieldSet, Layout, FIELDS};
use crate::plan::task::{Assignment, TaskKind};
use crate::plan::{FieldCache, PlanError, Planner, Situation};
use crate::service::proto;
use crate::service::wire::enums::ProtoEnum;
use crate::service::wire::field_encoding::values_of;
use crate::service::wire::field_table::WIRE_FIELDS;
use crate::service::wire::snapshot::snapshot_of;
use glam::Vec2;
use std::sync::{Arc, Mutex, MutexGuard};

/// Planning over gRPC.
pub struct RemotePlanner {
    /// Shared with the planner's siblings ([`RemotePlanner::sibling`]).
    servers: Arc<Mutex<Servers>>,
    /// The servers' URLs, comma-separated, for errors found in a reply.
    label: String,
    cache: FieldCache,
    ask_p_r: bool,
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
            label: options.servers.join(","),
            cache: FieldCache::default(),
            ask_p_r: false,
        })
    }

    /// Whether field refreshes also bring P_R (off by default): what the
    /// trace's field records (`sim --trace-fields`) and a rendering of P_R
    /// need. Without it the fields' `p_r` is empty and `n_tracks` 0, and
    /// their `ctarget` and `observation` are empty either way.
    pub fn asking_p_r(mut self, ask: bool) -> RemotePlanner {
        self.ask_p_r = ask;
        self
    }

    /// A planner over the same connections with a cache of its own, for
    /// another game: a batch connects once per worker instead of once per
    /// run, and keeps what it learnt of a server that went away.
    pub fn sibling(&self) -> RemotePlanner {
        RemotePlanner {
            servers: self.servers.clone(),
            label: self.label.clone(),
            cache: FieldCache::default(),
            ask_p_r: self.ask_p_r,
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

/// What a refresh asks for: the gain, P_R if `p_r`, as little-endian bytes.
fn fields_request(snapshot: proto::WorldSnapshot, p_r: bool) -> proto::ComputeFieldsRequest {
    let mut request = proto::ComputeFieldsRequest {
        snapshot: Some(snapshot),
        encoding: proto::FieldEncoding::LittleEndian.into(),
        ..Default::default()
    };
    for wire in WIRE_FIELDS {
        (wire.ask)(
            &mut request,
            wire.name == "gain" || (p_r && wire.name == "p_r"),
        );
    }
    request
}

/// What a reply must hold for the situation it answers: the client's own
/// grid and sensor count, so that nothing downstream indexes past a field.
#[derive(Debug, Clone, Copy)]
struct Expected {
    nx: usize,
    ny: usize,
    n_sensors: usize,
}

/// The fields of `world` from `ComputeFields`; `Err` names the field whose
/// values are malformed or do not fit `expected` (a server of another
/// build, or no marcopolo server at all, must not make the game panic).
fn fields_from_reply(
    reply: proto::ComputeFieldsResponse,
    expected: Expected,
) -> Result<FieldSet, String> {
    let (nx, ny) = (reply.nx as usize, reply.ny as usize);
    if (nx, ny) != (expected.nx, expected.ny) {
        return Err(format!(
            "nx, ny: the reply's grid is {nx} × {ny} cells, this client's {} × {}",
            expected.nx, expected.ny
        ));
    }
    let per_sensor = nx * ny;
    let mut fields = FieldSet {
        nx,
        ny,
        n_sensors: expected.n_sensors,
        n_tracks: 0,
        p_track_k: reply.p_track_k,
        area_coverage: reply.area_coverage,
        gain: Vec::new(),
        p_r: Vec::new(),
        ctarget: Vec::new(),
        observation: Vec::new(),
    };
    let mut reply = reply;
    let mut tracks: Option<usize> = None;
    for (spec, wire) in FIELDS.iter().zip(WIRE_FIELDS) {
        let Some(field) = (wire.take)(&mut reply) else {
            continue;
        };
        let values = values_of(field).map_err(|e| format!("{}: {e}", spec.name))?;
        let per_track = expected.n_sensors * per_sensor;
        let fits = match spec.layout {
            Layout::PerSensor => values.len() == per_track,
            Layout::PerTrackSensor => {
                let n = values.len().checked_div(per_track).unwrap_or(0);
                let whole = per_track == 0 || values.len() % per_track == 0;
                whole && *tracks.get_or_insert(n) == n
            }
        };
        if !fits {
            let whole = match spec.layout {
                Layout::PerSensor => "",
                Layout::PerTrackSensor => "a whole number of tracks (the same for every field) × ",
            };
            return Err(format!(
                "{}: {} values, expected {whole}{} sensors × {per_sensor} cells",
                spec.name,
                values.len(),
                expected.n_sensors
            ));
        }
        spec.put_f32(&mut fields, values);
    }
    if fields.gain.len() != expected.n_sensors * per_sensor {
        return Err(format!(
            "gain: {} values, expected {} sensors × {per_sensor} cells",
            fields.gain.len(),
            expected.n_sensors
        ));
    }
    fields.n_tracks = tracks.unwrap_or(0);
    Ok(fields)
}

impl Planner for RemotePlanner {
    fn name(&self) -> &str {
        "remote"
    }

    fn fields(&mut self, s: &Situation<'_>) -> Result<&FieldSet, PlanError> {
        let (servers, label) = (&self.servers, &self.label);
        let (scenario, ask_p_r) = (s.scenario, self.ask_p_r);
        let (_, fields) = self.cache.get(s, |_| {
            // Fields do not depend on the time; `snapshot_of` raises 0 to the
            // last detection, which the server requires.
            let request = fields_request(snapshot_of(scenario, s.world, 0.0), ask_p_r);
            let reply = servers
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .call(async |c| c.compute_fields(request.clone()).await)?;
            let expected = Expected {
                nx: s.grid.shape.nx,
                ny: s.grid.shape.ny,
                n_sensors: s.world.sensors.len(),
            };
            fields_from_reply(reply, expected).map_err(|message| PlanError::Remote {
                server: label.clone(),
                code: "Internal".into(),
                message: format!("malformed ComputeFields reply: {message}"),
            })
        })?;
        Ok(fields)
    }

    fn latest_fields(&self) -> Option<&FieldSet> {
        self.cache.latest()
    }

    fn latest_problem(&self) -> Option<&crate::fields::FieldProblem> {
        self.cache.latest_problem()
    }

    fn idle_moves(
        &mut self,
        s: &Situation<'_>,
        idle: &[usize],
        reach: &[f32],
    ) -> Result<Vec<crate::plan::climb::IdleMove>, PlanError> {
        // The climb reads P_R: from now on it travels, and fields cached
        // without it are fetched again.
        if !self.ask_p_r {
            self.ask_p_r = true;
            self.cache = FieldCache::default();
        }
        crate::plan::planner::climb_on_fields(self, s, idle, reach)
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
        // TASK_NONE (0): nobody is deployed.
        let Ok(kind) = TaskKind::from_wire(reply.task) else {
            return Ok(None);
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
    fn a_refresh_asks_for_the_gain_in_little_endian_bytes_and_no_masks() {
        for p_r in [false, true] {
            let request = fields_request(proto::WorldSnapshot::default(), p_r);
            assert!(request.gain);
            assert_eq!(request.p_r, p_r);
            assert!(!request.observation && !request.ctarget);
            assert_eq!(request.encoding(), proto::FieldEncoding::LittleEndian);
        }
    }

    fn reply(nx: u32, ny: u32, gain: usize, p_r: usize) -> proto::ComputeFieldsResponse {
        let field = |n: usize| proto::Field {
            values: vec![0.5; n],
            ..Default::default()
        };
        proto::ComputeFieldsResponse {
            nx,
            ny,
            gain: Some(field(gain)),
            p_r: Some(field(p_r)),
            ..Default::default()
        }
    }

    #[test]
    fn a_reply_that_does_not_fit_the_clients_grid_and_sensors_is_an_error_naming_the_field() {
        let expected = Expected {
            nx: 4,
            ny: 3,
            n_sensors: 2,
        };
        let fields = fields_from_reply(reply(4, 3, 24, 48), expected).expect("a fitting reply");
        assert_eq!((fields.n_sensors, fields.n_tracks), (2, 2));
        let refused = |r| fields_from_reply(r, expected).expect_err("a misfit reply");
        assert!(refused(reply(3, 4, 24, 0)).starts_with("nx, ny:"));
        assert!(refused(reply(4, 3, 12, 0)).starts_with("gain:"));
        assert!(refused(reply(4, 3, 25, 0)).starts_with("gain:"));
        assert!(refused(reply(4, 3, 24, 30)).starts_with("p_r:"));
        // Masks come back as masks, and every per-track field must count
        // the same tracks.
        let mut with_masks = reply(4, 3, 24, 48);
        with_masks.ctarget = Some(proto::Field {
            values: (0..48).map(|i| (i % 3 == 0) as u8 as f32).collect(),
            ..Default::default()
        });
        let fields = fields_from_reply(with_masks.clone(), expected).unwrap();
        assert_eq!(fields.ctarget.iter().filter(|&&b| b == 1).count(), 16);
        with_masks.ctarget.as_mut().unwrap().values.truncate(24);
        assert!(refused(with_masks).starts_with("ctarget:"));
    }

    #[test]
    fn an_unreachable_server_is_no_server_naming_it() {
        // A port nobody listens on: bound, then released.
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a loopback port")
            .port();
        let address = format!("http://127.0.0.1:{port}");
        match RemotePlanner::connect(&address) {
            Err(e @ PlanError::NoServer { .. }) => {
                let text = e.to_string();
                assert!(
                    text.starts_with(&format!("no marcopolo server at {address} (")),
                    "{text}"
                );
                assert!(text.to_lowercase().contains("refused"), "{text}");
            }
            Err(other) => panic!("expected no server, got {other}"),
            Ok(_) => panic!("connected to a closed port"),
        }
    }
}
