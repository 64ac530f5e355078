//! What a held game tells its client, as typed messages: an interval's
//! events (with the trace record as JSON beside them, for clients of
//! earlier releases) and the summary, and the game's enums on the wire.

use crate::game::control::Direction;
use crate::game::sensor::SensorMode;
use crate::game::{Record, SensingStats, Summary};
use crate::plan::task::TaskKind;
use crate::service::proto;
use crate::service::wire::enums::{proto_enum, ProtoEnum};
use crate::tracking::Observation;

proto_enum!(SensorMode, proto::SensorMode, unspecified = None, {
    SensorMode::Sensing => proto::SensorMode::Sensing,
    SensorMode::Communicating => proto::SensorMode::Communicating,
    SensorMode::Investigating => proto::SensorMode::Investigating,
    SensorMode::Pursuing => proto::SensorMode::Pursuing,
    SensorMode::AvoidingObstacles => proto::SensorMode::AvoidingObstacles,
});

proto_enum!(Observation, proto::Observation, unspecified = None, {
    Observation::Detected => proto::Observation::Detected,
    Observation::Partial => proto::Observation::Partial,
    Observation::Full => proto::Observation::Full,
});

proto_enum!(Direction, proto::Direction, unspecified = None, {
    Direction::East => proto::Direction::East,
    Direction::NorthEast => proto::Direction::NorthEast,
    Direction::North => proto::Direction::North,
    Direction::NorthWest => proto::Direction::NorthWest,
    Direction::West => proto::Direction::West,
    Direction::SouthWest => proto::Direction::SouthWest,
    Direction::South => proto::Direction::South,
    Direction::SouthEast => proto::Direction::SouthEast,
});

fn point([x, y]: [f32; 2]) -> proto::Point {
    proto::Point { x, y }
}

/// An event of the interval.
#[allow(deprecated)] // `record_json` is still filled for clients of earlier releases
pub(super) fn event(r: &Record) -> proto::GameEvent {
    use proto::game_event::Detail;
    use proto::GameEventKind as K;
    let (kind, t, sensor, target, detail) = match r {
        &Record::Detection {
            t,
            sensor,
            target,
            position,
            distinct,
            observation,
        } => {
            let detail = Detail::Detection(proto::DetectionEvent {
                position: Some(point(position)),
                distinct: distinct as u32,
                observation: observation.to_proto().into(),
            });
            (K::Detection, t, Some(sensor), target, Some(detail))
        }
        Record::Deploy {
            t,
            task,
            sensor,
            target,
            reward,
            candidates,
            waypoints,
            until,
        } => {
            let task = [TaskKind::Investigate, TaskKind::Pursue]
                .into_iter()
                .find(|k| k.name() == *task)
                .map_or(proto::Task::None, ProtoEnum::to_proto);
            let detail = Detail::Deployment(proto::DeploymentEvent {
                task: task.into(),
                reward: *reward,
                candidates: *candidates as u32,
                waypoints: waypoints.iter().copied().map(point).collect(),
                until: *until,
            });
            (K::Deployment, *t, Some(*sensor), *target, Some(detail))
        }
        &Record::Capture {
            t,
            sensor,
            target,
            time_to_capture,
            by_pursuer,
        } => {
            let detail = Detail::Capture(proto::CaptureEvent {
                time_to_capture,
                by_pursuer,
            });
            (K::Capture, t, Some(sensor), target, Some(detail))
        }
        &Record::Escape { t, target } => {
            let detail = Detail::Escape(proto::EscapeEvent {});
            (K::Escape, t, None, target, Some(detail))
        }
        _ => (K::Unspecified, 0.0, None, 0, None),
    };
    proto::GameEvent {
        kind: kind.into(),
        t,
        sensor: sensor.map(|s| s as u32),
        target,
        record_json: serde_json::to_string(r).unwrap_or_default(),
        detail,
    }
}

/// The backend every held game computes its fields on.
const BACKEND: &str = "cpu";

/// The summary as `sim --json` prints it, timing keys aside.
pub(super) fn summary_json(summary: &Summary) -> String {
    let mut v = serde_json::to_value(summary).expect("a summary is JSON");
    v["backend"] = serde_json::json!(BACKEND);
    v.to_string()
}

/// The summary as a message.
pub(super) fn summary(s: &Summary) -> proto::GameSummary {
    proto::GameSummary {
        seed: s.seed,
        strategy: s.strategy.clone(),
        targets_entered: s.targets_entered,
        targets_detected: s.targets_detected,
        targets_partially_observed: s.targets_partially_observed,
        targets_fully_observed: s.targets_fully_observed,
        targets_captured: s.targets_captured,
        captures_by_pursuer: s.captures_by_pursuer,
        targets_escaped: s.targets_escaped,
        detections: s.detections,
        investigations: s.investigations,
        investigations_succeeded: s.investigations_succeeded,
        pursuits: s.pursuits,
        mean_capture_time: s.mean_capture_time,
        capture_times: s.capture_times.clone(),
        sim_time: s.sim_time,
        steps: s.steps,
        distance_per_sensor: s.distance_per_sensor.clone(),
        mean_p_track_k: s.mean_p_track_k,
        mean_area_coverage: s.mean_area_coverage,
        sensing: s.sensing.as_ref().map(sensing),
        backend: BACKEND.into(),
    }
}

fn sensing(s: &SensingStats) -> proto::SensingSummary {
    proto::SensingSummary {
        entries: s.entries,
        missed_entries: s.missed_entries,
        false_alarms: s.false_alarms,
        tracks_started: s.tracks_started,
        false_tracks: s.false_tracks,
        investigations_of_false_tracks: s.investigations_of_false_tracks,
        pursuits_of_false_tracks: s.pursuits_of_false_tracks,
        misassociated_detections: s.misassociated_detections,
        targets_split: s.targets_split,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_game_enums_round_trip() {
        for m in [
            SensorMode::Sensing,
            SensorMode::Communicating,
            SensorMode::Investigating,
            SensorMode::Pursuing,
            SensorMode::AvoidingObstacles,
        ] {
            assert_eq!(SensorMode::from_wire(m.to_proto().into()), Ok(m));
        }
        for d in Direction::ALL {
            assert_eq!(Direction::from_wire(d.to_proto().into()), Ok(d));
        }
        assert!(
            Direction::from_wire(0).is_err(),
            "unspecified is no direction"
        );
        for o in [
            Observation::Detected,
            Observation::Partial,
            Observation::Full,
        ] {
            assert_eq!(Observation::from_wire(o.to_proto().into()), Ok(o));
        }
    }

    #[test]
    fn every_summary_number_is_in_the_message() {
        // A summary whose every number differs: a field the message missed
        // (left at 0) would show.
        let s = Summary {
            seed: 1,
            strategy: "reward".into(),
            targets_entered: 2,
            targets_detected: 3,
            targets_partially_observed: 4,
            targets_fully_observed: 5,
            targets_captured: 6,
            captures_by_pursuer: 7,
            targets_escaped: 8,
            detections: 9,
            investigations: 10,
            investigations_succeeded: 11,
            pursuits: 12,
            mean_capture_time: Some(13.0),
            capture_times: vec![14.0],
            sim_time: 15.0,
            steps: 16,
            distance_per_sensor: vec![17.0],
            mean_p_track_k: 18.0,
            mean_area_coverage: 19.0,
            sensing: None,
        };
        let json: serde_json::Value = serde_json::from_str(&summary_json(&s)).unwrap();
        let message = summary(&s);
        let typed = serde_json::json!({
            "seed": message.seed, "strategy": message.strategy,
            "targets_entered": message.targets_entered,
            "targets_detected": message.targets_detected,
            "targets_partially_observed": message.targets_partially_observed,
            "targets_fully_observed": message.targets_fully_observed,
            "targets_captured": message.targets_captured,
            "captures_by_pursuer": message.captures_by_pursuer,
            "targets_escaped": message.targets_escaped, "detections": message.detections,
            "investigations": message.investigations,
            "investigations_succeeded": message.investigations_succeeded,
            "pursuits": message.pursuits, "mean_capture_time": message.mean_capture_time,
            "capture_times": message.capture_times, "sim_time": message.sim_time,
            "steps": message.steps, "distance_per_sensor": message.distance_per_sensor,
            "mean_p_track_k": message.mean_p_track_k,
            "mean_area_coverage": message.mean_area_coverage, "backend": message.backend,
        });
        assert_eq!(json, typed);
    }
}
