//! `marcopolo bench deploy`: an investigation decision against the fields it
//! reads, side by side on one synthetic world.
//!
//! The decision (every eligible sensor's best feasible observation cell and
//! its path, the choice, the sweep) is timed apart from the field set it
//! reads, since a `Deploy` call pays both; the ratio is what to watch.

use super::TimingArgs;
use glam::Vec2;
use marcopolo::fields::cpu::CpuBackend;
use marcopolo::fields::{FieldBackend, FieldProblem};
use marcopolo::grid::CellGrid;
use marcopolo::plan::deploy::PlanContext;
use marcopolo::plan::task::plan_task;
use marcopolo::plan::GridSearch;
use marcopolo::tracking::{Detection, Track};
use marcopolo::world::synthetic::square_world;
use marcopolo::world::Scenario;
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `marcopolo bench deploy`.
#[derive(Debug, clap::Args)]
pub struct DeployArgs {
    /// Grid sides in cells (the grid is side × side).
    #[arg(long, value_delimiter = ',', default_values_t = [128usize, 256, 512])]
    pub sizes: Vec<usize>,
    /// Sensor counts (two of them made the track's detections).
    #[arg(long, value_delimiter = ',', default_values_t = [16usize, 62])]
    pub sensors: Vec<usize>,
    /// Line space, repetitions, output.
    #[command(flatten)]
    pub timing: TimingArgs,
}

pub fn run(args: DeployArgs) -> anyhow::Result<ExitCode> {
    if let Some(bad) = args.sizes.iter().find(|&&s| !(16..=4096).contains(&s)) {
        anyhow::bail!("--sizes: {bad} is out of range, expected 16..=4096 cells per side");
    }
    if let Some(bad) = args.sensors.iter().find(|&&s| !(3..=1024).contains(&s)) {
        anyhow::bail!("--sensors: {bad} is out of range, expected 3..=1024");
    }
    args.timing.check()?;
    let timing = &args.timing;
    if !timing.json {
        println!(
            "| cells | sensors | fields ms | decision ms | decision / fields | bids with a path |"
        );
        println!("|---|---|---|---|---|---|");
    }
    let mut backend = CpuBackend::new();
    for &size in &args.sizes {
        for &n in &args.sensors {
            let (scenario, now) = crossing_world(size, n, timing);
            let row = time_decision(&mut backend, &scenario, n, now, timing.repeats)?;
            row.print(size, n, timing);
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// A synthetic world where sensors 0 and 1 saw target 1 cross the lower
/// left quarter at half a sensor's speed, heading north-east; with the time
/// of the last detection, when the decision is taken.
fn crossing_world(size: usize, n: usize, timing: &TimingArgs) -> (Scenario, f64) {
    let mut scenario = square_world(size, n, timing.n_theta, timing.n_rho, 7);
    let s = size as f32;
    scenario.world.tracks = vec![Track {
        target: 1,
        detections: vec![
            Detection {
                t: 0.0,
                position: Vec2::new(0.1 * s, 0.1 * s),
                sensor: 0,
            },
            Detection {
                t: (0.1 * s * std::f32::consts::SQRT_2 / 0.5) as f64,
                position: Vec2::new(0.2 * s, 0.2 * s),
                sensor: 1,
            },
        ],
    }];
    let now = scenario.world.tracks[0].detections[1].t;
    (scenario, now)
}

/// The fastest field set and the fastest decision of `repeats`, side by side.
struct DecisionRow {
    /// Seconds of the fastest field set.
    fields_s: f64,
    /// Seconds of the fastest investigation decision.
    decision_s: f64,
    /// Sensors whose bid found a path, in the last decision.
    candidates: usize,
}

/// Times the field set and, on it, the investigation decision among the
/// `n` sensors (none busy) for the track's target at `now`: the fastest of
/// `repeats` of each.
fn time_decision(
    backend: &mut CpuBackend,
    scenario: &Scenario,
    n: usize,
    now: f64,
    repeats: u32,
) -> anyhow::Result<DecisionRow> {
    let grid = CellGrid::new(scenario);
    let problem = FieldProblem::new(scenario, &grid);
    let fields = backend.compute(&problem)?;
    let (mut fields_s, mut decision_s) = (f64::INFINITY, f64::INFINITY);
    let mut search = GridSearch::new(grid.shape.len());
    let mut candidates = 0;
    for _ in 0..repeats {
        let t = Instant::now();
        std::hint::black_box(backend.compute(&problem)?);
        fields_s = fields_s.min(t.elapsed().as_secs_f64());
        let ctx = PlanContext::for_scenario(scenario, &grid, &problem, &fields);
        let t = Instant::now();
        let plan = plan_task(&ctx, &mut search, 1, &vec![false; n], now)?;
        decision_s = decision_s.min(t.elapsed().as_secs_f64());
        candidates = plan
            .and_then(|p| p.assignment())
            .map_or(0, |a| a.candidates);
    }
    Ok(DecisionRow {
        fields_s,
        decision_s,
        candidates,
    })
}

impl DecisionRow {
    /// Prints the row of a `size`² world with `n` sensors, as a JSON object
    /// or a table line.
    fn print(&self, size: usize, n: usize, timing: &TimingArgs) {
        let (fields_s, decision_s, candidates) = (self.fields_s, self.decision_s, self.candidates);
        let (n_theta, n_rho) = (timing.n_theta, timing.n_rho);
        let ratio = decision_s / fields_s;
        if timing.json {
            println!(
                "{}",
                serde_json::json!({
                    "cells": size * size, "side": size, "sensors": n,
                    "fields_s": fields_s, "decision_s": decision_s,
                    "decision_over_fields": ratio, "candidates": candidates,
                    "n_theta": n_theta, "n_rho": n_rho,
                })
            );
        } else {
            println!(
                "| {size}² | {n} | {:.0} | {:.0} | {ratio:.2} | {candidates} |",
                fields_s * 1e3,
                decision_s * 1e3
            );
        }
    }
}
