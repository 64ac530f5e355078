//! The `Associate` RPC's request checked and answered: a client's tracks and
//! detections without ids, filed by [`AssociationGate::associate_all`], the
//! rule the game uses under `[sensing] association = "gated_nearest"`.
//!
//! Only the checks and the conversion live here; the rule is
//! `world::association`'s.

use crate::service::proto;
use crate::service::wire::snapshot::to_track;
use crate::service::wire::snapshot_error::SnapshotError;
use crate::tracking::{Association, AssociationGate, Detection, Track};
use crate::world::{NoiseParams, SensingParams, TargetParams, MAX_COORDINATE};
use glam::Vec2;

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

/// The gate, unset fields at the scenario file's defaults.
fn gate(g: Option<&proto::AssociationGate>) -> Result<AssociationGate, SnapshotError> {
    let targets = TargetParams::default();
    let sensing = SensingParams::default();
    let g = g.cloned().unwrap_or_default();
    let speed = |field: &str, v: Option<f32>, default: f32| match v {
        Some(v) if !(v.is_finite() && v > 0.0) => Err(invalid(
            format!("gate.{field}"),
            format!("{v} is not a speed > 0 (m/s)"),
        )),
        v => Ok(v.unwrap_or(default)),
    };
    let v_min = speed("target_speed_min", g.target_speed_min, targets.speed[0])?;
    let v_max = speed("target_speed_max", g.target_speed_max, targets.speed[1])?;
    if v_max < v_min {
        return Err(invalid(
            "gate.target_speed_max".into(),
            format!("{v_max} is below target_speed_min ({v_min})"),
        ));
    }
    let sigma = g
        .detection_sigma
        .unwrap_or(NoiseParams::default().detection);
    if !(sigma.is_finite() && sigma >= 0.0) {
        return Err(invalid(
            "gate.detection_sigma".into(),
            format!("{sigma} is not a standard deviation >= 0 (m)"),
        ));
    }
    let p = g.gate_probability.unwrap_or(sensing.gate_probability);
    if !(p > 0.0 && p < 1.0) {
        return Err(invalid(
            "gate.gate_probability".into(),
            format!("{p} is not a probability in (0, 1)"),
        ));
    }
    let coast = g.max_coast.unwrap_or(sensing.max_coast);
    if coast.is_nan() || coast <= 0.0 {
        return Err(invalid(
            "gate.max_coast".into(),
            format!("{coast} is not a duration > 0 (s)"),
        ));
    }
    Ok(AssociationGate::new([v_min, v_max], sigma, p).with_max_coast(coast))
}

fn detection(d: &proto::Detection, field: &str) -> Result<Detection, SnapshotError> {
    if !d.t.is_finite() {
        return Err(invalid(format!("{field}.t"), "not a finite time (s)"));
    }
    let p = d
        .position
        .as_ref()
        .ok_or_else(|| invalid(format!("{field}.position"), "missing"))?;
    for (axis, v) in [("x", p.x), ("y", p.y)] {
        if !(v.is_finite() && (v.abs() as f64) <= MAX_COORDINATE) {
            return Err(invalid(
                format!("{field}.position.{axis}"),
                format!("{v} is not a coordinate within ±1e6 (m)"),
            ));
        }
    }
    Ok(Detection {
        t: d.t,
        position: Vec2::new(p.x, p.y),
        sensor: d.sensor as usize,
    })
}

fn track(t: &proto::Track, i: usize) -> Result<Track, SnapshotError> {
    let detections = t
        .detections
        .iter()
        .enumerate()
        .map(|(d, det)| detection(det, &format!("tracks[{i}].detections[{d}]")))
        .collect::<Result<Vec<_>, _>>()?;
    if t.target > i64::MAX as u64 {
        // The ids of new tracks count up from the largest, and a scenario
        // file (TOML integers are i64) could hold no larger one.
        return Err(invalid(
            format!("tracks[{i}].target"),
            format!("{} is over the largest track id, {}", t.target, i64::MAX),
        ));
    }
    if detections.is_empty() {
        return Err(invalid(
            format!("tracks[{i}].detections"),
            "empty: a track has at least one detection",
        ));
    }
    // The snapshot's rule for tracks: in time order, one detection per
    // sensor.
    if let Some(d) = detections.windows(2).position(|w| w[1].t < w[0].t) {
        return Err(invalid(
            format!("tracks[{i}].detections[{}].t", d + 1),
            "earlier than the detection before it: a track's detections are in time order",
        ));
    }
    for (d, det) in detections.iter().enumerate() {
        if detections[..d].iter().any(|e| e.sensor == det.sensor) {
            return Err(invalid(
                format!("tracks[{i}].detections[{d}].sensor"),
                format!(
                    "sensor {} already detected this track's target; each sensor gives at \
                     most one detection per target",
                    det.sensor
                ),
            ));
        }
    }
    Ok(Track {
        target: t.target,
        detections,
    })
}
