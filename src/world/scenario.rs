//! Scenario files: the TOML format, and its validation into a [`Scenario`].
//!
//! Parsing rejects unknown keys (toml reports key, line and column); validation
//! then checks every number and polygon and names the offending field. Numbers
//! are checked as the f32 they become (`validate.rs`): 1e-50 is not a positive
//! radius, 0.99999999 not an ε below 1. Validation also computes where targets
//! may enter ∂S (`entry.rs`) and refuses a scenario with targets and no such
//! place (`targets`). Nothing here allocates a grid: the grid's size is
//! checked against a memory budget before anyone builds it.

use super::entry::EntryStretches;
use super::error::ScenarioError;
use super::game_params::{self, GameFile, NoiseFile, TargetsFile};
use super::plan_params::{self, InvestigationFile, PlanParams, PursuitFile, RewardFile};
use super::polygon::Polygon;
use super::sensor::{Sensor, SensorKind};
use super::track::{Detection, Track};
use super::validate::{angle_deg, finite, finite_f32, int_range, open_unit, point, positive};
use super::World;
use super::{GameParams, NoiseParams, TargetParams};
use serde::Deserialize;
use std::path::Path;

/// Largest coordinate magnitude accepted: fields run in f32, and beyond this a
/// cell centre would lose sub-millimetre precision.
pub const MAX_COORDINATE: f64 = 1.0e6;

/// Default budget for one field set (`grid.max_memory_mib`).
pub const DEFAULT_MAX_MEMORY_MIB: u64 = 4096;

/// Grid parameters (`[grid]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridParams {
    /// Side h of the square cells.
    pub cell: f32,
    /// Free cells keep at least this distance from any blocking polygon.
    pub inflation: f32,
    /// Memory budget for one field set, MiB.
    pub max_memory_mib: u64,
}

/// C-target cone parameters (SPEC §5), defaults from Proposition 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConeParams {
    /// Absolute apex half-width a; `None` means a_j = ε·r_j per sensor.
    pub apex_half_width: Option<f32>,
    /// Half-angle β in radians (default π·ε/2).
    pub half_angle: f32,
    /// Hypothesis offsets N_s across the apex segment.
    pub n_offsets: u32,
    /// Hypothesis angles N_δ across the cone.
    pub n_angles: u32,
}

/// A prior on track headings: lines whose direction lies within `spread` of
/// `direction` (mod π) get weight 1, the others 0 (SPEC §4's w(a, b)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingPrior {
    /// Expected track direction, radians.
    pub direction: f32,
    /// Half-width of the accepted range, radians.
    pub spread: f32,
}

/// Track-coverage parameters (`[coverage]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoverageParams {
    /// Independent detections needed before pursuit.
    pub k: u32,
    /// Probability threshold ε.
    pub epsilon: f32,
    /// Line-space angles N_θ.
    pub n_theta: u32,
    /// Line-space offsets N_ρ.
    pub n_rho: u32,
    /// Area-coverage constraint A_min.
    pub min_area_coverage: f32,
    /// C-target cone and hypotheses.
    pub cone: ConeParams,
    /// Optional heading prior for the line weights.
    pub heading_prior: Option<HeadingPrior>,
}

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
}

// ---- the file format -------------------------------------------------------

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    area: PolygonFile,
    grid: GridFile,
    coverage: CoverageFile,
    #[serde(default)]
    obstacles: Vec<PolygonFile>,
    #[serde(default)]
    comm_zones: Vec<PolygonFile>,
    #[serde(default)]
    sensors: Vec<SensorFile>,
    #[serde(default)]
    tracks: Vec<TrackFile>,
    #[serde(default)]
    reward: RewardFile,
    #[serde(default)]
    pursuit: PursuitFile,
    #[serde(default)]
    investigation: InvestigationFile,
    #[serde(default)]
    targets: TargetsFile,
    #[serde(default)]
    game: GameFile,
    #[serde(default)]
    noise: NoiseFile,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PolygonFile {
    polygon: Vec<[f64; 2]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GridFile {
    cell: f64,
    #[serde(default)]
    inflation: f64,
    #[serde(default = "default_max_memory")]
    max_memory_mib: u64,
}

fn default_max_memory() -> u64 {
    DEFAULT_MAX_MEMORY_MIB
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CoverageFile {
    #[serde(default = "default_k")]
    k: i64,
    #[serde(default = "default_epsilon")]
    epsilon: f64,
    #[serde(default = "default_n_theta")]
    n_theta: i64,
    #[serde(default = "default_n_rho")]
    n_rho: i64,
    #[serde(default)]
    min_area_coverage: f64,
    ctarget_apex_half_width: Option<f64>,
    ctarget_half_angle_deg: Option<f64>,
    #[serde(default = "default_hypotheses")]
    hypotheses: [i64; 2],
    heading_prior: Option<HeadingPriorFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HeadingPriorFile {
    direction_deg: f64,
    spread_deg: f64,
}

fn default_k() -> i64 {
    3
}
fn default_epsilon() -> f64 {
    0.2
}
fn default_n_theta() -> i64 {
    360
}
fn default_n_rho() -> i64 {
    1024
}
fn default_hypotheses() -> [i64; 2] {
    [9, 17]
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorFile {
    kind: SensorKind,
    position: [f64; 2],
    radius: f64,
    speed: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrackFile {
    target: u64,
    detections: Vec<DetectionFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DetectionFile {
    t: f64,
    position: [f64; 2],
    sensor: i64,
}

// ---- loading and validation --------------------------------------------------

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Scenario::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses and validates scenario text; `origin` names it in messages.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::Syntax {
            origin: origin.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        file.validate()
    }

    /// Estimated bytes of the line-space tables: depths (u16) and each
    /// sensor's prefix table (f32), which the GPU backend keeps all at once.
    pub fn line_memory_bytes(n_theta: u32, n_rho: u32, n_sensors: usize) -> f64 {
        n_theta as f64 * (n_rho as f64 + 1.0) * (2.0 + 4.0 * n_sensors as f64)
    }

    /// Estimated bytes of one full field set on this scenario's grid.
    pub fn field_memory_bytes(cells: f64, n_sensors: usize, n_tracks: usize) -> f64 {
        let (n, t) = (n_sensors as f64, n_tracks as f64);
        // gain f32 + observation u8 per sensor; P_R f32 + C-target u8 per (track,
        // sensor); two free masks and the target mask; plus the CPU backend's
        // per-band accumulators, which are bounded by one more f32 per cell.
        cells * (5.0 * n + 5.0 * n * t + 3.0 + 4.0)
    }
}

impl ScenarioFile {
    fn validate(self) -> Result<Scenario, ScenarioError> {
        let area = polygon("area.polygon", &self.area.polygon, false)?;
        let obstacles = self
            .obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let field = format!("obstacles[{i}].polygon");
                let poly = polygon(&field, &o.polygon, true)?;
                for (vertex, v) in poly.vertices().iter().enumerate() {
                    if !area.contains(*v) && area.boundary_distance(*v) > 1e-4 {
                        return Err(ScenarioError::OutsideArea {
                            field,
                            vertex,
                            x: v.x,
                            y: v.y,
                        });
                    }
                }
                Ok(poly)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let zones = self
            .comm_zones
            .iter()
            .enumerate()
            .map(|(i, z)| polygon(&format!("comm_zones[{i}].polygon"), &z.polygon, false))
            .collect::<Result<Vec<_>, _>>()?;

        let grid = self.grid.validate()?;
        let coverage = self.coverage.validate()?;

        if self.sensors.is_empty() {
            return Err(ScenarioError::NoSensors);
        }
        let mut sensors = Vec::with_capacity(self.sensors.len());
        for (i, s) in self.sensors.iter().enumerate() {
            let field = format!("sensors[{i}]");
            let position = point(&format!("{field}.position"), s.position)?;
            let radius = positive(&format!("{field}.radius"), s.radius)?;
            let speed = positive(&format!("{field}.speed"), s.speed)?;
            let sensor = Sensor {
                kind: s.kind,
                position,
                radius,
                speed,
            };
            if !area.contains(position) {
                return Err(ScenarioError::SensorOutsideArea {
                    field: format!("{field}.position"),
                    x: position.x,
                    y: position.y,
                });
            }
            let world_so_far = World {
                area: area.clone(),
                obstacles: obstacles.clone(),
                zones: zones.clone(),
                sensors: Vec::new(),
                tracks: Vec::new(),
            };
            if let Some(blocker) = world_so_far.blocker_at(s.kind, position, 0.0) {
                return Err(ScenarioError::SensorBlocked {
                    field: format!("{field}.position"),
                    kind: s.kind.name(),
                    x: position.x,
                    y: position.y,
                    blocker,
                });
            }
            sensors.push(sensor);
        }

        let tracks = self
            .tracks
            .iter()
            .enumerate()
            .map(|(i, t)| t.validate(i, sensors.len()))
            .collect::<Result<Vec<_>, _>>()?;
        for (i, t) in tracks.iter().enumerate() {
            if let Some(j) = tracks[..i].iter().position(|u| u.target == t.target) {
                return Err(ScenarioError::InvalidTrack {
                    field: format!("tracks[{i}].target"),
                    reason: format!("target {} already has a track (tracks[{j}])", t.target),
                });
            }
        }

        let plan = plan_params::validate(&self.reward, &self.pursuit, &self.investigation)?;
        let (mut targets, game, noise) =
            game_params::validate(&self.targets, &self.game, &self.noise)?;
        // Where targets may enter, once, from the geometry (entry.rs); a
        // scenario without targets (every gRPC snapshot) needs none.
        if targets.count > 0 {
            targets.entry = EntryStretches::compute(&area, &obstacles);
            if targets.entry.is_empty() {
                let offset = targets.entry.offset();
                return Err(ScenarioError::NoEntry {
                    count: targets.count,
                    // Three significant digits are enough to say how far inward.
                    offset: format!("{offset:.2e}").parse().unwrap_or(offset),
                });
            }
        }
        let world = World {
            area,
            obstacles,
            zones,
            sensors,
            tracks,
        };
        check_grid_budget(&world, &grid, self.grid.cell)?;
        check_line_budget(&coverage, world.sensors.len(), &grid)?;
        Ok(Scenario {
            world,
            grid,
            coverage,
            plan,
            targets,
            game,
            noise,
        })
    }
}

impl GridFile {
    fn validate(&self) -> Result<GridParams, ScenarioError> {
        let cell = positive("grid.cell", self.cell)?;
        let inflation = finite_f32("grid.inflation", self.inflation)?;
        if inflation < 0.0 {
            return Err(ScenarioError::OutOfRange {
                field: "grid.inflation".into(),
                value: self.inflation,
                expected: "a distance >= 0",
            });
        }
        if self.max_memory_mib == 0 {
            return Err(ScenarioError::NonPositive {
                field: "grid.max_memory_mib".into(),
                value: 0.0,
            });
        }
        Ok(GridParams {
            cell,
            inflation,
            max_memory_mib: self.max_memory_mib,
        })
    }
}

impl CoverageFile {
    fn validate(&self) -> Result<CoverageParams, ScenarioError> {
        let k = int_range(
            "coverage.k",
            self.k,
            1,
            64,
            "an integer k >= 1 (at most 64)",
        )?;
        let epsilon = open_unit("coverage.epsilon", self.epsilon)?;
        let n_theta = int_range("coverage.n_theta", self.n_theta, 1, 65_536, "1..=65536")?;
        let n_rho = int_range("coverage.n_rho", self.n_rho, 1, 65_536, "1..=65536")?;
        let a_min = finite("coverage.min_area_coverage", self.min_area_coverage)?;
        if !(0.0..=1.0).contains(&a_min) {
            return Err(ScenarioError::OutOfRange {
                field: "coverage.min_area_coverage".into(),
                value: a_min,
                expected: "a share between 0 and 1",
            });
        }
        let apex_half_width = match self.ctarget_apex_half_width {
            Some(a) => Some(positive("coverage.ctarget_apex_half_width", a)?),
            None => None,
        };
        // β in (0, π/2) as the f32 the cone uses: at π/2 in f32, tan β < 0
        // and every cone would be empty.
        let half_angle = match self.ctarget_half_angle_deg {
            Some(deg) => angle_deg(
                "coverage.ctarget_half_angle_deg",
                deg,
                90.0,
                false,
                "an angle strictly between 0 and 90 degrees (also once in f32 radians)",
            )?,
            // From the f32 ε actually stored, so a snapshot (which carries ε as
            // f32) reproduces the very same β.
            None => {
                let beta = default_half_angle(epsilon);
                if !(beta > 0.0 && beta < std::f32::consts::FRAC_PI_2) {
                    return Err(ScenarioError::OutOfRange {
                        field: "coverage.epsilon".into(),
                        value: self.epsilon,
                        expected: "a probability whose default C-target half-angle π·ε/2 \
                                   lies strictly between 0 and π/2 in f32",
                    });
                }
                beta
            }
        };
        let n_offsets = int_range(
            "coverage.hypotheses[0]",
            self.hypotheses[0],
            1,
            1024,
            "1..=1024",
        )?;
        let n_angles = int_range(
            "coverage.hypotheses[1]",
            self.hypotheses[1],
            1,
            1024,
            "1..=1024",
        )?;
        let heading_prior = match &self.heading_prior {
            Some(p) => {
                let direction = finite("coverage.heading_prior.direction_deg", p.direction_deg)?;
                let spread = angle_deg(
                    "coverage.heading_prior.spread_deg",
                    p.spread_deg,
                    90.0,
                    true,
                    "an angle in (0, 90] degrees",
                )?;
                Some(HeadingPrior {
                    direction: direction.to_radians() as f32,
                    spread,
                })
            }
            None => None,
        };
        Ok(CoverageParams {
            k,
            epsilon,
            n_theta,
            n_rho,
            min_area_coverage: a_min as f32,
            cone: ConeParams {
                apex_half_width,
                half_angle,
                n_offsets,
                n_angles,
            },
            heading_prior,
        })
    }
}

/// β = π·ε/2 (Proposition 1 read literally).
pub fn default_half_angle(epsilon: f32) -> f32 {
    (std::f64::consts::PI * epsilon as f64 / 2.0) as f32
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
            let t = finite(&format!("{dfield}.t"), d.t)?;
            let position = point(&format!("{dfield}.position"), d.position)?;
            if d.sensor < 0 || d.sensor as usize >= n_sensors {
                return Err(ScenarioError::InvalidTrack {
                    field: format!("{dfield}.sensor"),
                    reason: format!(
                        "unknown sensor id {} (the scenario has sensors 0..{})",
                        d.sensor, n_sensors
                    ),
                });
            }
            let sensor = d.sensor as usize;
            if let Some(prev) = detections.last() {
                if t <= prev.t {
                    return Err(ScenarioError::InvalidTrack {
                        field: format!("{dfield}.t"),
                        reason: format!(
                            "detections must be in strictly increasing time order ({t} after {})",
                            prev.t
                        ),
                    });
                }
            }
            if detections.iter().any(|p| p.sensor == sensor) {
                return Err(ScenarioError::InvalidTrack {
                    field: format!("{dfield}.sensor"),
                    reason: format!(
                        "sensor {sensor} already detected this target; each sensor gives at \
                         most one detection per target"
                    ),
                });
            }
            detections.push(Detection {
                t,
                position,
                sensor,
            });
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

/// `cell` is the file's own value: f32 rounding would misstate the size.
fn check_grid_budget(world: &World, grid: &GridParams, cell: f64) -> Result<(), ScenarioError> {
    let (min, max) = world.area.bounds();
    let size = (max - min).as_dvec2();
    let nx = (size.x / cell).ceil().max(1.0);
    let ny = (size.y / cell).ceil().max(1.0);
    let cells = nx * ny;
    let needed = Scenario::field_memory_bytes(cells, world.sensors.len(), world.tracks.len());
    let needed_mib = needed / (1024.0 * 1024.0);
    // Cell indices are u32 on the device, hence the hard cap below 2³¹ as well.
    if needed_mib > grid.max_memory_mib as f64 || cells >= (1u64 << 31) as f64 {
        return Err(ScenarioError::GridTooLarge {
            cell,
            nx,
            ny,
            cells,
            needed_mib: needed_mib.ceil(),
            limit_mib: grid.max_memory_mib,
        });
    }
    Ok(())
}

fn check_line_budget(
    coverage: &CoverageParams,
    n_sensors: usize,
    grid: &GridParams,
) -> Result<(), ScenarioError> {
    let needed = Scenario::line_memory_bytes(coverage.n_theta, coverage.n_rho, n_sensors);
    let needed_mib = needed / (1024.0 * 1024.0);
    if needed_mib > grid.max_memory_mib as f64 {
        return Err(ScenarioError::LineSpaceTooLarge {
            n_theta: coverage.n_theta,
            n_rho: coverage.n_rho,
            needed_mib: needed_mib.ceil(),
            limit_mib: grid.max_memory_mib,
        });
    }
    Ok(())
}

fn polygon(field: &str, pts: &[[f64; 2]], convex: bool) -> Result<Polygon, ScenarioError> {
    let vertices = pts
        .iter()
        .enumerate()
        .map(|(i, &p)| point(&format!("{field}[{i}]"), p))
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
