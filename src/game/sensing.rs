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

use super::trace::SensingStats;
use crate::world::{
    Association, AssociationGate, AssociationMode, Detection, Scenario, SensingParams, Track,
};
use glam::Vec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Poisson};
use std::collections::{BTreeMap, BTreeSet};

/// Ids of false-alarm tracks under `known_ids` start here, far above any
/// target id (targets are numbered from 0, at most 100 000 of them).
pub const FALSE_ALARM_IDS: u64 = 1 << 32;

/// Where a delivered detection went.
pub(super) struct Filed {
    /// The track it is now in.
    pub(super) track: u64,
    /// Whether it started that track.
    pub(super) started: bool,
}

/// A track's true origin, by the majority of its detections.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Label {
    /// Most detections came from this target.
    Target(u64),
    /// More than half its detections are false alarms.
    False,
}

/// The game's sensor model and its books.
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
    /// Per track, how many of its detections came from each source (`None`:
    /// false alarms). For scoring only.
    sources: BTreeMap<u64, BTreeMap<Option<u64>, u32>>,
    /// The counts so far (completed by [`Sensing::stats`]).
    counts: SensingStats,
}

impl Sensing {
    /// The model of `scenario`'s `[sensing]`.
    pub(super) fn new(scenario: &Scenario) -> Sensing {
        let params = scenario.sensing;
        Sensing {
            params,
            gate: AssociationGate::of(scenario),
            dt: scenario.game.dt,
            inside: BTreeSet::new(),
            inside_now: BTreeSet::new(),
            next_id: match params.association {
                AssociationMode::KnownIds => FALSE_ALARM_IDS,
                AssociationMode::GatedNearest => 0,
            },
            sources: BTreeMap::new(),
            counts: SensingStats::default(),
        }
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
        self.counts.entries += 1;
        let detected = rng.random::<f64>() < self.params.p_detect;
        if !detected {
            self.counts.missed_entries += 1;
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
        self.counts.false_alarms += count as u32;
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
    ) -> Filed {
        let filed = match (self.params.association, source) {
            (AssociationMode::KnownIds, Some(target)) => insert(known, target, d),
            (AssociationMode::KnownIds, None) => {
                let id = self.next_id;
                self.next_id += 1;
                insert(known, id, d)
            }
            (AssociationMode::GatedNearest, _) => {
                match self.gate.associate(known, d, &mut self.next_id) {
                    Association::Joined(track) => Filed {
                        track,
                        started: false,
                    },
                    Association::Started(track) => Filed {
                        track,
                        started: true,
                    },
                }
            }
        };
        if !self.is_perfect() {
            *self
                .sources
                .entry(filed.track)
                .or_default()
                .entry(source)
                .or_default() += 1;
        }
        filed
    }

    /// Track `track`'s true origin now.
    pub(super) fn label(&self, track: u64) -> Option<Label> {
        let counts = self.sources.get(&track)?;
        let total: u32 = counts.values().sum();
        let false_alarms = counts.get(&None).copied().unwrap_or(0);
        if 2 * false_alarms > total {
            return Some(Label::False);
        }
        // The most detections; ties to the lower id (iteration order).
        let mut best: Option<(u32, u64)> = None;
        for (&source, &n) in counts {
            if let Some(id) = source {
                if best.is_none_or(|(b, _)| n > b) {
                    best = Some((n, id));
                }
            }
        }
        best.map(|(_, id)| Label::Target(id))
    }

    /// Counts a deployment on `track`: investigations and pursuits of false
    /// tracks.
    pub(super) fn count_deployment(&mut self, track: u64, pursuit: bool) {
        if self.label(track) == Some(Label::False) {
            if pursuit {
                self.counts.pursuits_of_false_tracks += 1;
            } else {
                self.counts.investigations_of_false_tracks += 1;
            }
        }
    }

    /// The run's counts: the running ones, and the tracks and wrong
    /// associations of the final database.
    pub(super) fn stats(&self) -> SensingStats {
        let mut stats = self.counts.clone();
        stats.tracks_started = self.sources.len() as u32;
        for (&track, counts) in &self.sources {
            let label = self.label(track);
            if label == Some(Label::False) {
                stats.false_tracks += 1;
            }
            for (&source, &n) in counts {
                let right = match (label, source) {
                    (Some(Label::False), None) => true,
                    (Some(Label::Target(id)), Some(s)) => id == s,
                    _ => false,
                };
                if !right {
                    stats.misassociated_detections += n;
                }
            }
        }
        stats
    }
}

/// Files `d` into track `id`, in time order.
fn insert(known: &mut BTreeMap<u64, Track>, id: u64, d: Detection) -> Filed {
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
    Filed { track: id, started }
}
