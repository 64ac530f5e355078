//! The sensor model in the game (`[sensing]`): which disc entries are
//! detected, the false alarms each sensor raises, how a delivered detection
//! is filed into the team's track database, and the books that score it.
//!
//! The team files detections by the rule `[sensing] association` names:
//! with `known_ids` by the target id a real detection carries (a false alarm
//! gets an id of its own), with `gated_nearest` by
//! [`AssociationGate::associate`], without ids. Either way the true source
//! of each detection is kept here, for scoring only: nothing that decides
//! reads it.
//!
//! With the default, perfect sensors nothing here draws from the generator,
//! so a run is the run it always was.

use crate::tracking::{Association, AssociationGate, Detection, Track};
use crate::world::{AssociationMode, Scenario, SensingParams};
use glam::Vec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Poisson};
use std::collections::{BTreeMap, BTreeSet};

/// Ids of false-alarm tracks under `known_ids` start here, far above any
/// target id (targets are numbered from 0, at most 100 000 of them).
pub const FALSE_ALARM_IDS: u64 = 1 << 32;

/// The game's sensor model.
pub(super) struct Sensing {
    params: SensingParams,
    gate: AssociationGate,
    /// Step length, s (false alarms per step).
    dt: f64,
    /// (sensor, target) pairs inside the sensor's disc at the last step.
    inside: BTreeSet<(usize, u64)>,
    inside_now: BTreeSet<(usize, u64)>,
    /// The next new track's id: gated tracks from 0, false alarms under
    /// known ids from [`FALSE_ALARM_IDS`].
    next_id: u64,
    /// Tracks the team takes for caught (their pursuer captured a target)
    /// when it knows no ids: they take no more detections and no tasks.
    closed: BTreeSet<u64>,
    /// Entries into a disc that were a chance to detect, and those missed
    /// (counted only when `p_detect` < 1), for the books.
    entries: u32,
    missed_entries: u32,
}

impl Sensing {
    /// The model of `scenario`'s `[sensing]`.
    pub(super) fn new(scenario: &Scenario) -> Sensing {
        let params = scenario.sensing;
        Sensing {
            params,
            gate: scenario.association_gate(),
            dt: scenario.game.dt,
            inside: BTreeSet::new(),
            inside_now: BTreeSet::new(),
            next_id: match params.association {
                AssociationMode::KnownIds => FALSE_ALARM_IDS,
                AssociationMode::GatedNearest => 0,
            },
            closed: BTreeSet::new(),
            entries: 0,
            missed_entries: 0,
        }
    }

    /// The team takes `track`'s target for caught.
    pub(super) fn close(&mut self, track: u64) {
        self.closed.insert(track);
    }

    /// Whether the team takes `track`'s target for caught (never with ids:
    /// the truth says who is caught).
    pub(super) fn is_closed(&self, track: u64) -> bool {
        self.closed.contains(&track)
    }

    /// Whether the team knows which target each detection came from.
    pub(super) fn knows_ids(&self) -> bool {
        self.params.association == AssociationMode::KnownIds
    }

    /// Whether the sensors are the paper's perfect ones with known ids.
    pub(super) fn is_perfect(&self) -> bool {
        self.params.is_perfect()
    }

    /// Sensor j has target `id`, not yet detected by it, in its disc this
    /// step: whether it detects it now (a pair once detected is never asked
    /// again). Only an entry (outside at the last
    /// step) is a chance, taken with probability `p_detect`.
    pub(super) fn detects(&mut self, j: usize, id: u64, rng: &mut ChaCha8Rng) -> bool {
        if self.params.p_detect >= 1.0 {
            return true;
        }
        self.inside_now.insert((j, id));
        if self.inside.contains(&(j, id)) {
            return false;
        }
        self.entries += 1;
        let detected = rng.random::<f64>() < self.params.p_detect;
        if !detected {
            self.missed_entries += 1;
        }
        detected
    }

    /// Ends a detection step: who is inside now becomes who was inside.
    pub(super) fn end_step(&mut self) {
        if self.params.p_detect < 1.0 {
            self.inside = std::mem::take(&mut self.inside_now);
        }
    }

    /// The false alarms of a sensor at `centre` with sensing `radius` this
    /// step: a Poisson count, each uniform in the disc (before noise).
    pub(super) fn false_alarms(
        &mut self,
        centre: Vec2,
        radius: f32,
        rng: &mut ChaCha8Rng,
    ) -> Vec<Vec2> {
        let rate = self.params.false_alarm_rate * self.dt / 3600.0;
        if rate <= 0.0 {
            return Vec::new();
        }
        let count = Poisson::new(rate)
            .expect("a positive, finite rate")
            .sample(rng) as usize;
        (0..count)
            .map(|_| {
                // Uniform in the disc: the radius's square is uniform.
                let r = radius * rng.random::<f32>().sqrt();
                let angle = std::f32::consts::TAU * rng.random::<f32>();
                centre + r * Vec2::from_angle(angle)
            })
            .collect()
    }

    /// Files detection `d` of true source `source` (`None`: a false alarm)
    /// into the team's database `known`.
    pub(super) fn file(
        &mut self,
        known: &mut BTreeMap<u64, Track>,
        source: Option<u64>,
        d: Detection,
    ) -> Association {
        match (self.params.association, source) {
            (AssociationMode::KnownIds, Some(target)) => insert(known, target, d),
            (AssociationMode::KnownIds, None) => {
                let id = self.next_id;
                self.next_id += 1;
                insert(known, id, d)
            }
            (AssociationMode::GatedNearest, _) => {
                self.gate
                    .associate(known, d, &mut self.next_id, &self.closed)
            }
        }
    }

    /// Disc entries that were a chance to detect, and those missed.
    pub(super) fn entries(&self) -> (u32, u32) {
        (self.entries, self.missed_entries)
    }
}

/// Files `d` into track `id`, in time order.
fn insert(known: &mut BTreeMap<u64, Track>, id: u64, d: Detection) -> Association {
    let mut started = false;
    let track = known.entry(id).or_insert_with(|| {
        started = true;
        Track {
            target: id,
            detections: Vec::new(),
        }
    });
    let at = track.detections.partition_point(|e| e.t <= d.t);
    track.detections.insert(at, d);
    if started {
        Association::Started(id)
    } else {
        Association::Joined(id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sensing(association: &str) -> Sensing {
        let text = format!(
            "[area]\npolygon = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]\n\
             [grid]\ncell = 1.0\n[coverage]\nk = 2\n\
             [[sensors]]\nkind = \"ugv\"\nposition = [5.0, 5.0]\nradius = 2.0\nspeed = 2.0\n\
             [sensing]\nassociation = \"{association}\"\nfalse_alarm_rate = 1.0\n"
        );
        Sensing::new(&Scenario::from_toml_str(&text, "test").unwrap())
    }

    fn det(t: f64, x: f32) -> Detection {
        Detection {
            t,
            position: Vec2::new(x, 0.0),
            sensor: t as usize,
        }
    }

    #[test]
    fn without_ids_a_closed_track_is_passed_over() {
        let mut s = sensing("gated_nearest");
        let mut known = BTreeMap::new();
        let first = s.file(&mut known, Some(1), det(0.0, 1.0));
        assert_eq!(first, Association::Started(0));
        s.close(0);
        assert!(s.is_closed(0));
        let next = s.file(&mut known, Some(1), det(1.0, 1.5));
        assert_eq!(next, Association::Started(1));
    }
}
