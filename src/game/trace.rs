//! What a game run reports: the JSON Lines trace records and the summary.
//!
//! A trace starts with a `header` record describing the world, then one
//! record per event (`enter`, `detection`, `mode`, `deploy`, `capture`,
//! `escape`; with imperfect sensors also `false_alarm` and `associate`),
//! periodic `state` and `coverage` records (and, when asked, `fields`
//! records: `trace_fields.rs`), and ends with the `summary`. Every record is
//! one JSON object with a `type` field and a time
//! `t` (s), so a viewer or a notebook can read it line by line.

use super::sensor::SensorMode;
use super::target::TargetMode;
use super::trace_fields::FieldsRecord;
use crate::grid::CellGrid;
use crate::tracking::Observation;
use crate::world::{Polygon, Scenario};
use serde::{Deserialize, Serialize};

/// Trace format version (the header's `version`).
pub const TRACE_VERSION: u32 = 1;

/// A sensor as the header describes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorInfo {
    /// Sensor id: its index in the scenario.
    pub id: usize,
    /// `"ugv"` or `"uav"`.
    pub kind: &'static str,
    /// Sensing radius.
    pub radius: f32,
    /// Maximum speed.
    pub speed: f32,
    /// Start position.
    pub position: [f32; 2],
}

/// One agent's state in a `state` record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentState<M> {
    /// Sensor id (its index) or target id.
    pub id: u64,
    /// Position (x, y), m, in the scenario frame.
    pub position: [f32; 2],
    /// Mode at the record time (snake case).
    pub mode: M,
}

/// One trace record. Its `type` is the variant's name in snake case;
/// [`Record::VARIANTS`](strum::VariantNames) lists them all (derived, so the
/// list cannot fall behind the enum).
#[derive(Debug, Clone, PartialEq, Serialize, strum::VariantNames, strum::IntoStaticStr)]
#[serde(tag = "type", rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum Record {
    /// The world, first line of every trace.
    Header {
        /// Format version.
        version: u32,
        /// What the run's scenario is called (its file's name without the
        /// extension, for `sim`); null where the game was not told.
        scenario: Option<String>,
        /// Seed of the run.
        seed: u64,
        /// Step, s.
        dt: f64,
        /// Planned length, s.
        duration: f64,
        /// Detections needed before pursuit.
        k: u32,
        /// Sensor strategy.
        strategy: String,
        /// Area polygon.
        area: Vec<[f32; 2]>,
        /// Obstacle polygons.
        obstacles: Vec<Vec<[f32; 2]>>,
        /// Comm-poor zone polygons.
        zones: Vec<Vec<[f32; 2]>>,
        /// The sensors at the start of the run.
        sensors: Vec<SensorInfo>,
        /// Grid: nx, ny, cell, origin.
        grid: GridInfo,
        /// Capture radius.
        capture_radius: f32,
        /// ε, for drawing C-targets.
        epsilon: f32,
        /// C-target apex half-width override (null: ε·r_j).
        ctarget_apex_half_width: Option<f32>,
        /// C-target half-angle β, radians.
        ctarget_half_angle: f32,
    },
    /// A target entered S.
    Enter {
        /// Game time of the entry, s.
        t: f64,
        /// Target id.
        target: u64,
        /// Entry point.
        position: [f32; 2],
    },
    /// A first-entry detection (noisy position).
    Detection {
        /// Game time of the detection, s.
        t: f64,
        /// Detecting sensor.
        sensor: usize,
        /// Target id.
        target: u64,
        /// Measured position.
        position: [f32; 2],
        /// Distinct sensors that have now detected this target, by the
        /// truth (delivered or not): not the team's count, which is its
        /// track's.
        distinct: usize,
        /// What that count makes of the target ([`Observation::of`]): the
        /// replay draws the C-targets of `partial` ones.
        observation: Observation,
    },
    /// A false detection (imperfect sensors only): nothing was there.
    FalseAlarm {
        /// Game time, s.
        t: f64,
        /// The sensor that raised it.
        sensor: usize,
        /// Reported position.
        position: [f32; 2],
    },
    /// A detection delivered to the team's database and filed into a track
    /// (imperfect sensors only).
    Associate {
        /// Game time of the delivery, s.
        t: f64,
        /// The detecting sensor.
        sensor: usize,
        /// Time of the detection, s.
        detected_at: f64,
        /// The track it was filed into.
        track: u64,
        /// Whether it started that track.
        started: bool,
        /// The target it really came from (null: a false alarm); for
        /// scoring, never read by the game.
        source: Option<u64>,
    },
    /// A mode switch of a sensor or target.
    Mode {
        /// Game time of the switch, s.
        t: f64,
        /// `"sensor"` or `"target"`.
        agent: &'static str,
        /// Agent id.
        id: u64,
        /// Old mode (snake case).
        from: &'static str,
        /// New mode (snake case).
        to: &'static str,
    },
    /// A deployment decision.
    Deploy {
        /// Game time of the deployment, s.
        t: f64,
        /// `"investigate"` or `"pursue"`.
        task: &'static str,
        /// Chosen sensor.
        sensor: usize,
        /// The track's id: its target's id when ids are known, else the
        /// id association gave it (`associate` records).
        target: u64,
        /// Path reward of the chosen sensor.
        reward: f32,
        /// Sensors that bid with a path.
        candidates: usize,
        /// Planned waypoints after the path.
        waypoints: Vec<[f32; 2]>,
        /// When the task times out, s.
        until: f64,
    },
    /// A capture.
    Capture {
        /// Game time of the capture, s.
        t: f64,
        /// Capturing UGV.
        sensor: usize,
        /// Target id.
        target: u64,
        /// Time from entry to capture, s.
        time_to_capture: f64,
        /// Whether the capturing UGV was the target's own pursuer.
        by_pursuer: bool,
    },
    /// A target left S.
    Escape {
        /// Game time of the escape, s.
        t: f64,
        /// Target id.
        target: u64,
    },
    /// Periodic positions and modes.
    State {
        /// Game time, s.
        t: f64,
        /// Every sensor, by id.
        sensors: Vec<AgentState<SensorMode>>,
        /// Targets in S.
        targets: Vec<AgentState<TargetMode>>,
    },
    /// Track and area coverage after a map refresh.
    Coverage {
        /// Game time of the map refresh, s.
        t: f64,
        /// P_S^k.
        p_track_k: f64,
        /// Area coverage.
        area_coverage: f64,
    },
    /// The fields in force from a map refresh on (`sim --trace-fields`
    /// only; written when they differ from the last ones written): see
    /// [`super::trace_fields`] for the encoding.
    Fields(FieldsRecord),
    /// The run's summary, last line.
    Summary(Summary),
}

/// Grid description in the header.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridInfo {
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Cell side.
    pub cell: f32,
    /// Lower-left corner.
    pub origin: [f32; 2],
}

/// The numbers a user quotes about one run (SPEC §8).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The seed the run was played with.
    pub seed: u64,
    /// Strategy name.
    pub strategy: String,
    /// Targets that entered S.
    pub targets_entered: u32,
    /// Targets detected at least once.
    pub targets_detected: u32,
    /// Targets detected by at least k − 1 distinct sensors.
    pub targets_partially_observed: u32,
    /// Targets detected by at least k distinct sensors.
    pub targets_fully_observed: u32,
    /// Targets captured, by any UGV (Figure 3, lines 22–26).
    pub targets_captured: u32,
    /// Of those, captured by the UGV pursuing that very target: the method's
    /// captures, as opposed to chance ones by a passing UGV. (0 when
    /// reading summaries written before it existed.)
    #[serde(default)]
    pub captures_by_pursuer: u32,
    /// Targets that escaped.
    pub targets_escaped: u32,
    /// First-entry detections made (one per sensor and target at most).
    pub detections: u32,
    /// Investigations launched.
    pub investigations: u32,
    /// Investigations whose own sensor made the k-th distinct detection of
    /// its target before the task's timeout (counted at that detection;
    /// distinct sensors that detected the target, delivered or not).
    pub investigations_succeeded: u32,
    /// Pursuits launched.
    pub pursuits: u32,
    /// Mean time from entry to capture, s (null without captures).
    pub mean_capture_time: Option<f64>,
    /// Each capture's time from entry, s.
    pub capture_times: Vec<f64>,
    /// Simulated time, s.
    pub sim_time: f64,
    /// Steps of `dt` played.
    pub steps: u64,
    /// Distance travelled per sensor, m (accumulated in f64).
    pub distance_per_sensor: Vec<f64>,
    /// Mean P_S^k over map refreshes.
    pub mean_p_track_k: f64,
    /// Mean area coverage over map refreshes.
    pub mean_area_coverage: f64,
    /// Imperfect sensors' books: present only when `[sensing]` is not the
    /// default (perfect detection, no false alarms, known ids).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensing: Option<SensingStats>,
}

/// What imperfect sensors did to a run (`[sensing]`), scored with the
/// truth the team never sees. A track is *false* when more than half its
/// detections are false alarms; otherwise it belongs to the target most of
/// its detections came from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SensingStats {
    /// Entries of a target into a disc that had not yet detected it, each a
    /// chance to detect (counted only when `p_detect` < 1).
    pub entries: u32,
    /// Of those, entries not detected.
    pub missed_entries: u32,
    /// False detections raised.
    pub false_alarms: u32,
    /// Tracks the team started.
    pub tracks_started: u32,
    /// Of those, false tracks, by their detections at the end of the run
    /// (a track started by a false alarm that real detections later join
    /// may end real, and the other way round).
    pub false_tracks: u32,
    /// Investigations launched on a track false at that moment.
    pub investigations_of_false_tracks: u32,
    /// Pursuits launched on a track false at that moment.
    pub pursuits_of_false_tracks: u32,
    /// Detections in a track that is not their source's (a real detection
    /// in another target's or a false track, a false alarm in a real one),
    /// at the end of the run.
    pub misassociated_detections: u32,
    /// Targets whose detections fell in more than one track (at the end).
    pub targets_split: u32,
}

impl Record {
    /// The header of a run of `scenario` on `grid` with `seed`, its sensors
    /// where they start.
    pub fn header(
        scenario: &Scenario,
        grid: &CellGrid,
        seed: u64,
        (strategy, name): (&str, Option<&str>),
        sensors: Vec<SensorInfo>,
    ) -> Record {
        let world = &scenario.world;
        let poly = |p: &Polygon| p.vertices().iter().map(|v| [v.x, v.y]).collect::<Vec<_>>();
        Record::Header {
            version: TRACE_VERSION,
            scenario: name.map(str::to_string),
            seed,
            dt: scenario.game.dt,
            duration: scenario.game.duration,
            k: scenario.coverage.k,
            strategy: strategy.to_string(),
            area: poly(&world.area),
            obstacles: world.obstacles.iter().map(poly).collect(),
            zones: world.zones.iter().map(poly).collect(),
            sensors,
            grid: GridInfo {
                nx: grid.shape.nx,
                ny: grid.shape.ny,
                cell: grid.shape.cell,
                origin: grid.shape.origin.to_array(),
            },
            capture_radius: scenario.plan.pursuit.capture_radius,
            epsilon: scenario.coverage.epsilon,
            ctarget_apex_half_width: scenario.coverage.cone.apex_half_width,
            ctarget_half_angle: scenario.coverage.cone.half_angle,
        }
    }
}
