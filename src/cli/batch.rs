//! `marcopolo batch` (Monte Carlo runs over seeds, sharded, resumable) and
//! `marcopolo report` (statistics and a figure over batch outputs, in
//! `report.rs` and `figure.rs`); the output file itself is `output.rs`, the seeded runner
//! that `compare` shares is `runner.rs`, the per-run metrics `metrics.rs`.

mod figure;
mod metrics;
mod output;
mod report;
mod runner;

pub use report::run_report;

pub(super) use metrics::{
    estimate, Metric, METRICS, NOTE_INTERVALS, NOTE_MEANS, NOTE_SHARES, SENSING_METRICS,
};
pub(super) use runner::run_games;

use super::BackendArg;
use anyhow::{bail, Context};
use marcopolo::game::Summary;
use marcopolo::world::Scenario;
use output::{Appender, Stamp};
use runner::run_games_each;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Instant;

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
    #[arg(long, value_enum, default_value = "cpu", conflicts_with = "server")]
    pub backend: BackendArg,
    /// (As `sim --server`: every run's fields, routes and deployments come
    /// from the servers, each run over its own connections.)
    #[command(flatten)]
    pub remote: super::remote::ServerArgs,
    /// Output: one JSON summary line per run, written as each run finishes
    /// and sorted into seed order when the batch completes.
    #[arg(long, value_name = "FILE.jsonl")]
    pub out: PathBuf,
    /// Keep the runs `--out` already holds (same scenario and version, or an
    /// error) and run only the missing seeds; a torn last line is cut away.
    #[arg(long)]
    pub resume: bool,
}

/// Arguments of `marcopolo report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// Batch outputs (JSON Lines); shards concatenate.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Write a file, by its extension: `.svg` or `.png` the figure (capture
    /// rate and time to capture), `.json` the table as JSON. Repeat for
    /// several.
    #[arg(long, value_name = "FILE")]
    pub out: Vec<PathBuf>,
    /// The figure as PNG (or .svg); the same as `--out FILE.png`.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// The figure as SVG (text as text); the same as `--out FILE.svg`.
    #[arg(long, value_name = "FILE.svg")]
    pub svg: Option<PathBuf>,
    /// The scenario the runs played, to name it in the figure's title (its
    /// hash must be the runs'); without it the title names the hash.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Print the table as JSON.
    #[arg(long)]
    pub json: bool,
    /// Accept inputs that mix scenarios (or versions) or repeat a seed.
    #[arg(long)]
    pub allow_mixed: bool,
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

/// The seeds `A..B` of `--runs N` (the scenario's `[game] seed` upwards) or
/// `--seeds A..B`.
pub(super) fn seed_range(
    scenario: &Scenario,
    runs: Option<u64>,
    seeds: Option<(u64, u64)>,
) -> anyhow::Result<(u64, u64)> {
    Ok(match (runs, seeds) {
        (Some(0), _) => bail!("--runs: must be at least 1"),
        (Some(n), None) => (scenario.game.seed, scenario.game.seed.saturating_add(n)),
        (None, Some(range)) => range,
        (None, None) => bail!("give --runs N or --seeds A..B"),
        (Some(_), Some(_)) => bail!("give --runs N or --seeds A..B, not both"),
    })
}

/// What the runs of a batch have given so far.
struct Progress {
    out: Appender,
    /// Seeds of the batch written to the file (before and during this run).
    done: usize,
    sim_time: f64,
    ran: usize,
    /// The first failures (a run's or a write's), with their seeds.
    errors: Vec<(u64, anyhow::Error)>,
}

impl Progress {
    /// Appends a run's summary line to the file (`path` names it in the
    /// error) and counts the run.
    fn record(&mut self, summary: &Summary, stamp: &Stamp, path: &Path) -> anyhow::Result<()> {
        let text = output::line(summary, stamp)?;
        self.out
            .append(&text)
            .with_context(|| format!("cannot write {}", path.display()))?;
        self.done += 1;
        self.ran += 1;
        self.sim_time += summary.sim_time;
        Ok(())
    }
}

/// The seeds the file already holds, after checking that every line is this
/// scenario's; cuts a torn last line away.
fn resume_from(args: &BatchArgs, stamp: &Stamp) -> anyhow::Result<(Appender, BTreeSet<u64>)> {
    let path = &args.out;
    if !path.exists() {
        eprintln!("{}: nothing to resume, starting the batch", path.display());
        return Ok((Appender::create(path)?, BTreeSet::new()));
    }
    let contents = output::read(path, true)?;
    let mut held = BTreeSet::new();
    for r in &contents.records {
        let at = format!("{}:{}", path.display(), r.line);
        match &r.stamp {
            None => bail!(
                "--resume: {at} has no scenario_hash (written before batches were stamped), \
                 so it cannot be checked against {}; run without --resume to replace the file, \
                 or choose another --out",
                args.scenario.display()
            ),
            Some(s) if s.scenario_hash != stamp.scenario_hash => bail!(
                "--resume: {at} belongs to another scenario: its scenario_hash is {}, \
                 {} has {}; run without --resume to replace the file, or choose another --out",
                s.scenario_hash,
                args.scenario.display(),
                stamp.scenario_hash
            ),
            Some(s) if s.version != stamp.version => bail!(
                "--resume: {at} was written by marcopolo {}, this is marcopolo {}; \
                 run without --resume to replace the file, or choose another --out",
                s.version,
                stamp.version
            ),
            Some(_) => {}
        }
        if !held.insert(r.summary.seed) {
            bail!(
                "--resume: {} holds seed {} twice (line {} again); remove one",
                path.display(),
                r.summary.seed,
                r.line
            );
        }
    }
    if let Some(line) = contents.torn {
        eprintln!(
            "{}:{line}: torn last line (an interrupted write) cut away; its seed runs again",
            path.display()
        );
    }
    let out = Appender::resume(path, contents.good_len, contents.missing_newline)?;
    Ok((out, held))
}

pub fn run_batch(args: BatchArgs) -> anyhow::Result<ExitCode> {
    let scenario = crate::cli::load_scenario(&args.scenario)?;
    let seeds = shard_seeds(&args, &scenario)?;
    check_runner(&args)?;
    let stamp = Stamp::of(&scenario);
    let (out, held) = if args.resume {
        resume_from(&args, &stamp)?
    } else {
        (Appender::create(&args.out)?, BTreeSet::new())
    };
    let todo: Vec<u64> = seeds
        .iter()
        .copied()
        .filter(|s| !held.contains(s))
        .collect();
    if args.resume && !held.is_empty() {
        announce_resume(&args.out, &seeds, todo.len(), &held);
    }
    output::stop::install();
    let started = Instant::now();
    let done_before = seeds.len() - todo.len();
    let progress = run_missing(&args, &scenario, &stamp, &todo, out, done_before)?;
    finish(&args, seeds.len(), progress, started)
}

/// The seeds of this batch: the range of `--runs` or `--seeds`, cut to the
/// positions of `--shard I/N`.
fn shard_seeds(args: &BatchArgs, scenario: &Scenario) -> anyhow::Result<Vec<u64>> {
    let (a, b) = seed_range(scenario, args.runs, args.seeds)?;
    Ok((a..b)
        .enumerate()
        .filter(|(i, _)| args.shard.is_none_or(|(k, n)| *i as u64 % n == k))
        .map(|(_, s)| s)
        .collect())
}

/// Checks `--jobs` and the backend choice, so that a bad one fails before
/// the output file is touched.
fn check_runner(args: &BatchArgs) -> anyhow::Result<()> {
    if let Some(0) = args.jobs {
        bail!("--jobs: must be at least 1");
    }
    if args.remote.options()?.is_none() {
        args.backend.open()?;
    }
    Ok(())
}

/// Tells how much of the batch `out` already holds, and how many lines it
/// keeps for seeds outside this batch.
fn announce_resume(out: &Path, seeds: &[u64], todo: usize, held: &BTreeSet<u64>) {
    let wanted: BTreeSet<u64> = seeds.iter().copied().collect();
    let outside = held.iter().filter(|s| !wanted.contains(s)).count();
    eprintln!(
        "resuming {}: {} of {} seeds done, {} to run{}",
        out.display(),
        seeds.len() - todo,
        seeds.len(),
        todo,
        if outside > 0 {
            format!(" ({outside} lines with seeds outside this batch kept)")
        } else {
            String::new()
        }
    );
}

/// Runs the seeds `todo`, appending each summary to `out` as it finishes;
/// after the first failure (a run's or a write's) or a stop signal no
/// further run starts. `done_before` counts the seeds the file already holds.
fn run_missing(
    args: &BatchArgs,
    scenario: &Scenario,
    stamp: &Stamp,
    todo: &[u64],
    out: Appender,
    done_before: usize,
) -> anyhow::Result<Progress> {
    let failed = AtomicBool::new(false);
    let progress = Mutex::new(Progress {
        out,
        done: done_before,
        sim_time: 0.0,
        ran: 0,
        errors: Vec::new(),
    });
    let work: Vec<(&Scenario, u64)> = todo.iter().map(|&s| (scenario, s)).collect();
    let stop = || failed.load(Ordering::SeqCst) || output::stop::requested().is_some();
    let done = |i: usize, r: anyhow::Result<Summary>| {
        let mut p = progress.lock().expect("no panics while held");
        if let Err(e) = r.and_then(|summary| p.record(&summary, stamp, &args.out)) {
            failed.store(true, Ordering::SeqCst);
            p.errors.push((work[i].1, e));
        }
    };
    run_games_each(
        &work,
        args.jobs,
        args.backend,
        args.remote.options()?.as_ref(),
        &stop,
        &done,
    )?;
    Ok(progress.into_inner().expect("no panics while held"))
}

/// Ends a batch of `seeds` seeds: the lowest seed's failure is the error; a
/// stop signal before the end exits with 128 + the signal; a complete file
/// is sorted into seed order and the rate printed.
fn finish(
    args: &BatchArgs,
    seeds: usize,
    p: Progress,
    started: Instant,
) -> anyhow::Result<ExitCode> {
    let tally = format!(
        "{} of {} seeds done in {}",
        p.done,
        seeds,
        args.out.display()
    );
    if let Some((_, e)) = p.errors.into_iter().min_by_key(|(seed, _)| *seed) {
        return Err(e.context(format!("{tally}; `--resume` runs the rest")));
    }
    if let Some(sig) = output::stop::requested() {
        if p.done < seeds {
            eprintln!(
                "stopped by {}: {tally}; `--resume` runs the rest",
                output::stop::name(sig)
            );
            return Ok(ExitCode::from((128 + sig).clamp(1, 255) as u8));
        }
    }
    output::sort_by_seed(&args.out)?;
    let wall = started.elapsed().as_secs_f64();
    eprintln!(
        "{} runs in {wall:.2} s: {:.1} runs per minute, {:.0}× real time overall; wrote {}",
        p.ran,
        p.ran as f64 / wall * 60.0,
        p.sim_time / wall,
        args.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
