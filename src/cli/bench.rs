//! `marcopolo bench`: timings of whole field sets on synthetic worlds.
//!
//! Prints one table row per (size, sensors, backend) as soon as it is measured,
//! so long runs show progress. The figure of merit is cell·sensor·θ
//! evaluations of the gain windows per second.

use super::BackendArg;
use marcopolo::fields::FieldProblem;
use marcopolo::grid::CellGrid;
use marcopolo::world::synthetic::square_world;
use std::process::ExitCode;
use std::time::Instant;

/// Benchmarks.
#[derive(Debug, clap::Subcommand)]
pub enum BenchCommand {
    /// Time full field sets at several grid sizes and sensor counts.
    Fields(FieldsArgs),
}

/// Arguments of `marcopolo bench fields`.
#[derive(Debug, clap::Args)]
pub struct FieldsArgs {
    /// Grid sides in cells (the grid is side × side).
    #[arg(long, value_delimiter = ',', default_values_t = [64usize, 128, 256, 512])]
    pub sizes: Vec<usize>,
    /// Sensor counts.
    #[arg(long, value_delimiter = ',', default_values_t = [4usize, 16, 64])]
    pub sensors: Vec<usize>,
    /// Backends to time side by side.
    #[arg(long, value_delimiter = ',', value_enum, default_values_t = [BackendArg::Cpu])]
    pub backend: Vec<BackendArg>,
    /// Line-space angles N_θ.
    #[arg(long, default_value_t = 360)]
    pub n_theta: u32,
    /// Line-space offsets N_ρ.
    #[arg(long, default_value_t = 1024)]
    pub n_rho: u32,
    /// Timed repetitions per row (the minimum is reported).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub repeats: u32,
    /// Print one JSON object per row instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(cmd: BenchCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        BenchCommand::Fields(args) => fields(args),
    }
}

fn fields(args: FieldsArgs) -> anyhow::Result<ExitCode> {
    if let Some(bad) = args.sizes.iter().find(|&&s| !(8..=4096).contains(&s)) {
        anyhow::bail!("--sizes: {bad} is out of range, expected 8..=4096 cells per side");
    }
    if let Some(bad) = args.sensors.iter().find(|&&s| !(1..=1024).contains(&s)) {
        anyhow::bail!("--sensors: {bad} is out of range, expected 1..=1024");
    }
    if args.n_theta == 0 || args.n_rho == 0 {
        anyhow::bail!("--n-theta and --n-rho must be at least 1");
    }
    if !args.json {
        println!(
            "| cells | sensors | backend | time per field set (ms) | Meval/s (cell·sensor·θ) |"
        );
        println!("|---|---|---|---|---|");
    }
    for &size in &args.sizes {
        for &n in &args.sensors {
            let scenario = square_world(size, n, args.n_theta, args.n_rho, 7);
            let grid = CellGrid::new(&scenario);
            let problem = FieldProblem::new(&scenario, &grid);
            for &choice in &args.backend {
                let mut backend = choice.create()?;
                let mut best = f64::INFINITY;
                for _ in 0..args.repeats {
                    let t = Instant::now();
                    let out = backend.compute(&problem)?;
                    best = best.min(t.elapsed().as_secs_f64());
                    std::hint::black_box(out);
                }
                let evals = (size * size * n) as f64 * args.n_theta as f64;
                let rate = evals / best / 1e6;
                if args.json {
                    println!(
                        "{}",
                        serde_json::json!({
                            "cells": size * size, "side": size, "sensors": n,
                            "backend": backend.name(), "seconds": best, "meval_per_s": rate,
                            "n_theta": args.n_theta, "n_rho": args.n_rho,
                        })
                    );
                } else {
                    println!(
                        "| {size}² | {n} | {} | {:.1} | {rate:.0} |",
                        backend.name(),
                        best * 1e3
                    );
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
