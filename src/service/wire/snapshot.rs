//! A scenario as a `WorldSnapshot`: what `marcopolo snapshot` writes and
//! what `RemotePlanner` sends with every request.
//!
//! Every field is set, defaults included, and set so that
//! `convert::scenario_from_snapshot` gives back exactly the scenario's
//! numbers: a game driven through the service must decide as the in-process
//! one does, bit for bit.

use super::enums::ProtoEnum;
use crate::service::proto;
use crate::tracking::Track;
use crate::world::{
    default_half_angle, CoverageParams, GridParams, HeadingPrior, PursuitParams, Scenario, Sensor,
    World,
};

/// The target and time of the world's latest detection, if any.
pub(crate) fn last_detection(world: &World) -> Option<(u64, f64)> {
    world
        .tracks
        .iter()
        .filter_map(|track| track.detections.last().map(|d| (track.target, d.t)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

fn to_point(p: glam::Vec2) -> proto::Point {
    proto::Point { x: p.x, y: p.y }
}

fn to_polygon(p: &crate::world::Polygon) -> proto::Polygon {
    proto::Polygon {
        vertices: p.vertices().iter().map(|&v| to_point(v)).collect(),
    }
}

/// The snapshot of `world` with the scenario's grid, coverage and planning
/// settings (`[reward]`, `[pursuit]`, `[investigation]`), at `time`.
///
/// A time before the world's last detection is raised to it: a scenario
/// file has no clock, and its present is at least its last detection (the
/// service refuses a snapshot whose time comes earlier). So `0.0` means "as
/// of the tracks".
pub fn snapshot_of(scenario: &Scenario, world: &World, time: f64) -> proto::WorldSnapshot {
    let time = last_detection(world).map_or(time, |(_, last)| time.max(last));
    let w = &scenario.plan.reward;
    let (pursuit, investigation) = (scenario.plan.pursuit, scenario.plan.investigation);
    proto::WorldSnapshot {
        area: Some(to_polygon(&world.area)),
        obstacles: world.obstacles.iter().map(to_polygon).collect(),
        comm_zones: world.zones.iter().map(to_polygon).collect(),
        grid: Some(to_grid(&scenario.grid)),
        coverage: Some(to_coverage(&scenario.coverage)),
        sensors: world.sensors.iter().map(to_sensor).collect(),
        tracks: world.tracks.iter().map(to_track).collect(),
        reward: Some(proto::RewardWeights {
            w_r: Some(w.w_r),
            w_s: Some(w.w_s),
            w_d: Some(w.w_d),
            w_d_pursuit: Some(w.w_d_pursuit),
        }),
        time,
        pursuit: Some(to_pursuit(&pursuit)),
        investigation: Some(proto::Investigation {
            sweep_timeout: Some(investigation.sweep_timeout),
            sweep_spacing: Some(investigation.sweep_spacing),
        }),
    }
}

fn to_grid(g: &GridParams) -> proto::Grid {
    proto::Grid {
        cell: g.cell,
        inflation: g.inflation,
        max_memory_mib: Some(g.max_memory_mib),
    }
}

fn to_coverage(c: &CoverageParams) -> proto::Coverage {
    proto::Coverage {
        k: Some(c.k),
        epsilon: Some(c.epsilon),
        n_theta: Some(c.n_theta),
        n_rho: Some(c.n_rho),
        min_area_coverage: c.min_area_coverage,
        ctarget_apex_half_width: c.cone.apex_half_width,
        // Only an override travels: the default is recomputed from ε exactly.
        ctarget_half_angle_deg: (c.cone.half_angle != default_half_angle(c.epsilon))
            // As f64 degrees, which come back as exactly this f32.
            .then(|| (c.cone.half_angle as f64).to_degrees()),
        hypothesis_offsets: Some(c.cone.n_offsets),
        hypothesis_angles: Some(c.cone.n_angles),
        heading_prior: c.heading_prior.map(to_heading_prior),
    }
}

/// Degrees as f64 map back to the f32 radians exactly (the f64 round trip
/// is off by far less than half an f32 step), except where the f32 of a
/// bound lies beyond it: 90° is 1.5707964 in f32, whose degrees exceed 90.
fn to_heading_prior(p: HeadingPrior) -> proto::HeadingPrior {
    let spread = (p.spread as f64).to_degrees();
    let at_bound = p.spread == 90f64.to_radians() as f32;
    proto::HeadingPrior {
        direction_deg: (p.direction as f64).to_degrees(),
        spread_deg: if at_bound { 90.0 } else { spread },
    }
}

/// A sensor as a snapshot carries it: a scenario's sensors have no task, so
/// they are sensing (the game passes who is busy in `DeployRequest.busy`).
fn to_sensor(s: &Sensor) -> proto::Sensor {
    proto::Sensor {
        kind: s.kind.spec().proto,
        position: Some(to_point(s.position)),
        radius: s.radius,
        speed: s.speed,
        mode: proto::SensorMode::Sensing as i32,
    }
}

pub(crate) fn to_track(t: &Track) -> proto::Track {
    proto::Track {
        target: t.target,
        detections: t
            .detections
            .iter()
            .map(|d| proto::Detection {
                t: d.t,
                position: Some(to_point(d.position)),
                sensor: d.sensor as u32,
            })
            .collect(),
    }
}

fn to_pursuit(p: &PursuitParams) -> proto::Pursuit {
    proto::Pursuit {
        strategy: p.strategy.to_proto().into(),
        capture_radius: Some(p.capture_radius),
        capture: p.capture.to_proto().into(),
    }
}
