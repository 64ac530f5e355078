//! Snapshots and scenarios: a scenario as a `WorldSnapshot`, and a snapshot
//! validated back into a scenario.
//!
//! Validation is the scenario format's own: the snapshot's messages become
//! the file's typed structs (`world::scenario_file`, what serde reads a
//! scenario file into) and go through the same validation, so a snapshot
//! and a file are checked by exactly the same code and their errors name the
//! same fields (`sensors[2].radius`, `area.polygon[1].y`, …). Numbers pass
//! as they are, NaN and infinities included, for that validation to refuse
//! by name. Size caps are checked first, before anything is allocated; the
//! snapshot's own `time` last (finite, and not before any track's last
//! detection). This module converts, and checks only what the file format
//! could not express (missing messages, empty polygons, unknown enum values,
//! target ids beyond TOML's i64); it has no range checks of its own.
//!
//! A snapshot has no `[targets]`: the service simulates none, so its
//! scenario has `targets.count = 0` (and a boundary that no target could
//! enter is no reason to refuse it).

use super::proto;
use crate::world::scenario_file::{
    default_hypotheses, CoverageFile, DetectionFile, GridFile, InvestigationFile, PolygonFile,
    PursuitFile, RewardFile, ScenarioFile, SensorFile, TargetsFile, TrackFile,
};
use crate::world::{
    default_half_angle, grid_cells, CaptureRule, CoverageParams, PursuitParams, PursuitStrategy,
    Scenario, ScenarioError, Sensor, SensorKind, Track, World, DEFAULT_MAX_MEMORY_MIB,
};

/// Caps on what one request may ask for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Most grid cells (nx·ny over the area's bounding box).
    pub max_cells: u64,
    /// Most sensors in one snapshot.
    pub max_sensors: usize,
    /// Most tracks in one snapshot.
    pub max_tracks: usize,
    /// Most lines in the line space, N_θ·N_ρ (the default is 360·1024).
    pub max_lines: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_cells: 1 << 20,
            max_sensors: 256,
            max_tracks: 64,
            max_lines: 1 << 22,
        }
    }
}

/// Why a snapshot was refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SnapshotError {
    /// A field is missing or invalid.
    #[error("{field}: {message}")]
    Invalid {
        /// Dotted path of the field.
        field: String,
        /// What is wrong, without the field's name (the message adds it).
        message: String,
    },
    /// A size over the service's caps.
    #[error("{what}: {value} is over the limit of {limit}")]
    TooLarge {
        /// What was counted, in words (`grid cells`, `sensors`, …).
        what: &'static str,
        /// How many the request asked for.
        value: u64,
        /// The cap in force ([`Limits`]).
        limit: u64,
    },
}

impl From<ScenarioError> for SnapshotError {
    fn from(e: ScenarioError) -> Self {
        SnapshotError::Invalid {
            field: e.field().to_string(),
            message: e.problem(),
        }
    }
}

fn invalid(field: &str, message: impl Into<String>) -> SnapshotError {
    SnapshotError::Invalid {
        field: field.into(),
        message: message.into(),
    }
}

/// The area's bounding box as f64 (the snapshot's f32 vertices exactly);
/// `None` if a vertex is not finite (validation names it later).
fn bounding_size(area: &proto::Polygon) -> Option<(f64, f64)> {
    if !area
        .vertices
        .iter()
        .all(|v| v.x.is_finite() && v.y.is_finite())
    {
        return None;
    }
    let (mut lo, mut hi) = ((f64::MAX, f64::MAX), (f64::MIN, f64::MIN));
    for v in &area.vertices {
        lo = (lo.0.min(v.x as f64), lo.1.min(v.y as f64));
        hi = (hi.0.max(v.x as f64), hi.1.max(v.y as f64));
    }
    Some((hi.0 - lo.0, hi.1 - lo.1))
}

fn too_large(what: &'static str, value: u64, limit: u64) -> Result<(), SnapshotError> {
    if value > limit {
        return Err(SnapshotError::TooLarge { what, value, limit });
    }
    Ok(())
}

/// The service's caps on sensors, tracks, lines and cells, before anything
/// is allocated or validated.
fn check_caps(
    s: &proto::WorldSnapshot,
    area: &proto::Polygon,
    grid: &proto::Grid,
    cov: &proto::Coverage,
    limits: &Limits,
) -> Result<(), SnapshotError> {
    let max_sensors = limits.max_sensors as u64;
    too_large("sensors", s.sensors.len() as u64, max_sensors)?;
    too_large("tracks", s.tracks.len() as u64, limits.max_tracks as u64)?;
    too_large(
        "lines (coverage.n_theta x coverage.n_rho)",
        cov.n_theta as u64 * cov.n_rho as u64,
        limits.max_lines,
    )?;
    // A cell that is not a positive number has no count; validation names it.
    let size = bounding_size(area).filter(|_| grid.cell.is_finite() && grid.cell > 0.0);
    if let Some((width, height)) = size {
        let (_, _, cells) = grid_cells(width, height, grid.cell as f64);
        if cells.is_finite() && cells > limits.max_cells as f64 {
            return Err(SnapshotError::TooLarge {
                what: "grid cells",
                value: cells as u64,
                limit: limits.max_cells,
            });
        }
    }
    Ok(())
}

/// Validates a snapshot into a scenario, caps first.
pub fn scenario_from_snapshot(
    s: &proto::WorldSnapshot,
    limits: &Limits,
) -> Result<Scenario, SnapshotError> {
    let area = s.area.as_ref().ok_or_else(|| invalid("area", "missing"))?;
    let grid = s.grid.as_ref().ok_or_else(|| invalid("grid", "missing"))?;
    let cov = s
        .coverage
        .as_ref()
        .ok_or_else(|| invalid("coverage", "missing"))?;
    check_caps(s, area, grid, cov, limits)?;
    if !s.time.is_finite() {
        return Err(ScenarioError::NonFinite {
            field: "time".into(),
            value: s.time,
        }
        .into());
    }
    let scenario = scenario_file(s, area, grid, cov)?.validate()?;
    check_time(s.time, &scenario)?;
    Ok(scenario)
}

/// Not before what the snapshot already knows: feasibility (a sensor's
/// travel time against the target's) counts from `time`.
fn check_time(time: f64, scenario: &Scenario) -> Result<(), SnapshotError> {
    match last_detection(&scenario.world) {
        Some((target, at)) if time < at => Err(invalid(
            "time",
            format!(
                "{time:?} is before the last detection of target {target} (t = {at}); a \
                 snapshot's time is its present"
            ),
        )),
        _ => Ok(()),
    }
}

/// The snapshot as the scenario file it stands for. Refuses what the file
/// format cannot express (missing points, empty polygons, unknown enum
/// values), in the snapshot's order; the values themselves are left to the
/// scenario's validation.
fn scenario_file(
    s: &proto::WorldSnapshot,
    area: &proto::Polygon,
    grid: &proto::Grid,
    cov: &proto::Coverage,
) -> Result<ScenarioFile, SnapshotError> {
    let area = polygon_file(area, "area.polygon")?;
    let obstacles = polygon_files(&s.obstacles, "obstacles")?;
    let comm_zones = polygon_files(&s.comm_zones, "comm_zones")?;
    let sensors = (s.sensors.iter().enumerate())
        .map(|(i, sensor)| sensor_file(sensor, i))
        .collect::<Result<_, _>>()?;
    let tracks = (s.tracks.iter().enumerate())
        .map(|(i, track)| track_file(track, i))
        .collect::<Result<_, _>>()?;
    let pursuit = match &s.pursuit {
        Some(p) => pursuit_file(p)?,
        None => PursuitFile::default(),
    };
    check_target_ids(&s.tracks)?;
    Ok(ScenarioFile {
        area,
        grid: GridFile {
            cell: grid.cell as f64,
            inflation: grid.inflation as f64,
            max_memory_mib: DEFAULT_MAX_MEMORY_MIB,
        },
        coverage: coverage_file(cov),
        obstacles,
        comm_zones,
        sensors,
        tracks,
        reward: s
            .reward
            .as_ref()
            .map_or_else(RewardFile::default, reward_file),
        pursuit,
        investigation: s
            .investigation
            .as_ref()
            .map_or_else(InvestigationFile::default, investigation_file),
        targets: TargetsFile {
            count: Some(0),
            ..TargetsFile::default()
        },
        game: Default::default(),
        noise: Default::default(),
        sensing: Default::default(),
    })
}

fn point(p: &Option<proto::Point>, field: &str) -> Result<[f64; 2], SnapshotError> {
    let p = p.as_ref().ok_or_else(|| invalid(field, "missing"))?;
    Ok([p.x as f64, p.y as f64])
}

fn polygon_file(p: &proto::Polygon, field: &str) -> Result<PolygonFile, SnapshotError> {
    if p.vertices.is_empty() {
        return Err(invalid(field, "polygon has no vertices"));
    }
    Ok(PolygonFile {
        polygon: p
            .vertices
            .iter()
            .map(|v| [v.x as f64, v.y as f64])
            .collect(),
    })
}

/// `obstacles[i].polygon` or `comm_zones[i].polygon` for each of `ps`.
fn polygon_files(ps: &[proto::Polygon], name: &str) -> Result<Vec<PolygonFile>, SnapshotError> {
    (ps.iter().enumerate())
        .map(|(i, p)| polygon_file(p, &format!("{name}[{i}].polygon")))
        .collect()
}

fn coverage_file(cov: &proto::Coverage) -> CoverageFile {
    // proto3 has no "unset" for a uint32: two zeros mean the defaults.
    let hypotheses = if cov.hypothesis_offsets > 0 || cov.hypothesis_angles > 0 {
        [cov.hypothesis_offsets as i64, cov.hypothesis_angles as i64]
    } else {
        default_hypotheses()
    };
    CoverageFile {
        k: cov.k as i64,
        epsilon: cov.epsilon as f64,
        n_theta: cov.n_theta as i64,
        n_rho: cov.n_rho as i64,
        min_area_coverage: cov.min_area_coverage as f64,
        ctarget_apex_half_width: cov.ctarget_apex_half_width.map(f64::from),
        ctarget_half_angle_deg: cov.ctarget_half_angle_deg.map(f64::from),
        hypotheses,
        heading_prior: None,
    }
}

fn sensor_file(sensor: &proto::Sensor, i: usize) -> Result<SensorFile, SnapshotError> {
    let Some(kind) = SensorKind::from_proto(sensor.kind) else {
        let names: Vec<String> = SensorKind::ALL
            .iter()
            .filter_map(|k| proto::SensorKind::try_from(k.spec().proto).ok())
            .map(|k| k.as_str_name().to_string())
            .collect();
        return Err(invalid(
            &format!("sensors[{i}].kind"),
            format!("must be one of {}", names.join(", ")),
        ));
    };
    Ok(SensorFile {
        kind,
        position: point(&sensor.position, &format!("sensors[{i}].position"))?,
        radius: sensor.radius as f64,
        speed: sensor.speed as f64,
    })
}

fn track_file(track: &proto::Track, i: usize) -> Result<TrackFile, SnapshotError> {
    let detections = (track.detections.iter().enumerate())
        .map(|(d, det)| {
            let field = format!("tracks[{i}].detections[{d}].position");
            Ok(DetectionFile {
                t: det.t,
                position: point(&det.position, &field)?,
                sensor: det.sensor as i64,
            })
        })
        .collect::<Result<_, SnapshotError>>()?;
    Ok(TrackFile {
        target: track.target,
        detections,
    })
}

/// A target id a scenario file can hold: TOML integers are i64, so a file
/// cannot name a larger one, and neither may a snapshot.
fn check_target_ids(tracks: &[proto::Track]) -> Result<(), SnapshotError> {
    match tracks.iter().position(|t| t.target > i64::MAX as u64) {
        Some(i) => Err(invalid(
            &format!("tracks[{i}].target"),
            format!(
                "{} is over the largest target id, {}",
                tracks[i].target,
                i64::MAX
            ),
        )),
        None => Ok(()),
    }
}

fn reward_file(w: &proto::RewardWeights) -> RewardFile {
    RewardFile {
        w_r: Some(w.w_r as f64),
        w_s: Some(w.w_s as f64),
        w_d: Some(w.w_d as f64),
        w_d_pursuit: Some(w.w_d_pursuit as f64),
    }
}

fn pursuit_file(p: &proto::Pursuit) -> Result<PursuitFile, SnapshotError> {
    let strategy = match proto::PursuitStrategy::try_from(p.strategy) {
        Ok(proto::PursuitStrategy::Unspecified | proto::PursuitStrategy::Paper) => {
            PursuitStrategy::Paper
        }
        Ok(proto::PursuitStrategy::Intercept) => PursuitStrategy::Intercept,
        Err(_) => {
            return Err(invalid(
                "pursuit.strategy",
                "must be PURSUIT_STRATEGY_PAPER or PURSUIT_STRATEGY_INTERCEPT",
            ))
        }
    };
    let capture = match proto::CaptureRule::try_from(p.capture) {
        Ok(proto::CaptureRule::Any) => CaptureRule::Any,
        Ok(proto::CaptureRule::Observed) => CaptureRule::Observed,
        Err(_) => {
            return Err(invalid(
                "pursuit.capture",
                "must be CAPTURE_RULE_ANY or CAPTURE_RULE_OBSERVED",
            ))
        }
    };
    Ok(PursuitFile {
        strategy: Some(strategy),
        capture_radius: Some(p.capture_radius as f64),
        capture: Some(capture),
    })
}

fn investigation_file(inv: &proto::Investigation) -> InvestigationFile {
    InvestigationFile {
        sweep_timeout: Some(inv.sweep_timeout as f64),
        sweep_spacing: Some(inv.sweep_spacing as f64),
    }
}

/// The latest detection time of `world`'s tracks (`None` without one).
/// The target and time of the world's latest detection, if any.
fn last_detection(world: &World) -> Option<(u64, f64)> {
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
        grid: Some(proto::Grid {
            cell: scenario.grid.cell,
            inflation: scenario.grid.inflation,
        }),
        coverage: Some(to_coverage(&scenario.coverage)),
        sensors: world.sensors.iter().map(to_sensor).collect(),
        tracks: world.tracks.iter().map(to_track).collect(),
        reward: Some(proto::RewardWeights {
            w_r: w.w_r,
            w_s: w.w_s,
            w_d: w.w_d,
            w_d_pursuit: w.w_d_pursuit,
        }),
        time,
        pursuit: Some(to_pursuit(&pursuit)),
        investigation: Some(proto::Investigation {
            sweep_timeout: investigation.sweep_timeout,
            sweep_spacing: investigation.sweep_spacing,
        }),
    }
}

fn to_coverage(c: &CoverageParams) -> proto::Coverage {
    proto::Coverage {
        k: c.k,
        epsilon: c.epsilon,
        n_theta: c.n_theta,
        n_rho: c.n_rho,
        min_area_coverage: c.min_area_coverage,
        ctarget_apex_half_width: c.cone.apex_half_width,
        // Only an override travels: the default is recomputed from ε exactly.
        ctarget_half_angle_deg: (c.cone.half_angle != default_half_angle(c.epsilon))
            .then(|| c.cone.half_angle.to_degrees()),
        hypothesis_offsets: c.cone.n_offsets,
        hypothesis_angles: c.cone.n_angles,
    }
}

/// A sensor as a snapshot carries it: a scenario's sensors are sensing.
fn to_sensor(s: &Sensor) -> proto::Sensor {
    proto::Sensor {
        kind: s.kind.spec().proto,
        position: Some(to_point(s.position)),
        radius: s.radius,
        speed: s.speed,
        mode: proto::SensorMode::Sensing as i32,
    }
}

pub(super) fn to_track(t: &Track) -> proto::Track {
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
        strategy: match p.strategy {
            PursuitStrategy::Paper => proto::PursuitStrategy::Paper,
            PursuitStrategy::Intercept => proto::PursuitStrategy::Intercept,
        }
        .into(),
        capture_radius: p.capture_radius,
        capture: match p.capture {
            CaptureRule::Any => proto::CaptureRule::Any,
            CaptureRule::Observed => proto::CaptureRule::Observed,
        }
        .into(),
    }
}
