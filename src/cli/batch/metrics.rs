//! The per-run metrics of SPEC §8 that `report` and `compare` estimate: each
//! a number from a run's summary (or none), with its name and how tables show
//! it, and the footnotes both commands print about how they count.

use anyhow::Context;
use marcopolo::game::Summary;
use marcopolo::stats::Estimate;

/// One number per run, from its summary; `None` where the run has no value
/// (a share of zero targets, a mean of no captures).
pub(crate) struct Metric {
    /// Identifier in `compare --json`.
    pub key: &'static str,
    /// Name in tables, and the key in `report --json`.
    pub name: &'static str,
    /// Whether the value is a share in [0, 1].
    pub share: bool,
    /// Decimals in tables.
    pub decimals: usize,
    /// The run's value.
    pub value: fn(&Summary) -> Option<f64>,
}

/// `a / b`, or `None` when `b` is 0.
pub(crate) fn share(a: u32, b: u32) -> Option<f64> {
    (b > 0).then(|| a as f64 / b as f64)
}

/// The mean of a run's values (its captures' times, its sensors' distances).
fn mean_of(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

/// Every per-run metric, in table order (SPEC §8).
pub(crate) const METRICS: &[Metric] = &[
    Metric {
        key: "targets_entered",
        name: "targets entered",
        share: false,
        decimals: 2,
        value: |s| Some(s.targets_entered as f64),
    },
    Metric {
        key: "capture_rate",
        name: "capture rate",
        share: true,
        decimals: 3,
        value: |s| share(s.targets_captured, s.targets_entered),
    },
    Metric {
        key: "captures_by_pursuer",
        name: "captures by pursuer",
        share: true,
        decimals: 3,
        value: |s| share(s.captures_by_pursuer, s.targets_entered),
    },
    Metric {
        key: "escape_rate",
        name: "escape rate",
        share: true,
        decimals: 3,
        value: |s| share(s.targets_escaped, s.targets_entered),
    },
    Metric {
        key: "detected_1",
        name: "detected (>= 1)",
        share: true,
        decimals: 3,
        value: |s| share(s.targets_detected, s.targets_entered),
    },
    Metric {
        key: "detected_k_minus_1",
        name: "detected (>= k-1)",
        share: true,
        decimals: 3,
        value: |s| share(s.targets_partially_observed, s.targets_entered),
    },
    Metric {
        key: "detected_k",
        name: "detected (>= k)",
        share: true,
        decimals: 3,
        value: |s| share(s.targets_fully_observed, s.targets_entered),
    },
    Metric {
        key: "time_to_capture",
        name: "time to capture (s)",
        share: false,
        decimals: 1,
        value: |s| mean_of(&s.capture_times),
    },
    Metric {
        key: "detections",
        name: "detections",
        share: false,
        decimals: 2,
        value: |s| Some(s.detections as f64),
    },
    Metric {
        key: "investigations",
        name: "investigations",
        share: false,
        decimals: 2,
        value: |s| Some(s.investigations as f64),
    },
    Metric {
        key: "investigations_succeeded",
        name: "investigations succeeded",
        share: false,
        decimals: 2,
        value: |s| Some(s.investigations_succeeded as f64),
    },
    Metric {
        key: "investigation_success",
        name: "investigation success",
        share: true,
        decimals: 3,
        value: |s| share(s.investigations_succeeded, s.investigations),
    },
    Metric {
        key: "pursuits",
        name: "pursuits",
        share: false,
        decimals: 2,
        value: |s| Some(s.pursuits as f64),
    },
    Metric {
        key: "distance_per_sensor",
        name: "distance per sensor (m)",
        share: false,
        decimals: 1,
        value: |s| mean_of(&s.distance_per_sensor),
    },
    Metric {
        key: "mean_p_track_k",
        name: "mean P_S^k",
        share: false,
        decimals: 4,
        value: |s| Some(s.mean_p_track_k),
    },
    Metric {
        key: "mean_area_coverage",
        name: "mean area coverage",
        share: false,
        decimals: 4,
        value: |s| Some(s.mean_area_coverage),
    },
];

/// The books of imperfect sensors (`[sensing]`): a run of perfect sensors
/// has none, and tables show these only where some run has them.
pub(crate) const SENSING_METRICS: &[Metric] = &[
    Metric {
        key: "false_alarms",
        name: "false alarms",
        share: false,
        decimals: 2,
        value: |s| s.sensing.as_ref().map(|b| b.false_alarms as f64),
    },
    Metric {
        key: "tracks_started",
        name: "tracks started",
        share: false,
        decimals: 2,
        value: |s| s.sensing.as_ref().map(|b| b.tracks_started as f64),
    },
    Metric {
        key: "false_tracks",
        name: "false tracks",
        share: false,
        decimals: 2,
        value: |s| s.sensing.as_ref().map(|b| b.false_tracks as f64),
    },
    Metric {
        key: "investigations_of_false_tracks",
        name: "investigations of false tracks",
        share: false,
        decimals: 2,
        value: |s| {
            s.sensing
                .as_ref()
                .map(|b| b.investigations_of_false_tracks as f64)
        },
    },
    Metric {
        key: "pursuits_of_false_tracks",
        name: "pursuits of false tracks",
        share: false,
        decimals: 2,
        value: |s| {
            s.sensing
                .as_ref()
                .map(|b| b.pursuits_of_false_tracks as f64)
        },
    },
    Metric {
        key: "false_pursuit_share",
        name: "false pursuit share",
        share: true,
        decimals: 3,
        value: |s| {
            let books = s.sensing.as_ref()?;
            share(books.pursuits_of_false_tracks, s.pursuits)
        },
    },
    Metric {
        key: "targets_split",
        name: "targets split over tracks",
        share: false,
        decimals: 2,
        value: |s| s.sensing.as_ref().map(|b| b.targets_split as f64),
    },
    Metric {
        key: "misassociated_detections",
        name: "misassociated detections",
        share: false,
        decimals: 2,
        value: |s| {
            s.sensing
                .as_ref()
                .map(|b| b.misassociated_detections as f64)
        },
    },
];

/// The metrics a table of `runs` shows: [`METRICS`], and
/// [`SENSING_METRICS`] where some run has sensing books.
pub(crate) fn metrics_for(runs: &[Summary]) -> Vec<&'static Metric> {
    let books = runs.iter().any(|s| s.sensing.is_some());
    let sensing = if books { SENSING_METRICS } else { &[] };
    METRICS.iter().chain(sensing).collect()
}

/// The estimate of a metric's present values, `None` when no run has one.
pub(crate) fn estimate(values: &[Option<f64>], what: &str) -> anyhow::Result<Option<Estimate>> {
    Estimate::of_present(values).with_context(|| what.to_string())
}

/// What the tables of `report` and `compare` say about how they count.
pub(crate) const NOTE_INTERVALS: &str = "Intervals: 95% of the mean, Student's t with n - 1 degrees of freedom over per-run values; n = 1 has none.";
/// See [`NOTE_INTERVALS`].
pub(crate) const NOTE_SHARES: &str = "Shares are of the targets that entered (investigation success: of the investigations launched; false pursuit share: of the pursuits launched); a run with none gives no value.";
/// See [`NOTE_INTERVALS`].
pub(crate) const NOTE_MEANS: &str = "Time to capture and distance per sensor: the mean over runs of each run's mean (its captures, its sensors), not pooled; a run without captures gives no time.";
