//! `marcopolo bench parity SCENARIO`: every field of a scenario on the CPU
//! and the GPU backend, compared as `tests/parity.rs` does — P_S^k, area
//! coverage, gains and P_R within a tolerance (NaN where the other is NaN),
//! C-target and observation masks identical. The prepared GPU run uses it on
//! a real card, where the test suite never runs.
//!
//! It reports the largest difference of every field and exits 1 when any is
//! over the tolerance; it is not a benchmark of speed (both times are printed
//! only to show what ran).

use marcopolo::fields::cpu::CpuBackend;
use marcopolo::fields::gpu::{GpuBackend, GpuOptions};
use marcopolo::fields::{FieldBackend, FieldProblem, FieldSet};
use marcopolo::grid::CellGrid;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `marcopolo bench parity`.
#[derive(Debug, clap::Args)]
pub struct ParityArgs {
    /// Scenario file (TOML); its tracks give the P_R and C-target fields.
    pub scenario: PathBuf,
    /// Largest absolute difference allowed in P_S^k, area coverage, gains and P_R.
    #[arg(long, default_value_t = 1e-4)]
    pub tolerance: f64,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// The largest |CPU − GPU| of an f32 field, and where NaN disagrees.
fn max_difference(cpu: &[f32], gpu: &[f32]) -> (f64, usize) {
    let mut worst = 0.0f64;
    let mut nan_mismatches = 0;
    for (&c, &g) in cpu.iter().zip(gpu) {
        if c.is_nan() || g.is_nan() {
            nan_mismatches += usize::from(c.is_nan() != g.is_nan());
        } else {
            worst = worst.max((c as f64 - g as f64).abs());
        }
    }
    (worst, nan_mismatches + cpu.len().abs_diff(gpu.len()))
}

fn mask_mismatches(cpu: &[u8], gpu: &[u8]) -> usize {
    cpu.iter().zip(gpu).filter(|(c, g)| c != g).count() + cpu.len().abs_diff(gpu.len())
}

/// One compared field: its name, largest difference, and mismatched entries
/// (NaN against a number, masks that differ, lengths).
struct Row {
    field: &'static str,
    difference: f64,
    mismatches: usize,
}

fn compare(cpu: &FieldSet, gpu: &FieldSet) -> Vec<Row> {
    let scalar = |field, c: f64, g: f64| Row {
        field,
        difference: (c - g).abs(),
        mismatches: 0,
    };
    let field = |field, (difference, mismatches)| Row {
        field,
        difference,
        mismatches,
    };
    let mask = |field, mismatches| Row {
        field,
        difference: 0.0,
        mismatches,
    };
    vec![
        scalar("p_track_k", cpu.p_track_k, gpu.p_track_k),
        scalar("area_coverage", cpu.area_coverage, gpu.area_coverage),
        field("gain", max_difference(&cpu.gain, &gpu.gain)),
        field("p_r", max_difference(&cpu.p_r, &gpu.p_r)),
        mask("ctarget", mask_mismatches(&cpu.ctarget, &gpu.ctarget)),
        mask(
            "observation",
            mask_mismatches(&cpu.observation, &gpu.observation),
        ),
    ]
}

/// Runs `bench parity`.
pub fn run(args: ParityArgs) -> anyhow::Result<ExitCode> {
    if !(args.tolerance.is_finite() && args.tolerance >= 0.0) {
        anyhow::bail!("--tolerance: {} is not a difference >= 0", args.tolerance);
    }
    let scenario = crate::cli::load_scenario(&args.scenario)?;
    let grid = CellGrid::new(&scenario);
    let problem = FieldProblem::new(&scenario, &grid);
    let started = Instant::now();
    let cpu = CpuBackend::new().compute(&problem)?;
    let cpu_s = started.elapsed().as_secs_f64();
    let mut gpu_backend = GpuBackend::new(GpuOptions::default())?;
    let started = Instant::now();
    let gpu = gpu_backend.compute(&problem)?;
    let gpu_s = started.elapsed().as_secs_f64();
    let rows = compare(&cpu, &gpu);
    let ok = rows
        .iter()
        .all(|r| r.difference <= args.tolerance && r.mismatches == 0);
    let (nx, ny) = (problem.shape.nx, problem.shape.ny);
    if args.json {
        let fields: serde_json::Map<String, serde_json::Value> = rows
            .iter()
            .map(|r| {
                let v = serde_json::json!({ "max_difference": r.difference, "mismatches": r.mismatches });
                (r.field.to_string(), v)
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({
                "scenario": args.scenario.display().to_string(), "ok": ok,
                "tolerance": args.tolerance, "adapter": gpu_backend.adapter_name(),
                "cells": [nx, ny], "sensors": problem.sensors.len(), "tracks": problem.tracks.len(),
                "cpu_s": cpu_s, "gpu_s": gpu_s, "fields": fields,
            })
        );
    } else {
        println!(
            "{} — {nx} x {ny} cells, {} sensors, {} tracks; CPU {cpu_s:.3} s, GPU ({}) {gpu_s:.3} s",
            args.scenario.display(),
            problem.sensors.len(),
            problem.tracks.len(),
            gpu_backend.adapter_name()
        );
        println!("| field | max CPU − GPU | mismatched entries |");
        println!("|---|---|---|");
        for r in &rows {
            println!("| {} | {:.3e} | {} |", r.field, r.difference, r.mismatches);
        }
        println!(
            "{}",
            if ok {
                format!("parity: every field within {:e}", args.tolerance)
            } else {
                format!("parity FAILED (tolerance {:e})", args.tolerance)
            }
        );
    }
    Ok(if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
