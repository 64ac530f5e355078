//! `marcopolo coverage`: every field of a scenario, summarised or as JSON,
//! optionally written as NumPy arrays.

use super::BackendArg;
use anyhow::Context;
use marcopolo::fields::{FieldProblem, FieldSet};
use marcopolo::grid::CellGrid;
use marcopolo::io::npy;
use marcopolo::world::{Scenario, SensorKind};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `marcopolo coverage`.
#[derive(Debug, clap::Args)]
pub struct CoverageArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Field backend: cpu, gpu (any adapter, software too) or auto (a real GPU
    /// if present, else the CPU).
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: BackendArg,
    /// Print one JSON object instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Write gain.npy, free.npy, observation.npy and, with tracks, p_r.npy and
    /// ctarget.npy into this directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub fields_out: Option<PathBuf>,
}

pub fn run(args: CoverageArgs) -> anyhow::Result<ExitCode> {
    let scenario = crate::cli::load_scenario(&args.scenario)?;
    let started = Instant::now();
    let grid = CellGrid::new(&scenario);
    let problem = FieldProblem::new(&scenario, &grid);
    let mut backend = args.backend.open()?;
    let fields = backend
        .compute(&problem)
        .context("field computation failed")?;
    let elapsed = started.elapsed().as_secs_f64();
    if let Some(dir) = &args.fields_out {
        write_fields(dir, &grid, &fields)
            .with_context(|| format!("cannot write fields to {}", dir.display()))?;
    }
    let summary = Summary {
        scenario: &scenario,
        grid: &grid,
        problem: &problem,
        fields: &fields,
    };
    if args.json {
        let mut value = summary.json(backend.name());
        value["elapsed_s"] = json!(elapsed);
        println!("{}", serde_json::to_string(&value)?);
    } else {
        summary.print(&args.scenario, backend.name(), elapsed);
    }
    Ok(ExitCode::SUCCESS)
}

fn write_fields(dir: &Path, grid: &CellGrid, f: &FieldSet) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)?;
    let (ny, nx) = (f.ny, f.nx);
    let mut written = Vec::new();
    let mut file = |name: &str| {
        let path = dir.join(name);
        written.push(path.clone());
        path
    };
    npy::write(&file("gain.npy"), &f.gain, &[f.n_sensors, ny, nx])?;
    let free: Vec<u8> = grid.free.iter().flatten().copied().collect();
    npy::write(&file("free.npy"), &free, &[SensorKind::ALL.len(), ny, nx])?;
    npy::write(
        &file("observation.npy"),
        &f.observation,
        &[f.n_sensors, ny, nx],
    )?;
    if f.n_tracks > 0 {
        let shape = [f.n_tracks, f.n_sensors, ny, nx];
        npy::write(&file("p_r.npy"), &f.p_r, &shape)?;
        npy::write(&file("ctarget.npy"), &f.ctarget, &shape)?;
    }
    written.iter().for_each(|p| crate::cli::outputs::wrote(p));
    Ok(())
}

struct Summary<'a> {
    scenario: &'a Scenario,
    grid: &'a CellGrid,
    problem: &'a FieldProblem,
    fields: &'a FieldSet,
}

impl Summary<'_> {
    /// Best gain of sensor j and the centre of the cell where it is reached.
    fn best_gain(&self, j: usize) -> Option<(f32, [f32; 2])> {
        let g = self.fields.gain_of(j);
        let (cell, best) = g
            .iter()
            .enumerate()
            .filter(|(_, v)| !v.is_nan())
            .max_by(|a, b| a.1.total_cmp(b.1))?;
        let c = self.grid.shape.centre_of(cell);
        Some((*best, [c.x, c.y]))
    }

    fn count(mask: &[u8]) -> usize {
        mask.iter().filter(|&&m| m != 0).count()
    }

    fn json(&self, backend: &str) -> serde_json::Value {
        let s = &self.grid.shape;
        let cov = &self.scenario.coverage;
        let sensors: Vec<_> = self
            .scenario
            .world
            .sensors
            .iter()
            .enumerate()
            .map(|(j, sensor)| {
                let best = self.best_gain(j);
                json!({
                    "id": j,
                    "kind": sensor.kind.name(),
                    "position": [sensor.position.x, sensor.position.y],
                    "radius": sensor.radius,
                    "best_gain": best.map(|b| b.0),
                    "best_gain_at": best.map(|b| b.1),
                    "observation_cells": Self::count(self.fields.observation_of(j)),
                })
            })
            .collect();
        let tracks: Vec<_> = self
            .problem
            .tracks
            .iter()
            .map(|t| {
                json!({
                    "target": t.target,
                    "partially_observed": t.partial,
                    "apex": [t.origin.x, t.origin.y],
                    "axis": [t.axis.x, t.axis.y],
                    "speed": t.speed,
                })
            })
            .collect();
        json!({
            "backend": backend,
            "k": cov.k,
            "epsilon": cov.epsilon,
            "p_track_k": self.fields.p_track_k,
            "area_coverage": self.fields.area_coverage,
            "min_area_coverage": cov.min_area_coverage,
            "meets_min_area_coverage": self.fields.area_coverage >= cov.min_area_coverage as f64,
            "grid": {
                "nx": s.nx, "ny": s.ny, "cell": s.cell,
                "origin": [s.origin.x, s.origin.y],
                "free_cells": SensorKind::ALL
                    .map(|k| (k.name().to_string(), Self::count(self.grid.free_mask(k)).into()))
                    .into_iter()
                    .collect::<serde_json::Map<_, _>>(),
            },
            "line_space": { "n_theta": cov.n_theta, "n_rho": cov.n_rho },
            "sensors": sensors,
            "tracks": tracks,
        })
    }

    fn print(&self, path: &Path, backend: &str, elapsed: f64) {
        let s = &self.grid.shape;
        let cov = &self.scenario.coverage;
        println!("{} — backend {backend}, {elapsed:.3} s", path.display());
        let free: Vec<String> = (SensorKind::ALL.iter())
            .map(|&k| {
                format!(
                    "{} {}-free",
                    Self::count(self.grid.free_mask(k)),
                    k.spec().label
                )
            })
            .collect();
        println!(
            "grid {} x {} cells of {} ({}); lines {} x {}",
            s.nx,
            s.ny,
            s.cell,
            free.join(", "),
            cov.n_theta,
            cov.n_rho
        );
        println!(
            "P_S^{} = {:.4}   area coverage = {:.4} (A_min {:.2})",
            cov.k, self.fields.p_track_k, self.fields.area_coverage, cov.min_area_coverage
        );
        println!("sensor  kind  radius  best gain  at");
        for (j, sensor) in self.scenario.world.sensors.iter().enumerate() {
            match self.best_gain(j) {
                Some((g, [x, y])) => println!(
                    "{j:>6}  {:<4}  {:>6.2}  {g:>+9.4}  ({x:.1}, {y:.1})",
                    sensor.kind.name(),
                    sensor.radius
                ),
                None => println!(
                    "{j:>6}  {:<4}  {:>6.2}  (no free cell)",
                    sensor.kind, sensor.radius
                ),
            }
        }
        for (t, cone) in self.problem.tracks.iter().enumerate() {
            let cone_cells: usize = (0..self.fields.n_sensors)
                .map(|j| Self::count(self.fields.ctarget_of(t, j)))
                .max()
                .unwrap_or(0);
            println!(
                "track of target {}: {}, apex ({:.1}, {:.1}), speed {:.2}, C-target up to {cone_cells} cells",
                cone.target,
                if cone.partial { "partially observed" } else { "not partially observed" },
                cone.origin.x,
                cone.origin.y,
                cone.speed
            );
        }
    }
}
