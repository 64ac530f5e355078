//! Snapshots into scenarios: a `WorldSnapshot` validated into a
//! [`Scenario`] (the way back is `snapshot.rs`).
//!
//! Validation is the scenario format's own: the snapshot's messages become
//! the file's typed structs (`world::scenario_file`, what serde reads a
//! scenario file into) and go through the same validation, so a snapshot
//! and a file are checked by exactly the same code. A field left unset
//! takes the file's default, field by field, exactly as a key left out of a
//! file does. Errors name the snapshot's fields in the proto's words
//! ([`snapshot_field`]: `area.vertices[1].y` where the file says
//! `area.polygon[1].y`). Numbers pass as they are, NaN and infinities
//! included, for that validation to refuse by name. Size caps are checked
//! first, before anything is allocated (`limits.rs`); the snapshot's own
//! `time` last (finite, and not before any track's last detection). This
//! module converts, and checks only what the file format could not express
//! (missing messages, empty polygons, unknown enum values, target ids beyond
//! TOML's i64); it has no range checks of its own.
//!
//! A snapshot has no `[targets]`: the service simulates none, so its
//! scenario has `targets.count = 0` (and a boundary that no target could
//! enter is no reason to refuse it). A game's scenario
//! ([`game_scenario_from_snapshot`]) takes those sections from the
//! settings beside the snapshot (`game_settings.rs`), through the same
//! validation.

use super::enums::ProtoEnum;
use super::game_settings::GameSections;
use super::limits::{check_caps, Limits, Sizes};
use super::snapshot::last_detection;
use super::snapshot_error::invalid;
use super::snapshot_error::SnapshotError;
use crate::service::proto;
use crate::world::scenario_file::{
    default_epsilon, default_hypotheses, default_k, default_n_rho, default_n_theta, CoverageFile,
    DetectionFile, GridFile, HeadingPriorFile, InvestigationFile, PolygonFile, PursuitFile,
    RewardFile, ScenarioFile, SensorFile, TargetsFile, TrackFile,
};
use crate::world::{
    CaptureRule, PursuitStrategy, Scenario, ScenarioError, SensorKind, DEFAULT_MAX_MEMORY_MIB,
};

/// Validates a snapshot into a scenario, caps first.
pub fn scenario_from_snapshot(
    s: &proto::WorldSnapshot,
    limits: &Limits,
) -> Result<Scenario, SnapshotError> {
    scenario_with(s, limits, |_| Ok(()))
}

/// A game's scenario: the snapshot's world with the game `sections`
/// (`game_settings.rs`). The snapshot's tracks, like a file's `[[tracks]]`,
/// play no part in a game (its team starts knowing none), as in `sim`.
pub(crate) fn game_scenario_from_snapshot(
    s: &proto::WorldSnapshot,
    sections: GameSections,
    limits: &Limits,
) -> Result<Scenario, SnapshotError> {
    let mut sections = Some(sections);
    scenario_with(s, limits, move |file| {
        let g = sections.take().expect("called once");
        file.targets = g.targets;
        file.game = g.game;
        file.noise = g.noise;
        file.sensing = g.sensing;
        Ok(())
    })
}

fn scenario_with(
    s: &proto::WorldSnapshot,
    limits: &Limits,
    patch: impl FnOnce(&mut ScenarioFile) -> Result<(), SnapshotError>,
) -> Result<Scenario, SnapshotError> {
    let area = s.area.as_ref().ok_or_else(|| invalid("area", "missing"))?;
    let grid = s
        .grid
        .as_ref()
        .ok_or_else(|| invalid("grid", "missing (it needs at least `cell`)"))?;
    let grid = grid_file(grid);
    let coverage = coverage_file(s.coverage.as_ref());
    let sizes = Sizes {
        area,
        cell: grid.cell as f32,
        max_memory_mib: grid.max_memory_mib,
        // Non-negative: they come from u32s.
        n_theta: coverage.n_theta as u64,
        n_rho: coverage.n_rho as u64,
    };
    check_caps(s, &sizes, limits)?;
    if !s.time.is_finite() {
        return Err(ScenarioError::NonFinite {
            field: "time".into(),
            value: s.time,
        }
        .into());
    }
    let mut file = scenario_file(s, area, grid, coverage)?;
    patch(&mut file)?;
    let scenario = file.validate()?;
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
    grid: GridFile,
    coverage: CoverageFile,
) -> Result<ScenarioFile, SnapshotError> {
    let area = polygon_file(area, "area.vertices")?;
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
        grid,
        coverage,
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

fn grid_file(grid: &proto::Grid) -> GridFile {
    GridFile {
        cell: grid.cell as f64,
        inflation: grid.inflation as f64,
        max_memory_mib: grid.max_memory_mib.unwrap_or(DEFAULT_MAX_MEMORY_MIB),
    }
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

/// `obstacles[i].vertices` or `comm_zones[i].vertices` for each of `ps`.
fn polygon_files(ps: &[proto::Polygon], name: &str) -> Result<Vec<PolygonFile>, SnapshotError> {
    (ps.iter().enumerate())
        .map(|(i, p)| polygon_file(p, &format!("{name}[{i}].vertices")))
        .collect()
}

/// `[coverage]`, each unset field (or the whole message) the file's default.
fn coverage_file(cov: Option<&proto::Coverage>) -> CoverageFile {
    let unset = proto::Coverage::default();
    let cov = cov.unwrap_or(&unset);
    let [offsets, angles] = default_hypotheses();
    CoverageFile {
        k: cov.k.map_or_else(default_k, i64::from),
        epsilon: cov.epsilon.map_or_else(default_epsilon, f64::from),
        n_theta: cov.n_theta.map_or_else(default_n_theta, i64::from),
        n_rho: cov.n_rho.map_or_else(default_n_rho, i64::from),
        min_area_coverage: cov.min_area_coverage as f64,
        ctarget_apex_half_width: cov.ctarget_apex_half_width.map(f64::from),
        ctarget_half_angle_deg: cov.ctarget_half_angle_deg,
        hypotheses: [
            cov.hypothesis_offsets.map_or(offsets, i64::from),
            cov.hypothesis_angles.map_or(angles, i64::from),
        ],
        heading_prior: cov.heading_prior.as_ref().map(|p| HeadingPriorFile {
            direction_deg: p.direction_deg,
            spread_deg: p.spread_deg,
        }),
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
    if proto::SensorMode::try_from(sensor.mode).is_err() {
        return Err(invalid(
            &format!("sensors[{i}].mode"),
            format!("unknown sensor mode {}", sensor.mode),
        ));
    }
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
        w_r: w.w_r.map(f64::from),
        w_s: w.w_s.map(f64::from),
        w_d: w.w_d.map(f64::from),
        w_d_pursuit: w.w_d_pursuit.map(f64::from),
    }
}

fn pursuit_file(p: &proto::Pursuit) -> Result<PursuitFile, SnapshotError> {
    let strategy =
        PursuitStrategy::from_wire(p.strategy).map_err(|m| invalid("pursuit.strategy", m))?;
    let capture = CaptureRule::from_wire(p.capture).map_err(|m| invalid("pursuit.capture", m))?;
    Ok(PursuitFile {
        strategy: Some(strategy),
        capture_radius: p.capture_radius.map(f64::from),
        capture: Some(capture),
    })
}

fn investigation_file(inv: &proto::Investigation) -> InvestigationFile {
    InvestigationFile {
        sweep_timeout: inv.sweep_timeout.map(f64::from),
        sweep_spacing: inv.sweep_spacing.map(f64::from),
    }
}
