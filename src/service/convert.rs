//! Snapshots and scenarios: a scenario as a `WorldSnapshot`, and a snapshot
//! validated back into a scenario.
//!
//! Validation is the scenario format's own: the snapshot is written out as
//! scenario TOML and parsed with [`Scenario::from_toml_str`], so a snapshot
//! and a file are checked by exactly the same code and their errors name the
//! same fields (`sensors[2].radius`, `area.polygon`, …). Size caps are
//! checked first, before anything is allocated; the snapshot's own `time`
//! last (finite, and not before any track's last detection).
//!
//! A snapshot has no `[targets]`: the service simulates none, so its
//! scenario has `targets.count = 0` (and a boundary that no target could
//! enter is no reason to refuse it).

use super::proto;
use crate::world::{CaptureRule, PursuitStrategy, Scenario, ScenarioError, World};
use std::fmt::Write as _;

/// Caps on what one request may ask for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Most grid cells.
    pub max_cells: u64,
    /// Most sensors.
    pub max_sensors: usize,
    /// Most tracks.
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
    #[error("{message}")]
    Invalid {
        /// Dotted path of the field.
        field: String,
        /// What is wrong, the field named first.
        message: String,
    },
    /// A size over the service's caps.
    #[error("{what}: {value} is over the limit of {limit}")]
    TooLarge {
        /// What was counted.
        what: &'static str,
        /// How many.
        value: u64,
        /// The cap.
        limit: u64,
    },
}

impl From<ScenarioError> for SnapshotError {
    fn from(e: ScenarioError) -> Self {
        let field = e.field().to_string();
        SnapshotError::Invalid {
            field,
            message: e.to_string(),
        }
    }
}

fn invalid(field: &str, message: &str) -> SnapshotError {
    invalid_owned(field, message.to_string())
}

fn invalid_owned(field: &str, message: String) -> SnapshotError {
    SnapshotError::Invalid {
        field: field.into(),
        message: format!("{field}: {message}"),
    }
}

/// A float as TOML writes it (nan and inf survive, to be rejected by name).
fn num(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else {
        format!("{x:?}")
    }
}

fn point(p: &Option<proto::Point>, field: &str) -> Result<String, SnapshotError> {
    let p = p.as_ref().ok_or_else(|| invalid(field, "missing"))?;
    Ok(format!("[{}, {}]", num(p.x as f64), num(p.y as f64)))
}

fn polygon(p: &proto::Polygon, field: &str) -> Result<String, SnapshotError> {
    let pts: Vec<String> = p
        .vertices
        .iter()
        .map(|v| format!("[{}, {}]", num(v.x as f64), num(v.y as f64)))
        .collect();
    if pts.is_empty() {
        return Err(invalid(field, "polygon has no vertices"));
    }
    Ok(format!("[{}]", pts.join(", ")))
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
    if s.sensors.len() > limits.max_sensors {
        return Err(SnapshotError::TooLarge {
            what: "sensors",
            value: s.sensors.len() as u64,
            limit: limits.max_sensors as u64,
        });
    }
    if s.tracks.len() > limits.max_tracks {
        return Err(SnapshotError::TooLarge {
            what: "tracks",
            value: s.tracks.len() as u64,
            limit: limits.max_tracks as u64,
        });
    }
    let lines = cov.n_theta as u64 * cov.n_rho as u64;
    if lines > limits.max_lines {
        return Err(SnapshotError::TooLarge {
            what: "lines (coverage.n_theta x coverage.n_rho)",
            value: lines,
            limit: limits.max_lines,
        });
    }
    // Cells from the area's bounding box, before any allocation.
    if grid.cell.is_finite()
        && grid.cell > 0.0
        && area
            .vertices
            .iter()
            .all(|v| v.x.is_finite() && v.y.is_finite())
    {
        let (mut lo, mut hi) = ((f64::MAX, f64::MAX), (f64::MIN, f64::MIN));
        for v in &area.vertices {
            lo = (lo.0.min(v.x as f64), lo.1.min(v.y as f64));
            hi = (hi.0.max(v.x as f64), hi.1.max(v.y as f64));
        }
        let cells = ((hi.0 - lo.0) / grid.cell as f64).ceil().max(1.0)
            * ((hi.1 - lo.1) / grid.cell as f64).ceil().max(1.0);
        if cells.is_finite() && cells > limits.max_cells as f64 {
            return Err(SnapshotError::TooLarge {
                what: "grid cells",
                value: cells as u64,
                limit: limits.max_cells,
            });
        }
    }
    if !s.time.is_finite() {
        return Err(invalid_owned(
            "time",
            format!("{} is not a finite number", num(s.time)),
        ));
    }
    let mut t = String::new();
    let _ = writeln!(t, "[area]\npolygon = {}", polygon(area, "area.polygon")?);
    let _ = writeln!(t, "[targets]\ncount = 0");
    let _ = writeln!(
        t,
        "[grid]\ncell = {}\ninflation = {}",
        num(grid.cell as f64),
        num(grid.inflation as f64)
    );
    let _ = writeln!(
        t,
        "[coverage]\nk = {}\nepsilon = {}\nn_theta = {}\nn_rho = {}\nmin_area_coverage = {}",
        cov.k,
        num(cov.epsilon as f64),
        cov.n_theta,
        cov.n_rho,
        num(cov.min_area_coverage as f64)
    );
    if let Some(a) = cov.ctarget_apex_half_width {
        let _ = writeln!(t, "ctarget_apex_half_width = {}", num(a as f64));
    }
    if let Some(b) = cov.ctarget_half_angle_deg {
        let _ = writeln!(t, "ctarget_half_angle_deg = {}", num(b as f64));
    }
    if cov.hypothesis_offsets > 0 || cov.hypothesis_angles > 0 {
        let _ = writeln!(
            t,
            "hypotheses = [{}, {}]",
            cov.hypothesis_offsets, cov.hypothesis_angles
        );
    }
    for (i, o) in s.obstacles.iter().enumerate() {
        let _ = writeln!(
            t,
            "[[obstacles]]\npolygon = {}",
            polygon(o, &format!("obstacles[{i}].polygon"))?
        );
    }
    for (i, z) in s.comm_zones.iter().enumerate() {
        let _ = writeln!(
            t,
            "[[comm_zones]]\npolygon = {}",
            polygon(z, &format!("comm_zones[{i}].polygon"))?
        );
    }
    for (i, sensor) in s.sensors.iter().enumerate() {
        let kind = match proto::SensorKind::try_from(sensor.kind) {
            Ok(proto::SensorKind::Ugv) => "ugv",
            Ok(proto::SensorKind::Uav) => "uav",
            _ => {
                return Err(invalid(
                    &format!("sensors[{i}].kind"),
                    "must be SENSOR_KIND_UGV or SENSOR_KIND_UAV",
                ))
            }
        };
        let _ = writeln!(
            t,
            "[[sensors]]\nkind = \"{kind}\"\nposition = {}\nradius = {}\nspeed = {}",
            point(&sensor.position, &format!("sensors[{i}].position"))?,
            num(sensor.radius as f64),
            num(sensor.speed as f64)
        );
    }
    for (i, track) in s.tracks.iter().enumerate() {
        let dets: Vec<String> = track
            .detections
            .iter()
            .enumerate()
            .map(|(d, det)| {
                Ok(format!(
                    "{{ t = {}, position = {}, sensor = {} }}",
                    num(det.t),
                    point(
                        &det.position,
                        &format!("tracks[{i}].detections[{d}].position")
                    )?,
                    det.sensor
                ))
            })
            .collect::<Result<_, SnapshotError>>()?;
        let _ = writeln!(
            t,
            "[[tracks]]\ntarget = {}\ndetections = [{}]",
            track.target,
            dets.join(", ")
        );
    }
    if let Some(w) = &s.reward {
        let _ = writeln!(
            t,
            "[reward]\nw_r = {}\nw_s = {}\nw_d = {}\nw_d_pursuit = {}",
            num(w.w_r as f64),
            num(w.w_s as f64),
            num(w.w_d as f64),
            num(w.w_d_pursuit as f64)
        );
    }
    if let Some(p) = &s.pursuit {
        let strategy = match proto::PursuitStrategy::try_from(p.strategy) {
            Ok(proto::PursuitStrategy::Unspecified | proto::PursuitStrategy::Paper) => "paper",
            Ok(proto::PursuitStrategy::Intercept) => "intercept",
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
        let _ = writeln!(
            t,
            "[pursuit]\nstrategy = \"{strategy}\"\ncapture_radius = {}\ncapture = \"{}\"",
            num(p.capture_radius as f64),
            capture.name()
        );
    }
    if let Some(inv) = &s.investigation {
        let _ = writeln!(
            t,
            "[investigation]\nsweep_timeout = {}\nsweep_spacing = {}",
            num(inv.sweep_timeout as f64),
            num(inv.sweep_spacing as f64)
        );
    }
    let scenario = Scenario::from_toml_str(&t, "snapshot")?;
    // Not before what the snapshot already knows: feasibility (a sensor's
    // travel time against the target's) counts from `time`.
    let last = scenario
        .world
        .tracks
        .iter()
        .filter_map(|track| track.detections.last().map(|d| (track.target, d.t)))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    if let Some((target, at)) = last {
        if s.time < at {
            return Err(invalid_owned(
                "time",
                format!(
                    "{} is before the last detection of target {target} (t = {at}); a \
                     snapshot's time is its present",
                    num(s.time)
                ),
            ));
        }
    }
    Ok(scenario)
}

/// The latest detection time of `world`'s tracks (`None` without one).
fn last_detection(world: &World) -> Option<f64> {
    world
        .tracks
        .iter()
        .filter_map(|t| t.detections.last().map(|d| d.t))
        .max_by(f64::total_cmp)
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
    let time = last_detection(world).map_or(time, |last| time.max(last));
    let c = &scenario.coverage;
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
        coverage: Some(proto::Coverage {
            k: c.k,
            epsilon: c.epsilon,
            n_theta: c.n_theta,
            n_rho: c.n_rho,
            min_area_coverage: c.min_area_coverage,
            ctarget_apex_half_width: c.cone.apex_half_width,
            // Only an override travels: the default is recomputed from ε exactly.
            ctarget_half_angle_deg: (c.cone.half_angle
                != crate::world::default_half_angle(c.epsilon))
            .then(|| c.cone.half_angle.to_degrees()),
            hypothesis_offsets: c.cone.n_offsets,
            hypothesis_angles: c.cone.n_angles,
        }),
        sensors: world
            .sensors
            .iter()
            .map(|s| proto::Sensor {
                kind: s.kind.spec().proto,
                position: Some(to_point(s.position)),
                radius: s.radius,
                speed: s.speed,
                mode: proto::SensorMode::Sensing as i32,
            })
            .collect(),
        tracks: world
            .tracks
            .iter()
            .map(|t| proto::Track {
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
            })
            .collect(),
        reward: Some(proto::RewardWeights {
            w_r: w.w_r,
            w_s: w.w_s,
            w_d: w.w_d,
            w_d_pursuit: w.w_d_pursuit,
        }),
        time,
        pursuit: Some(proto::Pursuit {
            strategy: match pursuit.strategy {
                PursuitStrategy::Paper => proto::PursuitStrategy::Paper,
                PursuitStrategy::Intercept => proto::PursuitStrategy::Intercept,
            }
            .into(),
            capture_radius: pursuit.capture_radius,
            capture: match pursuit.capture {
                CaptureRule::Any => proto::CaptureRule::Any,
                CaptureRule::Observed => proto::CaptureRule::Observed,
            }
            .into(),
        }),
        investigation: Some(proto::Investigation {
            sweep_timeout: investigation.sweep_timeout,
            sweep_spacing: investigation.sweep_spacing,
        }),
    }
}
