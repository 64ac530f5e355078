//! The scoring books of imperfect sensors: each delivered detection's true
//! source per track (from the `associate` records), what that makes of each
//! track (a target's, or false), and the counts the summary's `sensing`
//! reports. A sink of the event stream: the books read the truth freely,
//! and nothing that decides reads the books.

use super::events::{Event, Sink};
use super::trace::{Record, SensingStats};
use crate::plan::task::TaskKind;
use std::collections::BTreeMap;

/// A track's true origin, by the majority of its detections.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Label {
    /// Most detections came from this target.
    Target(u64),
    /// More than half its detections are false alarms.
    False,
}

/// The books.
#[derive(Debug, Default)]
pub(super) struct Books {
    /// Per track, how many of its detections came from each source (`None`:
    /// false alarms).
    sources: BTreeMap<u64, BTreeMap<Option<u64>, u32>>,
    false_alarms: u32,
    investigations_of_false_tracks: u32,
    pursuits_of_false_tracks: u32,
}

impl Books {
    /// Books `source`'s detection as filed into `track`.
    fn file(&mut self, track: u64, source: Option<u64>) {
        *self
            .sources
            .entry(track)
            .or_default()
            .entry(source)
            .or_default() += 1;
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

    /// The run's counts: `entries` and `missed_entries` (the sensor model's:
    /// no event carries them), the running ones, and the tracks and wrong
    /// associations of the final database.
    pub(super) fn stats(&self, (entries, missed_entries): (u32, u32)) -> SensingStats {
        let mut stats = SensingStats {
            entries,
            missed_entries,
            false_alarms: self.false_alarms,
            tracks_started: self.sources.len() as u32,
            investigations_of_false_tracks: self.investigations_of_false_tracks,
            pursuits_of_false_tracks: self.pursuits_of_false_tracks,
            ..SensingStats::default()
        };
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
        let mut tracks_of: BTreeMap<u64, u32> = BTreeMap::new();
        for target in self.sources.values().flat_map(|c| c.keys().flatten()) {
            *tracks_of.entry(*target).or_default() += 1;
        }
        stats.targets_split = tracks_of.values().filter(|&&n| n > 1).count() as u32;
        stats
    }
}

impl Sink for Books {
    fn take(&mut self, event: &Event) -> std::io::Result<()> {
        match *event {
            Event::Record(Record::Associate { track, source, .. }) => self.file(track, source),
            Event::Record(Record::FalseAlarm { .. }) => self.false_alarms += 1,
            // A deployment on a track false at that moment.
            Event::Record(Record::Deploy { target, task, .. })
                if self.label(target) == Some(Label::False) =>
            {
                if task == TaskKind::Pursue.name() {
                    self.pursuits_of_false_tracks += 1;
                } else {
                    self.investigations_of_false_tracks += 1;
                }
            }
            _ => {}
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn associate(track: u64, source: Option<u64>) -> Event {
        Event::Record(Record::Associate {
            t: 0.0,
            sensor: 0,
            detected_at: 0.0,
            track,
            started: false,
            source,
        })
    }

    #[test]
    fn a_track_is_false_only_when_more_than_half_its_detections_are() {
        let mut books = Books::default();
        // Track 5: two of target 5, then false alarms filed into it.
        for source in [Some(5), Some(5), None] {
            books.take(&associate(5, source)).unwrap();
        }
        assert_eq!(books.label(5), Some(Label::Target(5)));
        // Half false is not false: the real target keeps the track.
        books.take(&associate(5, None)).unwrap();
        assert_eq!(books.label(5), Some(Label::Target(5)));
        books.take(&associate(5, None)).unwrap();
        assert_eq!(books.label(5), Some(Label::False));
        // A false alarm in a track of its own.
        books.take(&associate(1 << 32, None)).unwrap();
        let stats = books.stats((0, 0));
        assert_eq!((stats.tracks_started, stats.false_tracks), (2, 2));
        // Track 5 (false) holds two real detections: both misassociated.
        assert_eq!(stats.misassociated_detections, 2);
    }

    #[test]
    fn deployments_on_false_tracks_are_counted_by_task() {
        let mut books = Books::default();
        books.take(&associate(3, None)).unwrap();
        books.take(&associate(4, Some(9))).unwrap();
        let deploy = |target, task: TaskKind| {
            Event::Record(Record::Deploy {
                t: 0.0,
                task: task.name(),
                sensor: 0,
                target,
                reward: 0.0,
                candidates: 1,
                waypoints: Vec::new(),
                until: 1.0,
            })
        };
        for event in [
            deploy(3, TaskKind::Investigate),
            deploy(3, TaskKind::Pursue),
            deploy(4, TaskKind::Pursue),
        ] {
            books.take(&event).unwrap();
        }
        // Target 9's detections in a second track: it is split.
        books.take(&associate(6, Some(9))).unwrap();
        let stats = books.stats((7, 2));
        assert_eq!(stats.targets_split, 1);
        assert_eq!(stats.investigations_of_false_tracks, 1);
        assert_eq!(stats.pursuits_of_false_tracks, 1);
        assert_eq!((stats.entries, stats.missed_entries), (7, 2));
    }
}
