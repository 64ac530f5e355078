//! `marcopolo report`: statistics and a figure over batch outputs, refusing
//! inputs that mix scenarios or repeat a seed unless told `--allow-mixed`.

use super::metrics::{
    estimate, metrics_for, share, Metric, NOTE_INTERVALS, NOTE_MEANS, NOTE_SHARES,
};
use super::output::{self, Stamp};
use super::ReportArgs;
use anyhow::bail;
use marcopolo::game::Summary;
use marcopolo::stats::Estimate;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

/// The summaries of every file, refusing (unless `allow_mixed`) inputs that
/// mix scenarios or versions, or hold a seed twice for one scenario. Lines
/// without a stamp are one "unknown scenario".
fn read_summaries(files: &[PathBuf], allow_mixed: bool) -> anyhow::Result<Vec<Summary>> {
    let mut all = Vec::new();
    // Which files hold each stamp, and where each (stamp, seed) was first seen.
    let mut stamps: BTreeMap<Option<Stamp>, BTreeSet<String>> = BTreeMap::new();
    let mut seen: HashMap<(Option<Stamp>, u64), String> = HashMap::new();
    let mut repeats: Vec<String> = Vec::new();
    for path in files {
        let name = path.display().to_string();
        for r in output::read(path, false)?.records {
            stamps
                .entry(r.stamp.clone())
                .or_default()
                .insert(name.clone());
            let at = format!("{name}:{}", r.line);
            match seen.entry((r.stamp, r.summary.seed)) {
                std::collections::hash_map::Entry::Occupied(first) => repeats.push(format!(
                    "seed {} at {} and {at}",
                    r.summary.seed,
                    first.get()
                )),
                std::collections::hash_map::Entry::Vacant(slot) => {
                    slot.insert(at);
                }
            }
            all.push(r.summary);
        }
    }
    if all.is_empty() {
        bail!(
            "no run summaries in {}",
            files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let mixed = (stamps.len() > 1).then(|| {
        stamps
            .iter()
            .map(|(stamp, names)| {
                format!(
                    "{}: {}",
                    output::describe(stamp),
                    names.iter().cloned().collect::<Vec<_>>().join(", ")
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    });
    let repeated = (!repeats.is_empty()).then(|| {
        let shown = repeats.len().min(10);
        let mut text = repeats[..shown].join("; ");
        if repeats.len() > shown {
            let _ = write!(text, "; and {} more", repeats.len() - shown);
        }
        text
    });
    if allow_mixed {
        if let Some(m) = mixed {
            eprintln!("note: --allow-mixed: the inputs mix {m}");
        }
        if let Some(r) = repeated {
            eprintln!("note: --allow-mixed: repeated {r}");
        }
    } else if let Some(m) = mixed {
        bail!(
            "the inputs mix scenarios or versions: {m}; report them apart, or pass --allow-mixed"
        );
    } else if let Some(r) = repeated {
        bail!("the inputs repeat runs: {r}; a seed should be counted once (pass --allow-mixed to count it again)");
    }
    Ok(all)
}

/// A report row as JSON: the estimate's keys, and `std`, `ci_low` and
/// `ci_high` as before (`null` where n = 1).
fn report_json(e: Option<Estimate>) -> serde_json::Value {
    let Some(e) = e else {
        return serde_json::Value::Null;
    };
    let mut v = serde_json::to_value(e).unwrap_or_default();
    if let Some(map) = v.as_object_mut() {
        map.insert("std".into(), serde_json::json!(e.sd));
        map.insert("ci_low".into(), serde_json::json!(e.lo));
        map.insert("ci_high".into(), serde_json::json!(e.hi));
    }
    v
}

pub fn run_report(args: ReportArgs) -> anyhow::Result<ExitCode> {
    if let Some(path) = &args.png {
        marcopolo::render::check_extension(path)?;
    }
    let runs = read_summaries(&args.files, args.allow_mixed)?;
    let rows: Vec<(&Metric, Option<Estimate>)> = metrics_for(&runs)
        .into_iter()
        .map(|m| {
            let values: Vec<Option<f64>> = runs.iter().map(m.value).collect();
            Ok((m, estimate(&values, m.name)?))
        })
        .collect::<anyhow::Result<_>>()?;
    let notes = [NOTE_INTERVALS, NOTE_SHARES, NOTE_MEANS];
    if args.json {
        let table: serde_json::Map<String, serde_json::Value> = rows
            .iter()
            .map(|(m, e)| (m.name.to_string(), report_json(*e)))
            .collect();
        println!(
            "{}",
            serde_json::json!({ "runs": runs.len(), "metrics": table, "notes": notes })
        );
    } else {
        println!("{} runs", runs.len());
        println!("| metric | n | mean | std | 95% interval of the mean |");
        println!("|---|---|---|---|---|");
        for (m, e) in &rows {
            let d = m.decimals.max(4);
            match e {
                Some(e) => match (e.sd, e.lo, e.hi) {
                    (Some(sd), Some(lo), Some(hi)) => println!(
                        "| {} | {} | {:.d$} | {sd:.d$} | [{lo:.d$}, {hi:.d$}] |",
                        m.name, e.n, e.mean
                    ),
                    _ => println!(
                        "| {} | {} | {:.d$} | – | none (n = 1) |",
                        m.name, e.n, e.mean
                    ),
                },
                None => println!("| {} | 0 | – | – | – |", m.name),
            }
        }
        println!();
        for note in notes {
            println!("{note}");
        }
    }
    if let Some(path) = &args.png {
        let rates: Vec<f64> = runs
            .iter()
            .filter_map(|s| share(s.targets_captured, s.targets_entered))
            .collect();
        let times: Vec<f64> = runs
            .iter()
            .flat_map(|s| s.capture_times.iter().copied())
            .collect();
        let svg = figure(&rates, &times);
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
        {
            std::fs::write(path, marcopolo::render::png(&svg, 1000)?)?;
        } else {
            std::fs::write(path, svg)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Two histograms side by side: capture rate per run, and time to capture.
fn figure(rates: &[f64], times: &[f64]) -> String {
    let mut out = String::from(
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 200 80" width="1000" height="400"><rect width="200" height="80" fill="white"/>"#,
    );
    let mut panel = |x0: f64, values: &[f64], lo: f64, hi: f64, colour: &str| {
        let bins = 10;
        let mut counts = vec![0usize; bins];
        for &v in values {
            let b = (((v - lo) / (hi - lo).max(1e-9)) * bins as f64)
                .floor()
                .clamp(0.0, (bins - 1) as f64) as usize;
            counts[b] += 1;
        }
        let top = *counts.iter().max().unwrap_or(&1).max(&1) as f64;
        let _ = write!(
            out,
            r#"<line x1="{x0}" y1="70" x2="{}" y2="70" stroke="black" stroke-width="0.4"/>"#,
            x0 + 80.0
        );
        let _ = write!(
            out,
            r#"<line x1="{x0}" y1="10" x2="{x0}" y2="70" stroke="black" stroke-width="0.4"/>"#
        );
        for (i, &c) in counts.iter().enumerate() {
            let h = 60.0 * c as f64 / top;
            let _ = write!(
                out,
                r#"<rect x="{:.2}" y="{:.2}" width="7.6" height="{h:.2}" fill="{colour}"/>"#,
                x0 + 0.2 + i as f64 * 8.0,
                70.0 - h
            );
        }
    };
    panel(10.0, rates, 0.0, 1.0, "seagreen");
    let t_max = times.iter().copied().fold(1.0f64, f64::max);
    panel(110.0, times, 0.0, t_max, "steelblue");
    out.push_str(r#"<text x="10" y="78" font-size="4">capture rate per run (0 to 1)</text>"#);
    let _ = write!(
        out,
        r#"<text x="110" y="78" font-size="4">time to capture (0 to {t_max:.0} s)</text>"#
    );
    out.push_str("</svg>\n");
    out
}
