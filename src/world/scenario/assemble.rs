//! The one validation of a scenario, from a file or a snapshot: the file
//! format's structs checked field by field (each error naming its field)
//! and assembled into a [`Scenario`].

use super::error::ScenarioError;
use super::file::{self, PolygonFile, ScenarioFile, SensorFile, TrackFile};
use super::validate::{finite, point, positive};
use super::validated::Scenario;
use super::{budget, game_params, plan_params};
use crate::tracking::{Detection, Track};
use crate::world::{EntryStretches, Polygon, Sensor, World};

/// An obstacle vertex this close outside the area (m) still counts as on
/// its boundary, so that an obstacle touching ∂S is not refused for the
/// rounding of its vertices to f32.
const ON_BOUNDARY: f32 = 1e-4;

impl ScenarioFile {
    /// The one validation of a scenario, from a file or a snapshot.
    pub(crate) fn validate(self) -> Result<Scenario, ScenarioError> {
        let (area, obstacles, zones) = self.geometry()?;
        let grid = self.grid.validate()?;
        let coverage = self.coverage.validate()?;
        let mut world = World {
            area,
            obstacles,
            zones,
            sensors: Vec::new(),
            tracks: Vec::new(),
        };
        world.sensors = sensors(&self.sensors, &world)?;
        world.tracks = tracks(&self.tracks, world.sensors.len())?;
        let plan = plan_params::validate(&self.reward, &self.pursuit, &self.investigation)?;
        let (mut targets, game, noise) =
            game_params::validate(&self.targets, &self.game, &self.noise)?;
        let sensing = self.sensing.validate()?;
        sensing.check_false_alarm_budget(game.duration, world.sensors.len())?;
        targets.entry = entry(&world, targets.count)?;
        budget::check_grid_budget(&world, &grid, self.grid.cell)?;
        budget::check_line_budget(&coverage, world.sensors.len(), &grid)?;
        Ok(Scenario {
            world,
            grid,
            coverage,
            plan,
            targets,
            game,
            noise,
            sensing,
        })
    }

    /// The area, the obstacles (convex, inside the area) and the zones.
    fn geometry(&self) -> Result<(Polygon, Vec<Polygon>, Vec<Polygon>), ScenarioError> {
        let area = polygon("area.polygon", &self.area, false)?;
        let obstacles = self
            .obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| obstacle(i, o, &area))
            .collect::<Result<Vec<_>, _>>()?;
        let zones = self
            .comm_zones
            .iter()
            .enumerate()
            .map(|(i, z)| polygon(&format!("comm_zones[{i}].polygon"), z, false))
            .collect::<Result<Vec<_>, _>>()?;
        Ok((area, obstacles, zones))
    }
}

/// Obstacle `i`: convex, every vertex inside `area` or on its boundary.
fn obstacle(i: usize, o: &PolygonFile, area: &Polygon) -> Result<Polygon, ScenarioError> {
    let field = format!("obstacles[{i}].polygon");
    let poly = polygon(&field, o, true)?;
    for (vertex, v) in poly.vertices().iter().enumerate() {
        if !area.contains(*v) && area.boundary_distance(*v) > ON_BOUNDARY {
            return Err(ScenarioError::OutsideArea {
                field,
                vertex,
                x: v.x,
                y: v.y,
            });
        }
    }
    Ok(poly)
}

/// The sensors, at least one, each inside the area and unblocked for its
/// kind in `world` (whose geometry is final; its sensors are ignored).
fn sensors(files: &[SensorFile], world: &World) -> Result<Vec<Sensor>, ScenarioError> {
    if files.is_empty() {
        return Err(ScenarioError::NoSensors);
    }
    files
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let field = format!("sensors[{i}]");
            let position = point(&format!("{field}.position"), s.position)?;
            let radius = positive(&format!("{field}.radius"), s.radius)?;
            let speed = positive(&format!("{field}.speed"), s.speed)?;
            if !world.area.contains(position) {
                return Err(ScenarioError::SensorOutsideArea {
                    field: format!("{field}.position"),
                    x: position.x,
                    y: position.y,
                });
            }
            if let Some(blocker) = world.blocker_at(s.kind, position, 0.0) {
                return Err(ScenarioError::SensorBlocked {
                    field: format!("{field}.position"),
                    kind: s.kind.name(),
                    x: position.x,
                    y: position.y,
                    blocker,
                });
            }
            Ok(Sensor {
                kind: s.kind,
                position,
                radius,
                speed,
            })
        })
        .collect()
}

/// The tracks, each valid on its own and at most one per target.
fn tracks(files: &[TrackFile], n_sensors: usize) -> Result<Vec<Track>, ScenarioError> {
    let tracks = files
        .iter()
        .enumerate()
        .map(|(i, t)| t.validate(i, n_sensors))
        .collect::<Result<Vec<_>, _>>()?;
    for (i, t) in tracks.iter().enumerate() {
        if let Some(j) = tracks[..i].iter().position(|u| u.target == t.target) {
            return Err(ScenarioError::InvalidTrack {
                field: format!("tracks[{i}].target"),
                reason: format!("target {} already has a track (tracks[{j}])", t.target),
            });
        }
    }
    Ok(tracks)
}

/// Where targets may enter, once, from the geometry (entry.rs); a scenario
/// without targets (every gRPC snapshot) needs none and gets none.
fn entry(world: &World, count: u32) -> Result<EntryStretches, ScenarioError> {
    if count == 0 {
        return Ok(EntryStretches::default());
    }
    let entry = EntryStretches::compute(&world.area, &world.obstacles);
    if entry.is_empty() {
        let offset = entry.offset();
        return Err(ScenarioError::NoEntry {
            count,
            // Three significant digits are enough to say how far inward.
            offset: format!("{offset:.2e}").parse().unwrap_or(offset),
        });
    }
    Ok(entry)
}

impl TrackFile {
    fn validate(&self, index: usize, n_sensors: usize) -> Result<Track, ScenarioError> {
        let field = format!("tracks[{index}]");
        if self.detections.len() < 2 {
            return Err(ScenarioError::InvalidTrack {
                field: format!("{field}.detections"),
                reason: format!(
                    "a track needs at least 2 detections to define its line, got {}",
                    self.detections.len()
                ),
            });
        }
        let detections = detections(
            &format!("{field}.detections"),
            &self.detections,
            Some(n_sensors),
        )?;
        let track = Track {
            target: self.target,
            detections,
        };
        if track.line().is_none() {
            return Err(ScenarioError::InvalidTrack {
                field: format!("{field}.detections"),
                reason: "all detections are at one point, so the track has no direction".into(),
            });
        }
        Ok(track)
    }
}

/// A track's detections, named `field` (each `field[i]`): each valid, in
/// time order, one per sensor. What a scenario's tracks and the
/// `Associate` RPC's go through.
pub(crate) fn detections(
    field: &str,
    files: &[file::DetectionFile],
    n_sensors: Option<usize>,
) -> Result<Vec<Detection>, ScenarioError> {
    let mut detections: Vec<Detection> = Vec::with_capacity(files.len());
    for (i, d) in files.iter().enumerate() {
        let dfield = format!("{field}[{i}]");
        let detection = d.validate(&dfield, n_sensors)?;
        check_after(&dfield, &detection, &detections)?;
        detections.push(detection);
    }
    Ok(detections)
}

impl file::DetectionFile {
    /// This detection alone, named `field`: finite, inside the coordinate
    /// range, by a sensor the scenario has (any sensor id when
    /// `n_sensors` is `None`: the detections of a world without sensors).
    pub(crate) fn validate(
        &self,
        field: &str,
        n_sensors: Option<usize>,
    ) -> Result<Detection, ScenarioError> {
        let t = finite(&format!("{field}.t"), self.t)?;
        let position = point(&format!("{field}.position"), self.position)?;
        let n_sensors = n_sensors.unwrap_or(usize::MAX);
        if self.sensor < 0 || self.sensor as usize >= n_sensors {
            return Err(ScenarioError::InvalidTrack {
                field: format!("{field}.sensor"),
                reason: format!(
                    "unknown sensor id {} ({})",
                    self.sensor,
                    crate::world::valid_sensor_ids(n_sensors)
                ),
            });
        }
        Ok(Detection {
            t,
            position,
            sensor: self.sensor as usize,
        })
    }
}

/// `d` may follow `earlier`: not earlier in time, by a sensor not yet
/// counted (detections must be independent, SPEC §4's k distinct sensors).
/// Two sensors may detect a target at one instant: the game makes such
/// tracks when two discs are entered in one step.
fn check_after(field: &str, d: &Detection, earlier: &[Detection]) -> Result<(), ScenarioError> {
    if let Some(prev) = earlier.last() {
        if d.t < prev.t {
            return Err(ScenarioError::InvalidTrack {
                field: format!("{field}.t"),
                reason: format!(
                    "detections must be in time order ({} after {})",
                    d.t, prev.t
                ),
            });
        }
    }
    if earlier.iter().any(|p| p.sensor == d.sensor) {
        return Err(ScenarioError::InvalidTrack {
            field: format!("{field}.sensor"),
            reason: format!(
                "sensor {} already detected this target; each sensor gives at most one \
                 detection per target",
                d.sensor
            ),
        });
    }
    Ok(())
}

/// The polygon `p`, named `field` (its vertices `field[i].x`, …), simple,
/// and convex if `convex`.
fn polygon(field: &str, p: &PolygonFile, convex: bool) -> Result<Polygon, ScenarioError> {
    let vertices = p
        .polygon
        .iter()
        .enumerate()
        .map(|(i, &v)| point(&format!("{field}[{i}]"), v))
        .collect::<Result<Vec<_>, _>>()?;
    let result = if convex {
        Polygon::new_convex(vertices)
    } else {
        Polygon::new(vertices)
    };
    result.map_err(|source| ScenarioError::Polygon {
        field: field.to_string(),
        source,
    })
}
