//! `marcopolo report`: statistics and a figure (`figure.rs`) over batch
//! outputs, refusing inputs that mix scenarios or repeat a seed unless told
//! `--allow-mixed`.

use super::figure::figure;
use super::metrics::{
    estimate, metrics_for, share, Metric, NOTE_INTERVALS, NOTE_MEANS, NOTE_SHARES,
};
use super::output::{self, Stamp};
use super::ReportArgs;
use anyhow::{bail, Context};
use marcopolo::game::Summary;
use marcopolo::stats::Estimate;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

/// The summaries of every file and the stamps they carry, refusing (unless
/// `allow_mixed`) inputs that mix scenarios or versions, or hold a seed
/// twice for one scenario. Lines without a stamp are one "unknown scenario".
fn read_summaries(
    files: &[PathBuf],
    allow_mixed: bool,
) -> anyhow::Result<(Vec<Summary>, BTreeSet<Option<Stamp>>)> {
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
    Ok((all, stamps.into_keys().collect()))
}

/// How the figure's title names the scenario: the `--scenario` file's name,
/// once its hash is checked against every line's; else the lines' hash.
fn scenario_name(args: &ReportArgs, stamps: &BTreeSet<Option<Stamp>>) -> anyhow::Result<String> {
    let hashes: BTreeSet<&str> = stamps
        .iter()
        .flatten()
        .map(|s| s.scenario_hash.as_str())
        .collect();
    let Some(path) = &args.scenario else {
        let files: Vec<String> = args
            .files
            .iter()
            .map(|f| {
                f.file_name()
                    .unwrap_or(f.as_os_str())
                    .to_string_lossy()
                    .into_owned()
            })
            .collect();
        let which = match hashes.len() {
            0 => "unknown scenario".to_string(),
            1 => format!("scenario {}", hashes.iter().next().unwrap_or(&"")),
            n => format!("{n} scenarios"),
        };
        return Ok(format!("{} ({which})", files.join(", ")));
    };
    let scenario = crate::cli::load_scenario(path).context("--scenario")?;
    let hash = output::scenario_hash(&scenario);
    if hashes.len() != 1 || !hashes.contains(hash.as_str()) || stamps.contains(&None) {
        bail!(
            "--scenario {}: its hash is {hash}, but the runs are of {}; name the scenario they ran",
            path.display(),
            stamps
                .iter()
                .map(output::describe)
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string()))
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
    let outputs = crate::cli::outputs::ChartOutputs::sort(
        &args.out,
        args.png.as_deref(),
        args.svg.as_deref(),
    )?;
    let (runs, stamps) = read_summaries(&args.files, args.allow_mixed)?;
    let name = scenario_name(&args, &stamps)?;
    let rows: Vec<(&Metric, Option<Estimate>)> = metrics_for(&runs)
        .into_iter()
        .map(|m| {
            let values: Vec<Option<f64>> = runs.iter().map(m.value).collect();
            Ok((m, estimate(&values, m.name)?))
        })
        .collect::<anyhow::Result<_>>()?;
    let notes = [NOTE_INTERVALS, NOTE_SHARES, NOTE_MEANS];
    let json = || {
        let table: serde_json::Map<String, serde_json::Value> = rows
            .iter()
            .map(|(m, e)| (m.name.to_string(), report_json(*e)))
            .collect();
        serde_json::json!({ "runs": runs.len(), "metrics": table, "notes": notes })
    };
    if let Some(path) = &outputs.json {
        std::fs::write(path, json().to_string() + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?;
        crate::cli::outputs::wrote(path);
    }
    if args.json {
        println!("{}", json());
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
    if !outputs.charts.is_empty() {
        let rates: Vec<f64> = runs
            .iter()
            .filter_map(|s| share(s.targets_captured, s.targets_entered))
            .collect();
        let times: Vec<f64> = runs
            .iter()
            .flat_map(|s| s.capture_times.iter().copied())
            .collect();
        let svg = figure(&name, runs.len(), &rates, &times)?;
        for path in &outputs.charts {
            crate::cli::plot::write(path, &svg, 1200)?;
            crate::cli::outputs::wrote(path);
        }
    }
    Ok(ExitCode::SUCCESS)
}
