//! The `Associate` RPC's request checked and answered: a client's tracks and
//! detections without ids, filed by [`AssociationGate::associate_all`], the
//! rule the game uses under `[sensing] association = "gated_nearest"`.
//!
//! Only the conversion lives here: the gate's parameters and the detections
//! are checked by the scenario's own checks (a gate is what a scenario
//! file's `[targets] speed`, `[noise] detection` and `[sensing]` give; a
//! track's detections are a scenario track's, of any sensor ids and from
//! one detection on), and the rule is `tracking::association`'s.

use crate::service::proto;
use crate::service::wire::snapshot::to_track;
use crate::service::wire::snapshot_error::SnapshotError;
use crate::tracking::{Association, AssociationGate, Detection, Track};
use crate::world::scenario_file::{DetectionFile, NoiseFile, SensingFile, TargetsFile};
use crate::world::{association_gate, detections, ScenarioError, TargetParams};

/// The most detections one request may hold, in its tracks and new ones
/// together: association compares each new detection with every detection
/// of every track.
pub const MAX_ASSOCIATION_DETECTIONS: u64 = 20_000;

/// Answers `req`, or names the field that is wrong.
pub(super) fn associate(
    req: &proto::AssociateRequest,
) -> Result<proto::AssociateResponse, SnapshotError> {
    let held: usize = req.tracks.iter().map(|t| t.detections.len()).sum();
    let total = (held + req.detections.len()) as u64;
    if total > MAX_ASSOCIATION_DETECTIONS {
        return Err(SnapshotError::TooLarge {
            field: "detections",
            asked: format!("{total} detections in tracks and new"),
            limit: MAX_ASSOCIATION_DETECTIONS,
            unit: "detections",
        });
    }
    let gate = gate(req.gate.as_ref())?;
    let tracks = req
        .tracks
        .iter()
        .enumerate()
        .map(|(i, t)| track(t, i))
        .collect::<Result<Vec<_>, _>>()?;
    let mut ids: Vec<u64> = tracks.iter().map(|t| t.target).collect();
    ids.sort_unstable();
    if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
        let i = tracks.iter().rposition(|t| t.target == w[0]).unwrap_or(0);
        return Err(invalid(
            format!("tracks[{i}].target"),
            format!("{} is the id of an earlier track", w[0]),
        ));
    }
    let detections = req
        .detections
        .iter()
        .enumerate()
        .map(|(d, det)| detection(det, &format!("detections[{d}]")))
        .collect::<Result<Vec<_>, _>>()?;
    let (tracks, outcome) = gate.associate_all(tracks, &detections);
    Ok(proto::AssociateResponse {
        tracks: tracks.iter().map(to_track).collect(),
        track: outcome.iter().map(|a| a.track()).collect(),
        started: outcome
            .iter()
            .map(|a| matches!(a, Association::Started(_)))
            .collect(),
    })
}

fn invalid(field: String, message: impl Into<String>) -> SnapshotError {
    SnapshotError::Invalid {
        field,
        message: message.into(),
    }
}

/// A refusal of the scenario's own checks in the request's words: the gate's
/// keys of `[targets]`, `[noise]` and `[sensing]` are the fields of `gate`.
fn renamed(e: ScenarioError) -> SnapshotError {
    let field = match e.field() {
        "targets.speed[0]" => "gate.target_speed_min".to_string(),
        "targets.speed[1]" | "targets.speed" => "gate.target_speed_max".to_string(),
        "noise.detection" => "gate.detection_sigma".to_string(),
        "sensing.gate_probability" => "gate.gate_probability".to_string(),
        "sensing.max_coast" => "gate.max_coast".to_string(),
        other => other.to_string(),
    };
    invalid(field, e.problem())
}

/// The gate: the fields a scenario file would hold in `[targets] speed`,
/// `[noise] detection` and `[sensing]`, each unset one at the file's
/// default, checked by the scenario's own checks.
fn gate(g: Option<&proto::AssociationGate>) -> Result<AssociationGate, SnapshotError> {
    let g = g.cloned().unwrap_or_default();
    let defaults = TargetParams::default().speed;
    let speed = match (g.target_speed_min, g.target_speed_max) {
        (None, None) => None,
        (lo, hi) => Some([lo.unwrap_or(defaults[0]), hi.unwrap_or(defaults[1])].map(f64::from)),
    };
    let targets = TargetsFile {
        speed,
        ..TargetsFile::default()
    };
    let noise = NoiseFile {
        detection: g.detection_sigma.map(f64::from),
        ..NoiseFile::default()
    };
    let sensing = SensingFile {
        gate_probability: g.gate_probability,
        max_coast: g.max_coast,
        ..SensingFile::default()
    };
    association_gate(&targets, &noise, &sensing).map_err(renamed)
}

/// A detection as the file format holds it (the scenario's checks then run
/// on it): a missing position is the one thing the format cannot express.
fn detection_file(d: &proto::Detection, field: &str) -> Result<DetectionFile, SnapshotError> {
    let p = (d.position.as_ref()).ok_or_else(|| invalid(format!("{field}.position"), "missing"))?;
    Ok(DetectionFile {
        t: d.t,
        position: [p.x as f64, p.y as f64],
        sensor: d.sensor as i64,
    })
}

fn detection(d: &proto::Detection, field: &str) -> Result<Detection, SnapshotError> {
    detection_file(d, field)?
        .validate(field, None)
        .map_err(renamed)
}

fn track(t: &proto::Track, i: usize) -> Result<Track, SnapshotError> {
    let field = format!("tracks[{i}].detections");
    if t.target > i64::MAX as u64 {
        // The ids of new tracks count up from the largest, and a scenario
        // file (TOML integers are i64) could hold no larger one.
        return Err(invalid(
            format!("tracks[{i}].target"),
            format!("{} is over the largest track id, {}", t.target, i64::MAX),
        ));
    }
    if t.detections.is_empty() {
        return Err(invalid(field, "empty: a track has at least one detection"));
    }
    let files = (t.detections.iter().enumerate())
        .map(|(d, det)| detection_file(det, &format!("{field}[{d}]")))
        .collect::<Result<Vec<_>, _>>()?;
    // The scenario's rule for tracks: valid detections, in time order, one
    // per sensor (with any sensor ids: the request has no sensors).
    let detections = detections(&field, &files, None).map_err(renamed)?;
    Ok(Track {
        target: t.target,
        detections,
    })
}
