//! `marcopolo batch` (Monte Carlo runs over seeds, sharded) and
//! `marcopolo report` (statistics and a figure over batch outputs).

use super::BackendArg;
use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use marcopolo::fields::FieldBackend;
use marcopolo::game::{Game, Summary};
use marcopolo::stats::Estimate;
use marcopolo::world::Scenario;
use rayon::prelude::*;
use std::cell::RefCell;
use std::fmt::Write as _;
use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `marcopolo batch`.
#[derive(Debug, clap::Args)]
pub struct BatchArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Runs, with seeds from the scenario's `[game] seed` upwards.
    #[arg(long, conflicts_with = "seeds")]
    pub runs: Option<u64>,
    /// Seeds `A..B` (half-open).
    #[arg(long, value_parser = parse_seeds)]
    pub seeds: Option<(u64, u64)>,
    /// Run only shard `I/N`: the seeds whose position in the list is I mod N.
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<(u64, u64)>,
    /// Parallel runs (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Field backend of every run.
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: BackendArg,
    /// Output: one JSON summary line per run, in seed order.
    #[arg(long, value_name = "FILE.jsonl")]
    pub out: PathBuf,
}

/// Arguments of `marcopolo report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// Batch outputs (JSON Lines); shards concatenate.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Draw capture rate and time to capture as PNG (or .svg).
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// Print the table as JSON.
    #[arg(long)]
    pub json: bool,
}

pub(super) fn parse_seeds(text: &str) -> Result<(u64, u64), String> {
    let (a, b) = text
        .split_once("..")
        .ok_or_else(|| format!("expected A..B, got {text:?}"))?;
    let a: u64 = a.trim().parse().map_err(|e| format!("{a:?}: {e}"))?;
    let b: u64 = b.trim().parse().map_err(|e| format!("{b:?}: {e}"))?;
    if b <= a {
        return Err(format!("empty seed range {a}..{b}"));
    }
    Ok((a, b))
}

fn parse_shard(text: &str) -> Result<(u64, u64), String> {
    let (i, n) = text
        .split_once('/')
        .ok_or_else(|| format!("expected I/N, got {text:?}"))?;
    let i: u64 = i.trim().parse().map_err(|e| format!("{i:?}: {e}"))?;
    let n: u64 = n.trim().parse().map_err(|e| format!("{n:?}: {e}"))?;
    if n == 0 || i >= n {
        return Err(format!("shard {i}/{n}: need 0 <= I < N"));
    }
    Ok((i, n))
}

thread_local! {
    /// Each pool thread's backend, opened on its first run and kept for the
    /// next ones (with the flag value it was opened for).
    static BACKEND: RefCell<Option<(BackendArg, Box<dyn FieldBackend + Send>)>> =
        const { RefCell::new(None) };
}

/// The seeds `A..B` of `--runs N` (the scenario's `[game] seed` upwards) or
/// `--seeds A..B`.
pub(super) fn seed_range(
    scenario: &Scenario,
    runs: Option<u64>,
    seeds: Option<(u64, u64)>,
) -> anyhow::Result<(u64, u64)> {
    Ok(match (runs, seeds) {
        (Some(0), _) => bail!("--runs: must be at least 1"),
        (Some(n), None) => (
            scenario.game.game.seed,
            scenario.game.game.seed.saturating_add(n),
        ),
        (None, Some(range)) => range,
        (None, None) => bail!("give --runs N or --seeds A..B"),
        (Some(_), Some(_)) => bail!("give --runs N or --seeds A..B, not both"),
    })
}

/// Runs one game per `(scenario, seed)` job over `jobs` threads (all cores
/// when `None`) with a progress bar, and returns the summaries in job order.
///
/// Each run depends only on its scenario and seed, so the results are the same
/// for any number of threads. The backend choice is checked before the pool
/// starts; a run's error names its seed.
pub(super) fn run_games(
    work: &[(&Scenario, u64)],
    jobs: Option<usize>,
    backend: BackendArg,
) -> anyhow::Result<Vec<anyhow::Result<Summary>>> {
    if let Some(0) = jobs {
        bail!("--jobs: must be at least 1");
    }
    // Fail on a bad backend choice before starting the pool.
    backend.open()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()?;
    let bar = ProgressBar::new(work.len() as u64);
    bar.set_style(ProgressStyle::with_template(
        "{bar:40} {pos}/{len} runs, {elapsed} elapsed, eta {eta}",
    )?);
    let results = pool.install(|| {
        work.par_iter()
            .map(|&(scenario, seed)| {
                let summary = BACKEND.with(|cell| -> anyhow::Result<Summary> {
                    let mut slot = cell.borrow_mut();
                    if slot.as_ref().is_none_or(|(arg, _)| *arg != backend) {
                        *slot = Some((backend, backend.open()?));
                    }
                    let (_, opened) = slot.as_mut().expect("just opened");
                    let game = Game::new(scenario, opened.as_mut(), seed, None)?;
                    Ok(game.run()?.0)
                });
                bar.inc(1);
                summary.with_context(|| format!("seed {seed}"))
            })
            .collect()
    });
    bar.finish_and_clear();
    Ok(results)
}

pub fn run_batch(args: BatchArgs) -> anyhow::Result<ExitCode> {
    let scenario = Scenario::load(&args.scenario)
        .with_context(|| format!("invalid scenario {}", args.scenario.display()))?;
    let (a, b) = seed_range(&scenario, args.runs, args.seeds)?;
    let seeds: Vec<u64> = (a..b)
        .enumerate()
        .filter(|(i, _)| args.shard.is_none_or(|(k, n)| *i as u64 % n == k))
        .map(|(_, s)| s)
        .collect();
    let started = std::time::Instant::now();
    let work: Vec<(&Scenario, u64)> = seeds.iter().map(|&s| (&scenario, s)).collect();
    let results = run_games(&work, args.jobs, args.backend)?;
    let mut out = std::io::BufWriter::new(
        std::fs::File::create(&args.out)
            .with_context(|| format!("cannot create {}", args.out.display()))?,
    );
    let mut sim_time = 0.0;
    for r in results {
        let summary = r?;
        sim_time += summary.sim_time;
        serde_json::to_writer(&mut out, &summary)?;
        out.write_all(b"\n")?;
    }
    out.flush()?;
    let wall = started.elapsed().as_secs_f64();
    eprintln!(
        "{} runs in {wall:.2} s: {:.1} runs per minute, {:.0}× real time overall; wrote {}",
        seeds.len(),
        seeds.len() as f64 / wall * 60.0,
        sim_time / wall,
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// One number per run, from its summary; `None` where the run has no value
/// (a share of zero targets, a mean of no captures).
pub(super) struct Metric {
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
fn share(a: u32, b: u32) -> Option<f64> {
    (b > 0).then(|| a as f64 / b as f64)
}

/// The mean of a run's values (its captures' times, its sensors' distances).
fn mean_of(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

/// Every per-run metric, in table order (SPEC §8).
pub(super) const METRICS: &[Metric] = &[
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

/// The estimate of a metric's present values, `None` when no run has one.
pub(super) fn estimate(values: &[Option<f64>], what: &str) -> anyhow::Result<Option<Estimate>> {
    Estimate::of_present(values).with_context(|| what.to_string())
}

/// What the tables of `report` and `compare` say about how they count.
pub(super) const NOTE_INTERVALS: &str = "Intervals: 95% of the mean, Student's t with n - 1 degrees of freedom over per-run values; n = 1 has none.";
/// See [`NOTE_INTERVALS`].
pub(super) const NOTE_SHARES: &str = "Shares are of the targets that entered (investigation success: of the investigations launched); a run with none gives no value.";
/// See [`NOTE_INTERVALS`].
pub(super) const NOTE_MEANS: &str = "Time to capture and distance per sensor: the mean over runs of each run's mean (its captures, its sensors), not pooled; a run without captures gives no time.";

fn read_summaries(files: &[PathBuf]) -> anyhow::Result<Vec<Summary>> {
    let mut all = Vec::new();
    for path in files {
        let file =
            std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
        for (i, line) in std::io::BufReader::new(file).lines().enumerate() {
            let line = line?;
            if line.trim().is_empty() {
                continue;
            }
            let s: Summary = serde_json::from_str(&line)
                .with_context(|| format!("{}:{}: not a run summary", path.display(), i + 1))?;
            all.push(s);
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
    let runs = read_summaries(&args.files)?;
    let rows: Vec<(&Metric, Option<Estimate>)> = METRICS
        .iter()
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
