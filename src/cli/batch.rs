//! `marcopolo batch` (Monte Carlo runs over seeds, sharded) and
//! `marcopolo report` (statistics and a figure over batch outputs).

use super::BackendArg;
use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use marcopolo::fields::FieldBackend;
use marcopolo::game::{Game, Summary};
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

fn parse_seeds(text: &str) -> Result<(u64, u64), String> {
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
    static BACKEND: RefCell<Option<Box<dyn FieldBackend + Send>>> = const { RefCell::new(None) };
}

pub fn run_batch(args: BatchArgs) -> anyhow::Result<ExitCode> {
    let scenario = Scenario::load(&args.scenario)
        .with_context(|| format!("invalid scenario {}", args.scenario.display()))?;
    let (a, b) = match (args.runs, args.seeds) {
        (Some(0), _) => bail!("--runs: must be at least 1"),
        (Some(n), None) => (
            scenario.game.game.seed,
            scenario.game.game.seed.saturating_add(n),
        ),
        (None, Some(range)) => range,
        (None, None) => bail!("give --runs N or --seeds A..B"),
        (Some(_), Some(_)) => unreachable!("clap rejects both"),
    };
    let seeds: Vec<u64> = (a..b)
        .enumerate()
        .filter(|(i, _)| args.shard.is_none_or(|(k, n)| *i as u64 % n == k))
        .map(|(_, s)| s)
        .collect();
    if let Some(0) = args.jobs {
        bail!("--jobs: must be at least 1");
    }
    // Fail on a bad backend choice before starting the pool.
    args.backend.open()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()?;
    let bar = ProgressBar::new(seeds.len() as u64);
    bar.set_style(ProgressStyle::with_template(
        "{bar:40} {pos}/{len} runs, {elapsed} elapsed, eta {eta}",
    )?);
    let started = std::time::Instant::now();
    let results: Vec<anyhow::Result<Summary>> = pool.install(|| {
        seeds
            .par_iter()
            .map(|&seed| {
                let summary = BACKEND.with(|cell| -> anyhow::Result<Summary> {
                    let mut slot = cell.borrow_mut();
                    if slot.is_none() {
                        *slot = Some(args.backend.open()?);
                    }
                    let backend = slot.as_mut().expect("just opened");
                    let game = Game::new(&scenario, backend.as_mut(), seed, None)?;
                    Ok(game.run()?.0)
                });
                bar.inc(1);
                summary.with_context(|| format!("seed {seed}"))
            })
            .collect()
    });
    bar.finish_and_clear();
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

/// Mean, standard deviation and 95% interval of the mean.
#[derive(Debug, Clone, Copy, serde::Serialize)]
struct Stats {
    n: usize,
    mean: f64,
    std: f64,
    ci_low: f64,
    ci_high: f64,
}

fn stats(values: &[f64]) -> Option<Stats> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let std = if n > 1 {
        (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    let half = 1.96 * std / (n as f64).sqrt();
    Some(Stats {
        n,
        mean,
        std,
        ci_low: mean - half,
        ci_high: mean + half,
    })
}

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

pub fn run_report(args: ReportArgs) -> anyhow::Result<ExitCode> {
    let runs = read_summaries(&args.files)?;
    let per_run =
        |f: &dyn Fn(&Summary) -> Option<f64>| runs.iter().filter_map(f).collect::<Vec<f64>>();
    let rate = |a: u32, b: u32| (b > 0).then(|| a as f64 / b as f64);
    let rows: Vec<(&str, Vec<f64>)> = vec![
        (
            "targets entered",
            per_run(&|s| Some(s.targets_entered as f64)),
        ),
        (
            "capture rate",
            per_run(&|s| rate(s.targets_captured, s.targets_entered)),
        ),
        (
            "escape rate",
            per_run(&|s| rate(s.targets_escaped, s.targets_entered)),
        ),
        (
            "detected (>= 1)",
            per_run(&|s| rate(s.targets_detected, s.targets_entered)),
        ),
        (
            "detected (>= k-1)",
            per_run(&|s| rate(s.targets_partially_observed, s.targets_entered)),
        ),
        (
            "detected (>= k)",
            per_run(&|s| rate(s.targets_fully_observed, s.targets_entered)),
        ),
        (
            "time to capture (s)",
            runs.iter()
                .flat_map(|s| s.capture_times.iter().copied())
                .collect(),
        ),
        ("detections", per_run(&|s| Some(s.detections as f64))),
        (
            "investigations",
            per_run(&|s| Some(s.investigations as f64)),
        ),
        (
            "investigations succeeded",
            per_run(&|s| Some(s.investigations_succeeded as f64)),
        ),
        ("pursuits", per_run(&|s| Some(s.pursuits as f64))),
        (
            "distance per sensor (m)",
            runs.iter()
                .flat_map(|s| s.distance_per_sensor.iter().map(|&d| d as f64))
                .collect(),
        ),
        ("mean P_S^k", per_run(&|s| Some(s.mean_p_track_k))),
        (
            "mean area coverage",
            per_run(&|s| Some(s.mean_area_coverage)),
        ),
    ];
    if args.json {
        let table: serde_json::Map<String, serde_json::Value> = rows
            .iter()
            .map(|(name, v)| {
                (
                    name.to_string(),
                    serde_json::to_value(stats(v)).unwrap_or_default(),
                )
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({ "runs": runs.len(), "metrics": table })
        );
    } else {
        println!("{} runs", runs.len());
        println!("| metric | n | mean | std | 95% interval of the mean |");
        println!("|---|---|---|---|---|");
        for (name, values) in &rows {
            match stats(values) {
                Some(s) => println!(
                    "| {name} | {} | {:.4} | {:.4} | [{:.4}, {:.4}] |",
                    s.n, s.mean, s.std, s.ci_low, s.ci_high
                ),
                None => println!("| {name} | 0 | – | – | – |"),
            }
        }
    }
    if let Some(path) = &args.png {
        marcopolo::render::check_extension(path)?;
        let rates: Vec<f64> = runs
            .iter()
            .filter_map(|s| rate(s.targets_captured, s.targets_entered))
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
