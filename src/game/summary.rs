//! The numbers a user quotes about a run (SPEC §8), built from the event
//! stream and nothing else: entries, escapes, detections (and how many
//! distinct sensors each target reached), deployments, captures, coverage
//! at each map refresh, investigations that succeeded. What no event
//! carries — the clock, the odometers, the sensor model's books — is handed
//! over once, when the run ends ([`Totals`]).

use super::events::{Event, Sink};
use super::trace::{Record, SensingStats, Summary};
use crate::plan::task::TaskKind;
use crate::tracking::Observation;
use std::collections::BTreeMap;

/// The summary of a run so far.
pub(super) struct SummaryBook {
    summary: Summary,
    k: u32,
    /// Per target, the truth's count of distinct sensors that detected it.
    detectors: BTreeMap<u64, usize>,
    /// (P_S^k, area coverage) at each map refresh.
    coverage: Vec<(f64, f64)>,
}

/// What the summary takes from the game's state when the run ends.
pub(super) struct Totals {
    /// Simulated time, s.
    pub(super) sim_time: f64,
    /// Steps played.
    pub(super) steps: u64,
    /// Metres travelled per sensor.
    pub(super) distance_per_sensor: Vec<f64>,
    /// The imperfect sensors' books (`None` for the paper's perfect ones).
    pub(super) sensing: Option<SensingStats>,
}

impl SummaryBook {
    /// The book of a run with `seed` and `strategy`, k detections needed.
    pub(super) fn new(seed: u64, strategy: String, k: u32) -> SummaryBook {
        SummaryBook {
            summary: Summary {
                seed,
                strategy,
                ..Summary::default()
            },
            k,
            detectors: BTreeMap::new(),
            coverage: Vec::new(),
        }
    }

    /// The run's seed.
    pub(super) fn seed(&self) -> u64 {
        self.summary.seed
    }

    /// The strategy's name.
    pub(super) fn strategy(&self) -> &str {
        &self.summary.strategy
    }

    /// (P_S^k, area coverage) at the last map refresh.
    pub(super) fn last_coverage(&self) -> Option<(f64, f64)> {
        self.coverage.last().copied()
    }

    /// The summary with the run's `totals`.
    pub(super) fn complete(&self, totals: Totals) -> Summary {
        let mut summary = self.summary.clone();
        summary.sim_time = totals.sim_time;
        summary.steps = totals.steps;
        summary.distance_per_sensor = totals.distance_per_sensor;
        summary.sensing = totals.sensing;
        let times = &summary.capture_times;
        summary.mean_capture_time =
            (!times.is_empty()).then(|| times.iter().sum::<f64>() / times.len() as f64);
        let n = self.coverage.len().max(1) as f64;
        // Folded from +0.0: `sum()` starts at −0.0, which a run without map
        // refreshes would report.
        let mean =
            |f: fn(&(f64, f64)) -> f64| self.coverage.iter().map(f).fold(0.0, |a, b| a + b) / n;
        summary.mean_p_track_k = mean(|c| c.0);
        summary.mean_area_coverage = mean(|c| c.1);
        // Counts only grow, so a target at or past Partial once was partial.
        let reached = |level: Observation| {
            (self.detectors.values())
                .filter(|&&c| Observation::of(c, self.k) >= level)
                .count() as u32
        };
        summary.targets_detected = self.detectors.len() as u32;
        summary.targets_partially_observed = reached(Observation::Partial);
        summary.targets_fully_observed = reached(Observation::Full);
        summary
    }
}

impl Sink for SummaryBook {
    fn take(&mut self, event: &Event) -> std::io::Result<()> {
        let s = &mut self.summary;
        let record = match event {
            Event::InvestigationSucceeded => {
                s.investigations_succeeded += 1;
                return Ok(());
            }
            Event::Record(record) => record,
        };
        match *record {
            Record::Enter { .. } => s.targets_entered += 1,
            Record::Escape { .. } => s.targets_escaped += 1,
            Record::Detection {
                target, distinct, ..
            } => {
                s.detections += 1;
                let count = self.detectors.entry(target).or_default();
                *count = (*count).max(distinct);
            }
            Record::Capture {
                time_to_capture,
                by_pursuer,
                ..
            } => {
                s.targets_captured += 1;
                s.captures_by_pursuer += u32::from(by_pursuer);
                s.capture_times.push(time_to_capture);
            }
            Record::Deploy { task, .. } if task == TaskKind::Pursue.name() => s.pursuits += 1,
            Record::Deploy { .. } => s.investigations += 1,
            Record::Coverage {
                p_track_k,
                area_coverage,
                ..
            } => self.coverage.push((p_track_k, area_coverage)),
            _ => {}
        }
        Ok(())
    }
}
