//! Data association: which track a detection without a target id belongs to.
//!
//! The rule, one detection at a time in time order (ties: lower sensor id):
//!
//! 1. **Gate.** A track is *consistent* with detection z (time t, sensor j)
//!    when
//!    - no detection of the track came from sensor j (a sensor detects a
//!      target once: the first-entry rule);
//!    - every detection (tᵢ, pᵢ) of the track is within reach of z:
//!      |z − pᵢ| ≤ v_max·|t − tᵢ| + m, with v_max the targets' top speed
//!      (`[targets] speed`) and m the noise margin below;
//!    - the track was detected within `[sensing] max_coast` seconds before
//!      t (no limit by default);
//!    - the target keeps traversing (the paper's constraint that a target's
//!      velocity keeps a positive scalar product with its initial one): the
//!      steps between the track's detections and z, in time order, lie in
//!      one open half-plane (steps no longer than m are left out: noise).
//! 2. **Nearest.** Of the consistent tracks, z joins the one whose
//!    prediction is nearest: the last detection for a one-detection track,
//!    else the line's apex moved along ŷ at the track's speed (held within
//!    `[targets] speed`) for t − t_last. Ties go to the lower track id.
//! 3. **New.** With no consistent track, z starts a new tentative track.
//!
//! The margin m = σ_z·√2·√(−2 ln(1 − p_gate)): the distance between two
//! detections of one point, each with per-axis noise σ_z, exceeds it with
//! probability 1 − p_gate (`[sensing] gate_probability`).
//!
//! This module is the rule and nothing more: the game applies it on
//! delivery (`game::team`), the service's `Associate` RPC to a client's
//! detections. Tracks here are [`Track`]s, `target` holding the track's id.

use super::track::{Detection, Track};
use glam::DVec2;
use std::collections::{BTreeMap, BTreeSet};

/// The association rule's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssociationGate {
    /// Targets' speed range [v_min, v_max], m/s.
    pub target_speed: [f64; 2],
    /// Noise margin m, metres.
    pub margin: f64,
    /// Longest time without a detection after which a track is still
    /// extended, s.
    pub max_coast: f64,
}

/// What became of one detection.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Association {
    /// It joined the existing track with this id.
    Joined(u64),
    /// It started a new track with this id.
    Started(u64),
}

impl Association {
    /// The id of the track the detection is now in.
    pub fn track(self) -> u64 {
        match self {
            Association::Joined(id) | Association::Started(id) => id,
        }
    }
}

/// Rounding slack on the gate, metres: positions are f32.
const SLACK: f64 = 1e-3;

impl AssociationGate {
    /// The gate for targets with speeds in `target_speed` (m/s), detection
    /// noise `sigma` (m, per axis) and gate probability `p_gate` in (0, 1),
    /// without a coasting limit.
    pub fn new(target_speed: [f32; 2], sigma: f32, p_gate: f64) -> AssociationGate {
        let chi = (-2.0 * (1.0 - p_gate).ln()).sqrt();
        AssociationGate {
            target_speed: target_speed.map(f64::from),
            margin: f64::from(sigma) * std::f64::consts::SQRT_2 * chi + SLACK,
            max_coast: f64::INFINITY,
        }
    }

    /// The same gate, extending no track silent for longer than
    /// `max_coast` seconds.
    pub fn with_max_coast(self, max_coast: f64) -> AssociationGate {
        AssociationGate { max_coast, ..self }
    }

    /// Whether `d` could be a detection of `track`'s target (rule 1).
    pub fn admits(&self, track: &Track, d: &Detection) -> bool {
        let coasted_too_long = track
            .detections
            .last()
            .is_some_and(|last| d.t - last.t > self.max_coast);
        if coasted_too_long {
            return false;
        }
        let z = d.position.as_dvec2();
        let v_max = self.target_speed[1];
        let in_reach = track.detections.iter().all(|e| {
            e.sensor != d.sensor
                && z.distance(e.position.as_dvec2()) <= v_max * (d.t - e.t).abs() + self.margin
        });
        in_reach && self.keeps_traversing(track, d)
    }

    /// The traversing constraint: every velocity has a positive scalar
    /// product with the (unknown) first one, so every step between two
    /// detections in time order lies in one open half-plane. Steps no longer
    /// than the noise margin say nothing about direction and are left out.
    fn keeps_traversing(&self, track: &Track, d: &Detection) -> bool {
        let at = track.detections.partition_point(|e| e.t <= d.t);
        let (before, after) = track.detections.split_at(at);
        let points: Vec<DVec2> = before
            .iter()
            .chain(std::iter::once(d))
            .chain(after)
            .map(|e| e.position.as_dvec2())
            .collect();
        let mut angles: Vec<f64> = points
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|step| step.length() > self.margin)
            .map(|step| step.y.atan2(step.x))
            .collect();
        if angles.len() < 2 {
            return true;
        }
        angles.sort_by(f64::total_cmp);
        // They fit in an open half-plane when some gap between neighbouring
        // directions (around the circle) is wider than a half turn.
        let wrap = angles[0] + std::f64::consts::TAU - angles[angles.len() - 1];
        let widest = angles.windows(2).map(|w| w[1] - w[0]).fold(wrap, f64::max);
        widest > std::f64::consts::PI
    }

    /// Where `track`'s target is expected at time `t` (rule 2).
    pub fn prediction(&self, track: &Track, t: f64) -> Option<DVec2> {
        let last = track.detections.last()?;
        let Some(line) = track.line() else {
            return Some(last.position.as_dvec2());
        };
        let [v_min, v_max] = self.target_speed;
        let speed = line.speed.clamp(v_min, v_max);
        Some(line.origin + line.direction * speed * (t - line.last_time))
    }

    /// Puts `d` into the nearest consistent track of `tracks` (by id) that
    /// is not `closed`, or into a new one with id `*next_id` (then
    /// incremented).
    pub fn associate(
        &self,
        tracks: &mut BTreeMap<u64, Track>,
        d: Detection,
        next_id: &mut u64,
        closed: &BTreeSet<u64>,
    ) -> Association {
        let z = d.position.as_dvec2();
        // BTreeMap order and a strict `<`: ties go to the lower id.
        let mut best: Option<(f64, u64)> = None;
        for (&id, track) in tracks.iter() {
            if closed.contains(&id) || !self.admits(track, &d) {
                continue;
            }
            let Some(p) = self.prediction(track, d.t) else {
                continue;
            };
            let distance = z.distance(p);
            if best.is_none_or(|(b, _)| distance < b) {
                best = Some((distance, id));
            }
        }
        match best {
            Some((_, id)) => {
                let track = tracks.get_mut(&id).expect("chosen from the map");
                let at = track.detections.partition_point(|e| e.t <= d.t);
                track.detections.insert(at, d);
                Association::Joined(id)
            }
            None => {
                let id = *next_id;
                *next_id += 1;
                tracks.insert(
                    id,
                    Track {
                        target: id,
                        detections: vec![d],
                    },
                );
                Association::Started(id)
            }
        }
    }

    /// Associates a batch: `detections` in time order (ties: lower sensor
    /// id first) into `tracks`; new tracks take ids above every existing
    /// one (ids must stay below `u64::MAX`; the service refuses larger). Returns the tracks by id and, per detection in the order given,
    /// what became of it.
    pub fn associate_all(
        &self,
        tracks: Vec<Track>,
        detections: &[Detection],
    ) -> (Vec<Track>, Vec<Association>) {
        let mut next_id = tracks.iter().map(|t| t.target + 1).max().unwrap_or(0);
        let mut by_id: BTreeMap<u64, Track> = tracks.into_iter().map(|t| (t.target, t)).collect();
        let mut order: Vec<usize> = (0..detections.len()).collect();
        order.sort_by(|&a, &b| {
            let (da, db) = (&detections[a], &detections[b]);
            da.t.total_cmp(&db.t).then(da.sensor.cmp(&db.sensor))
        });
        let mut outcome = vec![Association::Started(0); detections.len()];
        for i in order {
            outcome[i] = self.associate(&mut by_id, detections[i], &mut next_id, &BTreeSet::new());
        }
        (by_id.into_values().collect(), outcome)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn det(t: f64, x: f32, y: f32, sensor: usize) -> Detection {
        Detection {
            t,
            position: Vec2::new(x, y),
            sensor,
        }
    }

    /// Targets at 0.5–1 m/s, σ_z = 0.3 m, 99 % gate: m ≈ 1.29 m.
    fn gate() -> AssociationGate {
        AssociationGate::new([0.5, 1.0], 0.3, 0.99)
    }

    fn tracks_of(detections: &[Detection]) -> Vec<Vec<usize>> {
        let (tracks, _) = gate().associate_all(Vec::new(), detections);
        tracks
            .iter()
            .map(|t| t.detections.iter().map(|d| d.sensor).collect())
            .collect()
    }

    #[test]
    fn the_margin_is_the_chi_square_quantile_of_two_noisy_points() {
        let m = gate().margin - SLACK;
        // √2 · 0.3 · √(−2 ln 0.01) = 0.4243 · 3.0349.
        assert!((m - 1.28759).abs() < 1e-4, "{m}");
    }

    #[test]
    fn crossing_targets_keep_their_tracks_by_prediction() {
        // A runs east along y = 50, B north along x = 50, both at 1 m/s;
        // they cross at (50, 50) at t = 50. At t = 60 A's detection is
        // nearer B's last detection (31.6 m) than A's (40 m), and in reach of
        // both: the predictions (A at (60, 50), B at (50, 60)) decide.
        let sequence = [
            det(0.0, 0.0, 50.0, 0),
            det(0.0, 50.0, 0.0, 3),
            det(20.0, 20.0, 50.0, 1),
            det(20.0, 50.0, 20.0, 4),
            det(60.0, 60.0, 50.0, 2),
            det(60.0, 50.0, 60.0, 5),
        ];
        assert_eq!(tracks_of(&sequence), vec![vec![0, 1, 2], vec![3, 4, 5]]);
    }

    #[test]
    fn a_false_alarm_inside_a_gate_joins_the_track_and_one_behind_starts_its_own() {
        // A target east along y = 0 at 1 m/s, seen at x = 0 and 10.
        let target = [det(0.0, 0.0, 0.0, 0), det(10.0, 10.0, 0.0, 1)];
        // A false alarm at t = 15 ahead of it, 4 m off the line: in reach
        // (5 m per 5 s plus the margin), so it joins: no rule can tell it
        // from the target, which is why k detections are asked for.
        let ahead = [target[0], target[1], det(15.0, 13.0, 4.0, 2)];
        assert_eq!(tracks_of(&ahead), vec![vec![0, 1, 2]]);
        // One straight behind the last detection: the target does not turn
        // back (the traversing constraint), so it starts a track of its own.
        let behind = [target[0], target[1], det(15.0, 6.0, 0.0, 2)];
        assert_eq!(tracks_of(&behind), vec![vec![0, 1], vec![2]]);
        // One from a sensor that already saw the target starts its own too.
        let same_sensor = [target[0], target[1], det(15.0, 14.0, 0.0, 1)];
        assert_eq!(tracks_of(&same_sensor), vec![vec![0, 1], vec![1]]);
        // One out of reach starts its own.
        let far = [target[0], target[1], det(15.0, 30.0, 0.0, 2)];
        assert_eq!(tracks_of(&far), vec![vec![0, 1], vec![2]]);
    }

    #[test]
    fn a_turn_of_120_degrees_keeps_the_track_and_a_u_turn_does_not() {
        // East for 20 s at 1 m/s, then 120° to the left for 20 s: both legs
        // keep a positive product with a first heading of 60°.
        let turned = [
            det(0.0, 0.0, 0.0, 0),
            det(20.0, 20.0, 0.0, 1),
            det(40.0, 10.0, 17.32, 2),
        ];
        assert_eq!(tracks_of(&turned), vec![vec![0, 1, 2]]);
        // East, north, then west-south-west: no half-plane holds all three.
        let back = [
            det(0.0, 0.0, 0.0, 0),
            det(20.0, 20.0, 0.0, 1),
            det(40.0, 20.0, 20.0, 2),
            det(60.0, 2.0, 12.0, 3),
        ];
        assert_eq!(tracks_of(&back), vec![vec![0, 1, 2], vec![3]]);
    }

    #[test]
    fn a_closed_track_takes_no_more_detections() {
        let mut tracks = BTreeMap::from([(
            3,
            Track {
                target: 3,
                detections: vec![det(0.0, 0.0, 0.0, 0)],
            },
        )]);
        let (mut next, closed) = (4, BTreeSet::from([3]));
        let d = det(1.0, 0.5, 0.0, 1);
        let a = gate().associate(&mut tracks, d, &mut next, &closed);
        assert_eq!(a, Association::Started(4));
        let a = gate().associate(&mut tracks, d, &mut next, &BTreeSet::new());
        assert_eq!(a, Association::Joined(3));
    }

    #[test]
    fn a_target_reappearing_after_a_long_gap_rejoins_its_track() {
        let target = [det(0.0, 0.0, 0.0, 0), det(10.0, 10.0, 0.0, 1)];
        // 490 s later, 390 m further east and 30 m north: in reach (490 m)
        // and ahead, so it rejoins, however far its prediction is.
        let later = [target[0], target[1], det(500.0, 400.0, 30.0, 2)];
        assert_eq!(tracks_of(&later), vec![vec![0, 1, 2]]);
        // Beyond reach even at top speed: a new track.
        let too_far = [target[0], target[1], det(500.0, 520.0, 0.0, 2)];
        assert_eq!(tracks_of(&too_far), vec![vec![0, 1], vec![2]]);
        // With a coasting limit of 60 s, the track is closed by then.
        let coasting = gate().with_max_coast(60.0);
        let (tracks, _) = coasting.associate_all(Vec::new(), &later);
        assert_eq!(tracks.len(), 2);
    }

    #[test]
    fn new_tracks_take_ids_above_the_existing_ones_and_order_is_by_time() {
        let existing = Track {
            target: 7,
            detections: vec![det(0.0, 0.0, 0.0, 0)],
        };
        // Given out of time order: the t = 1 detection is handled first and
        // joins track 7; the far one at t = 2 starts track 8.
        let batch = [det(2.0, 100.0, 0.0, 2), det(1.0, 0.5, 0.0, 1)];
        let (tracks, outcome) = gate().associate_all(vec![existing], &batch);
        assert_eq!(
            outcome,
            vec![Association::Started(8), Association::Joined(7)]
        );
        assert_eq!(tracks.len(), 2);
        assert_eq!(tracks[0].detections.len(), 2);
    }
}
