//! The seeded runner that `batch` and `compare` share: one game per
//! `(scenario, seed)` job on a rayon pool, with a progress bar.
//!
//! Each run depends only on its scenario and seed, so the results do not
//! depend on the number of threads. This is not the output format (that is
//! `output.rs`) nor the statistics (`metrics.rs`).

use crate::cli::BackendArg;
use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use marcopolo::fields::FieldBackend;
use marcopolo::game::{Game, Summary};
use marcopolo::service::{RemoteOptions, RemotePlanner};
use marcopolo::world::Scenario;
use rayon::prelude::*;
use std::cell::RefCell;
use std::sync::Mutex;

thread_local! {
    /// Each pool thread's backend, opened on its first run and kept for the
    /// next ones (with the flag value it was opened for).
    static BACKEND: RefCell<Option<(BackendArg, Box<dyn FieldBackend + Send>)>> =
        const { RefCell::new(None) };
}

/// Runs one game per `(scenario, seed)` job over `jobs` threads (all cores
/// when `None`) with a progress bar, and returns the summaries in job order.
///
/// Each run depends only on its scenario and seed, so the results are the same
/// for any number of threads. The backend choice is checked before the pool
/// starts; a run's error names its seed.
pub(crate) fn run_games(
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
/// With `server`, every run plans on those marcopolo servers (over its
/// worker's connections) and `backend` is not used. The callers check `jobs` and the
/// backend choice first.
pub(crate) fn run_games_each(
    work: &[(&Scenario, u64)],
    jobs: Option<usize>,
    backend: BackendArg,
    server: Option<&RemoteOptions>,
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
        work.par_iter().enumerate().for_each_init(
            // Each worker's connections, made on its first served run and
            // kept for the next ones (rayon may make a few per worker).
            || None,
            |connected: &mut Option<RemotePlanner>, (i, &(scenario, seed))| {
                if stop() {
                    return;
                }
                let summary = match server {
                    Some(options) => play_served(scenario, seed, options, connected),
                    None => play_local(scenario, seed, backend),
                };
                bar.inc(1);
                done(i, summary.with_context(|| format!("seed {seed}")));
            },
        )
    });
    bar.finish_and_clear();
    Ok(())
}

/// One game planned on the marcopolo servers, over the worker's
/// connections (made now if it has none: a failure is this run's error,
/// and the next run tries again).
fn play_served(
    scenario: &Scenario,
    seed: u64,
    options: &RemoteOptions,
    connected: &mut Option<RemotePlanner>,
) -> anyhow::Result<Summary> {
    let planner = match connected {
        Some(planner) => planner.sibling(),
        None => connected
            .insert(RemotePlanner::connect_to(options)?)
            .sibling(),
    };
    Ok(Game::with_planner(scenario, Box::new(planner), seed, None)?
        .run()?
        .0)
}

/// One game on this thread's backend, opening it (again) when the thread has
/// none yet or one opened for another flag value.
fn play_local(scenario: &Scenario, seed: u64, backend: BackendArg) -> anyhow::Result<Summary> {
    BACKEND.with(|cell| {
        let mut slot = cell.borrow_mut();
        if slot.as_ref().is_none_or(|(arg, _)| *arg != backend) {
            *slot = Some((backend, backend.open()?));
        }
        let (_, opened) = slot.as_mut().expect("just opened");
        let game = Game::new(scenario, opened.as_mut(), seed, None)?;
        Ok(game.run()?.0)
    })
}
