//! `marcopolo batch` (Monte Carlo runs over seeds, sharded, resumable) and
//! `marcopolo report` (statistics and a figure over batch outputs, in
//! `report.rs`); the output file itself is `output.rs`.

mod output;
mod report;

pub use report::run_report;

use super::BackendArg;
use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use marcopolo::fields::FieldBackend;
use marcopolo::game::{Game, Summary};
use marcopolo::stats::Estimate;
use marcopolo::world::Scenario;
use output::{Appender, Stamp};
use rayon::prelude::*;
use std::cell::RefCell;
use std::collections::BTreeSet;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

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
    /// Compute every run's fields, routes and deployments on a marcopolo
    /// server instead (e.g. http://127.0.0.1:50051), as `sim --server` does.
    #[arg(long, value_name = "URL", conflicts_with = "backend")]
    pub server: Option<String>,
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
    /// Draw capture rate and time to capture as PNG (or .svg).
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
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
        (Some(n), None) => (scenario.game.seed, scenario.game.seed.saturating_add(n)),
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
    let slots: Mutex<Vec<Option<anyhow::Result<Summary>>>> =
        Mutex::new((0..work.len()).map(|_| None).collect());
    run_games_each(work, jobs, backend, None, &|| false, &|i, r| {
        slots.lock().expect("no panics while held")[i] = Some(r);
    })?;
    Ok(slots
        .into_inner()
        .expect("no panics while held")
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect())
}

/// [`run_games`], handing each result to `done(job index, result)` as it
/// finishes (in completion order, from the pool's threads). A job whose turn
/// comes once `stop()` is true is not started; runs in flight finish.
/// With `server`, every run plans on that marcopolo server (one connection
/// per run) and `backend` is not used. The callers check `jobs` and the
/// backend choice first.
fn run_games_each(
    work: &[(&Scenario, u64)],
    jobs: Option<usize>,
    backend: BackendArg,
    server: Option<&str>,
    stop: &(dyn Fn() -> bool + Sync),
    done: &(dyn Fn(usize, anyhow::Result<Summary>) + Sync),
) -> anyhow::Result<()> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()?;
    let bar = ProgressBar::new(work.len() as u64);
    bar.set_style(ProgressStyle::with_template(
        "{bar:40} {pos}/{len} runs, {elapsed} elapsed, eta {eta}",
    )?);
    pool.install(|| {
        work.par_iter()
            .enumerate()
            .for_each(|(i, &(scenario, seed))| {
                if stop() {
                    return;
                }
                let served = |url: &str| -> anyhow::Result<Summary> {
                    let planner = marcopolo::service::RemotePlanner::connect(url, scenario)?;
                    Ok(Game::with_planner(scenario, Box::new(planner), seed, None)?
                        .run()?
                        .0)
                };
                let summary = if let Some(url) = server {
                    served(url)
                } else {
                    BACKEND.with(|cell| -> anyhow::Result<Summary> {
                        let mut slot = cell.borrow_mut();
                        if slot.as_ref().is_none_or(|(arg, _)| *arg != backend) {
                            *slot = Some((backend, backend.open()?));
                        }
                        let (_, opened) = slot.as_mut().expect("just opened");
                        let game = Game::new(scenario, opened.as_mut(), seed, None)?;
                        Ok(game.run()?.0)
                    })
                };
                bar.inc(1);
                done(i, summary.with_context(|| format!("seed {seed}")));
            })
    });
    bar.finish_and_clear();
    Ok(())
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
    let scenario = Scenario::load(&args.scenario)
        .with_context(|| format!("invalid scenario {}", args.scenario.display()))?;
    let (a, b) = seed_range(&scenario, args.runs, args.seeds)?;
    let seeds: Vec<u64> = (a..b)
        .enumerate()
        .filter(|(i, _)| args.shard.is_none_or(|(k, n)| *i as u64 % n == k))
        .map(|(_, s)| s)
        .collect();
    if let Some(0) = args.jobs {
        bail!("--jobs: must be at least 1");
    }
    // A bad backend choice fails before the file is touched.
    if args.server.is_none() {
        args.backend.open()?;
    }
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
        let wanted: BTreeSet<u64> = seeds.iter().copied().collect();
        let outside = held.iter().filter(|s| !wanted.contains(s)).count();
        eprintln!(
            "resuming {}: {} of {} seeds done, {} to run{}",
            args.out.display(),
            seeds.len() - todo.len(),
            seeds.len(),
            todo.len(),
            if outside > 0 {
                format!(" ({outside} lines with seeds outside this batch kept)")
            } else {
                String::new()
            }
        );
    }
    output::stop::install();
    let failed = AtomicBool::new(false);
    let progress = Mutex::new(Progress {
        out,
        done: seeds.len() - todo.len(),
        sim_time: 0.0,
        ran: 0,
        errors: Vec::new(),
    });
    let started = std::time::Instant::now();
    let work: Vec<(&Scenario, u64)> = todo.iter().map(|&s| (&scenario, s)).collect();
    let stop = || failed.load(Ordering::SeqCst) || output::stop::requested().is_some();
    let done = |i: usize, r: anyhow::Result<Summary>| {
        let mut p = progress.lock().expect("no panics while held");
        let seed = work[i].1;
        let written = r.and_then(|summary| {
            let text = output::line(&summary, &stamp)?;
            p.out
                .append(&text)
                .with_context(|| format!("cannot write {}", args.out.display()))?;
            Ok(summary.sim_time)
        });
        match written {
            Ok(t) => {
                p.done += 1;
                p.ran += 1;
                p.sim_time += t;
            }
            Err(e) => {
                failed.store(true, Ordering::SeqCst);
                p.errors.push((seed, e));
            }
        }
    };
    run_games_each(
        &work,
        args.jobs,
        args.backend,
        args.server.as_deref(),
        &stop,
        &done,
    )?;
    let p = progress.into_inner().expect("no panics while held");
    let tally = format!(
        "{} of {} seeds done in {}",
        p.done,
        seeds.len(),
        args.out.display()
    );
    if let Some((_, e)) = p.errors.into_iter().min_by_key(|(seed, _)| *seed) {
        return Err(e.context(format!("{tally}; `--resume` runs the rest")));
    }
    if let Some(sig) = output::stop::requested() {
        if p.done < seeds.len() {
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
