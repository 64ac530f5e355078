//! Scenarios: the TOML format read into a validated [`Scenario`].
//!
//! Parsing (`file.rs`) rejects unknown keys (toml reports key, line and
//! column); validation here then checks every number and polygon and names
//! the offending field. Numbers are checked as the f32 they become
//! (`validate.rs`): 1e-50 is not a positive radius, 0.99999999 not an ε
//! below 1. Validation also computes where targets may enter ∂S
//! (`entry.rs`) and refuses a scenario with targets and no such place
//! (`targets`). Nothing here allocates a grid: the grid's size is checked
//! against a memory budget (`budget.rs`) before anyone builds it. The
//! sections' parameter types live next to their checks (`params.rs`, and
//! `game_params.rs`, `plan_params.rs` one level up).

mod budget;
pub(crate) mod file;
mod params;

pub(crate) use budget::grid_cells;
pub use budget::DEFAULT_MAX_MEMORY_MIB;
pub use params::{default_half_angle, ConeParams, CoverageParams, GridParams, HeadingPrior};

use super::entry::EntryStretches;
use super::error::ScenarioError;
use super::game_params;
use super::plan_params::{self, PlanParams};
use super::polygon::Polygon;
use super::sensor::Sensor;
use super::track::{Detection, Track};
use super::validate::{finite, point, positive};
use super::World;
use super::{GameParams, NoiseParams, SensingParams, TargetParams};
use file::{PolygonFile, ScenarioFile, SensorFile, TrackFile};
use std::path::Path;

/// Largest coordinate magnitude accepted: fields run in f32, and beyond this a
/// cell centre would lose sub-millimetre precision.
pub const MAX_COORDINATE: f64 = 1.0e6;

/// An obstacle vertex this close outside the area (m) still counts as on
/// its boundary, so that an obstacle touching ∂S is not refused for the
/// rounding of its vertices to f32.
const ON_BOUNDARY: f32 = 1e-4;

/// A validated scenario: the world and the parameters of its computations.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Area, obstacles, zones, sensors, tracks.
    pub world: World,
    /// Cell grid parameters.
    pub grid: GridParams,
    /// Track-coverage parameters.
    pub coverage: CoverageParams,
    /// Reward, pursuit and investigation parameters.
    pub plan: PlanParams,
    /// Target arrivals and motion (`[targets]`).
    pub targets: TargetParams,
    /// The game loop (`[game]`).
    pub game: GameParams,
    /// Noise levels (`[noise]`).
    pub noise: NoiseParams,
    /// The sensor model: detection probability, false alarms, association
    /// (`[sensing]`).
    pub sensing: SensingParams,
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Scenario::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses and validates scenario text; `origin` names it in
    /// [`ScenarioError::Syntax`] (the message itself leaves the name to the
    /// caller's context).
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::Syntax {
            origin: origin.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        file.validate()
    }
}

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
        let mut detections: Vec<Detection> = Vec::with_capacity(self.detections.len());
        for (i, d) in self.detections.iter().enumerate() {
            let dfield = format!("{field}.detections[{i}]");
            let detection = d.validate(&dfield, n_sensors)?;
            check_after(&dfield, &detection, &detections)?;
            detections.push(detection);
        }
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

impl file::DetectionFile {
    /// This detection alone, named `field`: finite, inside the coordinate
    /// range, by a sensor the scenario has.
    fn validate(&self, field: &str, n_sensors: usize) -> Result<Detection, ScenarioError> {
        let t = finite(&format!("{field}.t"), self.t)?;
        let position = point(&format!("{field}.position"), self.position)?;
        if self.sensor < 0 || self.sensor as usize >= n_sensors {
            return Err(ScenarioError::InvalidTrack {
                field: format!("{field}.sensor"),
                reason: format!(
                    "unknown sensor id {} ({})",
                    self.sensor,
                    super::sensor::valid_sensor_ids(n_sensors)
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
