//! The table of a `compare`: per variant and metric the estimate over the
//! seeds, and the paired difference from the baseline (variant 0), printed as
//! Markdown tables or as one JSON object.

use super::variants::{json_value, label, Variant};
use crate::cli::batch::{
    self, Metric, METRICS, NOTE_INTERVALS, NOTE_MEANS, NOTE_SHARES, SENSING_METRICS,
};
use anyhow::Context;
use marcopolo::game::Summary;
use marcopolo::stats::{paired_difference_present, Estimate};
use std::fmt::Write as _;
use std::path::Path;

/// The metrics compared, in column order.
const COMPARED: [&str; 9] = [
    "capture_rate",
    "captures_by_pursuer",
    "detected_1",
    "detected_k_minus_1",
    "detected_k",
    "time_to_capture",
    "investigations",
    "investigation_success",
    "distance_per_sensor",
];

/// The sensing books compared, after those, where some run has them.
const SENSING_COMPARED: [&str; 6] = [
    "pursuits",
    "pursuits_of_false_tracks",
    "false_pursuit_share",
    "investigations_of_false_tracks",
    "false_tracks",
    "misassociated_detections",
];

/// Footnote on the paired differences.
const NOTE_PAIRED: &str = "Differences: variant - baseline per seed, with a paired 95% interval (Student's t on the differences); a seed counts only where both runs have a value: for time to capture, where both captured something; for shares, where targets entered in both (investigation success: where both launched one). * marks an interval that excludes 0.";

/// Per variant and metric: the estimate, and the paired difference from the
/// baseline (`None` for the baseline itself).
pub(super) struct Table {
    /// The metrics compared, in column order.
    pub(super) metrics: Vec<&'static Metric>,
    /// `[variant][metric]`.
    pub(super) estimates: Vec<Vec<Option<Estimate>>>,
    /// `[variant][metric]`, row 0 empty.
    pub(super) differences: Vec<Vec<Option<Estimate>>>,
}

/// The estimates and paired differences of `runs[variant][seed]`.
pub(super) fn table(runs: &[Vec<Summary>]) -> anyhow::Result<Table> {
    let books = runs.iter().flatten().any(|s| s.sensing.is_some());
    let compared =
        |key: &str| COMPARED.contains(&key) || (books && SENSING_COMPARED.contains(&key));
    let metrics: Vec<&'static Metric> = METRICS
        .iter()
        .chain(SENSING_METRICS)
        .filter(|m| compared(m.key))
        .collect();
    // values[variant][metric][seed]
    let values: Vec<Vec<Vec<Option<f64>>>> = runs
        .iter()
        .map(|r| {
            metrics
                .iter()
                .map(|m| r.iter().map(m.value).collect())
                .collect()
        })
        .collect();
    let mut estimates = Vec::new();
    let mut differences = Vec::new();
    for (v, per_metric) in values.iter().enumerate() {
        let mut e = Vec::new();
        let mut d = Vec::new();
        for (j, m) in metrics.iter().enumerate() {
            e.push(batch::estimate(&per_metric[j], m.name)?);
            if v > 0 {
                d.push(
                    paired_difference_present(&values[0][j], &per_metric[j])
                        .with_context(|| format!("{}: paired difference", m.name))?,
                );
            }
        }
        estimates.push(e);
        differences.push(d);
    }
    Ok(Table {
        metrics,
        estimates,
        differences,
    })
}

/// `mean ± half` with the metric's decimals; `(n=…)` where fewer than `runs`.
fn cell(e: Option<&Estimate>, m: &Metric, runs: usize, signed: bool) -> String {
    let Some(e) = e else {
        return "–".to_string();
    };
    let d = m.decimals;
    let mut s = if signed {
        format!("{:+.d$}", e.mean)
    } else {
        format!("{:.d$}", e.mean)
    };
    if let Some(h) = e.half_width {
        let _ = write!(s, " ± {h:.d$}");
    }
    if signed && e.excludes_zero() {
        s.push('*');
    }
    // n = 1 has no interval: its n is always shown.
    if e.n < runs || e.half_width.is_none() {
        let _ = write!(s, " (n={})", e.n);
    }
    s
}

/// The whole comparison as one JSON object (`compare --json`).
pub(super) fn to_json(
    scenario: &Path,
    fixed: &[(String, toml_edit::Value)],
    variants: &[Variant],
    (a, b): (u64, u64),
    t: &Table,
    front: &[usize],
) -> serde_json::Value {
    let metric_map = |row: &[Option<Estimate>]| -> serde_json::Map<String, serde_json::Value> {
        t.metrics
            .iter()
            .zip(row)
            .map(|(m, e)| (m.key.to_string(), serde_json::json!(e)))
            .collect()
    };
    let settings_json = |settings: &[(String, toml_edit::Value)]| {
        settings
            .iter()
            .map(|(k, x)| (k.clone(), json_value(x)))
            .collect::<serde_json::Map<String, serde_json::Value>>()
    };
    let variants_json: Vec<serde_json::Value> = variants
        .iter()
        .enumerate()
        .map(|(i, v)| {
            serde_json::json!({
                "index": i,
                "label": v.label,
                "baseline": i == 0,
                "settings": settings_json(&v.settings),
                "metrics": metric_map(&t.estimates[i]),
            })
        })
        .collect();
    let differences: Vec<serde_json::Value> = variants
        .iter()
        .enumerate()
        .skip(1)
        .map(|(i, v)| {
            serde_json::json!({
                "variant": i,
                "label": v.label,
                "baseline": 0,
                "metrics": metric_map(&t.differences[i]),
            })
        })
        .collect();
    let metrics: Vec<serde_json::Value> = t
        .metrics
        .iter()
        .map(|m| serde_json::json!({ "key": m.key, "name": m.name, "share": m.share }))
        .collect();
    serde_json::json!({
        "scenario": scenario.display().to_string(),
        "seeds": { "from": a, "to": b },
        "runs_per_variant": b - a,
        "fixed": settings_json(fixed),
        "level": marcopolo::stats::LEVEL,
        "metrics": metrics,
        "variants": variants_json,
        "differences": differences,
        "front": front
            .iter()
            .map(|&i| serde_json::json!({ "variant": i, "label": variants[i].label }))
            .collect::<Vec<_>>(),
        "notes": [NOTE_INTERVALS, NOTE_SHARES, NOTE_MEANS, NOTE_PAIRED],
    })
}

/// Seeds `a..b` (end excluded) as a reader counts them: "seed 4",
/// "seeds 1–3".
pub(super) fn seed_span((a, b): (u64, u64)) -> String {
    match b - a {
        1 => format!("seed {a}"),
        _ => format!("seeds {a}–{}", b - 1),
    }
}

/// The comparison as Markdown tables with their footnotes, on stdout.
pub(super) fn print_tables(
    scenario: &Path,
    fixed: &[(String, toml_edit::Value)],
    variants: &[Variant],
    (a, b): (u64, u64),
    t: &Table,
    front: &[usize],
) {
    let runs = (b - a) as usize;
    println!(
        "{}: {} variant{}, each on {} ({runs} run{}, the same seeds for all)",
        scenario.display(),
        variants.len(),
        if variants.len() == 1 { "" } else { "s" },
        seed_span((a, b)),
        if runs == 1 { "" } else { "s" },
    );
    if !fixed.is_empty() {
        println!("set for every variant: {}", label(fixed));
    }
    println!();
    let header: Vec<&str> = t.metrics.iter().map(|m| m.name).collect();
    println!("| # | variant | {} |", header.join(" | "));
    println!("|---|---|{}", "---|".repeat(header.len()));
    for (i, v) in variants.iter().enumerate() {
        let cells: Vec<String> = t
            .metrics
            .iter()
            .zip(&t.estimates[i])
            .map(|(m, e)| cell(e.as_ref(), m, runs, false))
            .collect();
        let base = if i == 0 { " (baseline)" } else { "" };
        println!("| {i} | {}{base} | {} |", v.label, cells.join(" | "));
    }
    if variants.len() > 1 {
        println!();
        println!("Paired differences from the baseline (variant 0):");
        println!();
        println!("| # | variant | {} |", header.join(" | "));
        println!("|---|---|{}", "---|".repeat(header.len()));
        for (i, v) in variants.iter().enumerate().skip(1) {
            let cells: Vec<String> = t
                .metrics
                .iter()
                .zip(&t.differences[i])
                .map(|(m, e)| cell(e.as_ref(), m, runs, true))
                .collect();
            println!("| {i} | {} | {} |", v.label, cells.join(" | "));
        }
    }
    let on: Vec<String> = front.iter().map(|i| i.to_string()).collect();
    println!();
    println!(
        "On the front (no other variant captures as much for as little distance per sensor): {}",
        if on.is_empty() {
            "none".to_string()
        } else {
            format!("variants {}", on.join(", "))
        }
    );
    println!();
    println!(
        "mean ± half-width of the 95% interval; (n=…) where fewer runs than seeds gave a value."
    );
    for note in [NOTE_INTERVALS, NOTE_SHARES, NOTE_MEANS, NOTE_PAIRED] {
        println!("{note}");
    }
}
