//! `marcopolo bench`: timings of whole field sets on synthetic worlds.
//!
//! Prints one table row per (size, sensors, backend) as soon as it is
//! measured, so long runs show progress. The figure of merit is cell·sensor·θ
//! gain-window evaluations per second; GPU rows add the time split into
//! upload, compute (host-measured, and device-measured with timestamp
//! queries when the adapter has them) and read-back, and every row after the first backend of a
//! case gives its speed-up over that first one, measured side by side.
//!
//! Under a GPU row, one line per kernel: its device time (timestamps), the
//! bytes and lookups `fields::gpu::cost` models for the case (a model, no
//! cache reuse) and the achieved GB/s and lookups/s, so a single run shows
//! which kernel is far from the device's memory bandwidth. Under a CPU row,
//! its rate of the same gain lookups over the whole call.
//!
//! The other benchmarks live beside it: `bench load` (the gRPC service under
//! load) in `load.rs`, `bench deploy` (an investigation decision) in
//! `deploy.rs`, `bench game` (GameService steps per second) in `game.rs`.

mod adapters;
mod deploy;
mod game;
mod load;
mod parity;

use marcopolo::fields::cpu::CpuBackend;
use marcopolo::fields::gpu::cost::{self, Kernel, KernelCost, Sizes};
use marcopolo::fields::gpu::{GpuBackend, GpuOptions, GpuTimings};
use marcopolo::fields::{FieldBackend, FieldProblem};
use marcopolo::grid::CellGrid;
use marcopolo::world::synthetic::square_world;
use std::process::ExitCode;
use std::time::Instant;

/// The `bench` subcommands: field timings (here), service load (`load.rs`),
/// the deployment decision (`deploy.rs`) and GameService steps (`game.rs`).
#[derive(Debug, clap::Subcommand)]
pub enum BenchCommand {
    /// Time full field sets at several grid sizes and sensor counts.
    Fields(FieldsArgs),
    /// Load the gRPC service on loopback: C clients for T seconds per size.
    Load(load::LoadArgs),
    /// Time an investigation decision against the field set it reads.
    Deploy(deploy::DeployArgs),
    /// Env steps per second of one game, in-process and over the GameService.
    Game(game::GameArgs),
    /// Compare every field of a scenario, CPU against GPU backend.
    Parity(parity::ParityArgs),
    /// What wgpu sees: every adapter, and the limits the GPU backend uses.
    Adapters(adapters::AdaptersArgs),
}

/// A backend to time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BenchBackend {
    /// The rayon CPU backend.
    Cpu,
    /// The wgpu backend on the best adapter (software ones included).
    Gpu,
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
    /// Backends to time side by side, e.g. `cpu,gpu`.
    #[arg(long, value_delimiter = ',', value_enum, default_values_t = [BenchBackend::Cpu])]
    pub backend: Vec<BenchBackend>,
    /// Synthetic tracks added to each world (seeded cones, alternately
    /// partially and fully observed), so P_R and C-target fields are timed.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=64))]
    pub tracks: u32,
    /// Line space, repetitions, output.
    #[command(flatten)]
    pub timing: TimingArgs,
}

/// What every field-timing benchmark shares.
#[derive(Debug, clap::Args)]
pub struct TimingArgs {
    /// Line-space angles N_θ.
    #[arg(long, default_value_t = 360)]
    pub n_theta: u32,
    /// Line-space offsets N_ρ.
    #[arg(long, default_value_t = 1024)]
    pub n_rho: u32,
    /// Timed repetitions per row after one warm-up (the minimum is reported).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub repeats: u32,
    /// Print one JSON object per row instead of the table.
    #[arg(long)]
    pub json: bool,
}

impl TimingArgs {
    /// An error for an empty line space.
    pub fn check(&self) -> anyhow::Result<()> {
        if self.n_theta == 0 || self.n_rho == 0 {
            anyhow::bail!("--n-theta and --n-rho must be at least 1");
        }
        Ok(())
    }
}

pub fn run(cmd: BenchCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        BenchCommand::Fields(args) => fields(args),
        BenchCommand::Load(args) => load::run(args),
        BenchCommand::Deploy(args) => deploy::run(args),
        BenchCommand::Game(args) => game::run(args),
        BenchCommand::Parity(args) => parity::run(args),
        BenchCommand::Adapters(args) => adapters::run(args),
    }
}

/// A backend being timed, kept open across the rows.
enum Timed {
    Cpu(CpuBackend),
    Gpu(Box<GpuBackend>),
}

impl Timed {
    /// The backend as the trait the timings call.
    fn backend(&mut self) -> &mut dyn FieldBackend {
        match self {
            Timed::Cpu(b) => b,
            Timed::Gpu(b) => b.as_mut(),
        }
    }

    /// The phases of the last call, for the GPU backend.
    fn split(&self) -> Option<GpuTimings> {
        match self {
            Timed::Cpu(_) => None,
            Timed::Gpu(b) => Some(b.last_timings()),
        }
    }
}

fn fields(args: FieldsArgs) -> anyhow::Result<ExitCode> {
    if let Some(bad) = args.sizes.iter().find(|&&s| !(8..=4096).contains(&s)) {
        anyhow::bail!("--sizes: {bad} is out of range, expected 8..=4096 cells per side");
    }
    if let Some(bad) = args.sensors.iter().find(|&&s| !(1..=1024).contains(&s)) {
        anyhow::bail!("--sensors: {bad} is out of range, expected 1..=1024");
    }
    args.timing.check()?;
    let mut backends = open_backends(&args.backend)?;
    let timing = &args.timing;
    if !timing.json {
        println!(
            "| cells | sensors | tracks | backend | ms per field set | Meval/s | speed-up | upload / compute / read-back ms | MiB read back |"
        );
        println!("|---|---|---|---|---|---|---|---|---|");
    }
    for &side in &args.sizes {
        for &sensors in &args.sensors {
            let scenario = square_world(side, sensors, timing.n_theta, timing.n_rho, 7);
            let grid = CellGrid::new(&scenario);
            let mut problem = FieldProblem::new(&scenario, &grid);
            problem.tracks = synthetic_tracks(side, args.tracks);
            let model = cost::cost(&Sizes::of(&problem));
            let mut reference = None;
            for timed in &mut backends {
                let (seconds, split) = time_fields(timed, &problem, timing.repeats)?;
                let row = FieldsRow {
                    side,
                    sensors,
                    tracks: args.tracks,
                    backend: timed.backend().name().to_string(),
                    seconds,
                    speedup: *reference.get_or_insert(seconds) / seconds,
                    split,
                    model,
                };
                row.print(timing);
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Opens the backends of `--backend`, in order; the GPU one names its adapter.
fn open_backends(choices: &[BenchBackend]) -> anyhow::Result<Vec<Timed>> {
    let mut backends = Vec::new();
    for b in choices {
        backends.push(match b {
            BenchBackend::Cpu => Timed::Cpu(CpuBackend::new()),
            BenchBackend::Gpu => {
                let gpu = GpuBackend::new(GpuOptions::default())
                    .map_err(|e| anyhow::anyhow!("--backend gpu: {e}"))?;
                eprintln!("GPU adapter: {}", gpu.adapter_name());
                Timed::Gpu(Box::new(gpu))
            }
        });
    }
    Ok(backends)
}

/// One warm-up, then the fastest of `repeats` field sets in seconds, with
/// that call's GPU phases.
fn time_fields(
    timed: &mut Timed,
    problem: &FieldProblem,
    repeats: u32,
) -> anyhow::Result<(f64, Option<GpuTimings>)> {
    std::hint::black_box(timed.backend().compute(problem)?);
    let mut best = f64::INFINITY;
    let mut split = None;
    for _ in 0..repeats {
        let t = Instant::now();
        let out = timed.backend().compute(problem)?;
        let secs = t.elapsed().as_secs_f64();
        std::hint::black_box(out);
        if secs < best {
            best = secs;
            split = timed.split();
        }
    }
    Ok((best, split))
}

/// One measured (size, sensors, backend) case of `bench fields`.
struct FieldsRow {
    /// Grid side in cells.
    side: usize,
    sensors: usize,
    tracks: u32,
    /// The backend's own name.
    backend: String,
    /// The fastest field set, seconds.
    seconds: f64,
    /// The case's first backend's time over this one's.
    speedup: f64,
    /// The GPU phases of the fastest call.
    split: Option<GpuTimings>,
    /// The modelled work of each GPU kernel for this case (`fields::gpu::cost`).
    model: [KernelCost; Kernel::ALL.len()],
}

/// One kernel's modelled work beside its measured device time.
struct KernelRate {
    cost: KernelCost,
    /// Device seconds, when the adapter has timestamps.
    seconds: Option<f64>,
}

impl KernelRate {
    /// Achieved rate of `amount` per second, when timed and not zero.
    fn per_s(&self, amount: u64) -> Option<f64> {
        self.seconds.filter(|&t| t > 0.0).map(|t| amount as f64 / t)
    }

    fn gb_per_s(&self) -> Option<f64> {
        self.per_s(self.cost.bytes()).map(|r| r / 1e9)
    }

    fn work_per_s(&self) -> Option<f64> {
        self.per_s(self.cost.work)
    }
}

impl FieldsRow {
    /// The GPU kernels' modelled work with their device times (GPU rows only).
    fn kernel_rates(&self) -> Option<Vec<KernelRate>> {
        let split = self.split?;
        Some(
            (self.model.iter())
                .map(|&cost| KernelRate {
                    cost,
                    seconds: split
                        .kernels
                        .map(|k| k[cost.kernel.index()].1.as_secs_f64()),
                })
                .collect(),
        )
    }

    /// The gain kernel's prefix lookups for this case, the CPU backend's
    /// equivalent work too (one window sum per (sensor, cell, θ)).
    fn gain_lookups(&self) -> u64 {
        self.model[Kernel::Gain.index()].work
    }

    /// Prints the row as a JSON object or a table line; a GPU row's kernel
    /// lines (or a CPU row's gain-lookup rate) follow the table line.
    fn print(&self, timing: &TimingArgs) {
        let (size, n, best, speedup) = (self.side, self.sensors, self.seconds, self.speedup);
        let tracks = self.tracks;
        let (n_theta, n_rho, name) = (timing.n_theta, timing.n_rho, &self.backend);
        let evals = (size * size * n) as f64 * n_theta as f64;
        let rate = evals / best / 1e6;
        let kernels = self.kernel_rates();
        let cpu = self.split.is_none().then(|| {
            let lookups = self.gain_lookups();
            (lookups, lookups as f64 / best)
        });
        if timing.json {
            let kernel_json = |rates: &Vec<KernelRate>| -> Vec<serde_json::Value> {
                (rates.iter())
                    .map(|k| {
                        serde_json::json!({
                            "name": k.cost.kernel.name(), "seconds": k.seconds,
                            "threads": k.cost.threads,
                            "bytes_read": k.cost.bytes_read,
                            "bytes_written": k.cost.bytes_written,
                            "lookups": k.cost.work, "lookup_unit": k.cost.kernel.work_unit(),
                            "gb_per_s": k.gb_per_s(), "lookups_per_s": k.work_per_s(),
                        })
                    })
                    .collect()
            };
            let split = self.split.map(|s| {
                serde_json::json!({
                    "upload_s": s.upload.as_secs_f64(),
                    "compute_s": s.compute.as_secs_f64(),
                    "device_compute_s": s.device_compute.map(|d| d.as_secs_f64()),
                    "readback_s": s.readback.as_secs_f64(),
                    "readback_bytes": s.readback_bytes,
                    "tiles": [s.tiles.0, s.tiles.1],
                    "kernels": kernels.as_ref().map(kernel_json),
                })
            });
            let cpu = cpu.map(|(lookups, rate)| {
                serde_json::json!({ "gain_lookups": lookups, "gain_lookups_per_s": rate })
            });
            println!(
                "{}",
                serde_json::json!({
                    "cells": size * size, "side": size, "sensors": n, "tracks": tracks,
                    "backend": name, "seconds": best, "meval_per_s": rate,
                    "speedup_vs_first": speedup, "gpu": split, "cpu": cpu,
                    "n_theta": n_theta, "n_rho": n_rho,
                })
            );
        } else {
            let read = self.split.map_or("–".to_string(), |s| {
                format!("{:.2}", s.readback_bytes as f64 / (1 << 20) as f64)
            });
            let split = self.split.map_or("–".to_string(), |s| {
                let device = s.device_compute.map_or(String::new(), |d| {
                    format!(" (device {:.1})", d.as_secs_f64() * 1e3)
                });
                format!(
                    "{:.1} / {:.1}{device} / {:.1}",
                    s.upload.as_secs_f64() * 1e3,
                    s.compute.as_secs_f64() * 1e3,
                    s.readback.as_secs_f64() * 1e3
                )
            });
            println!(
                "| {size}² | {n} | {tracks} | {name} | {:.1} | {rate:.0} | {speedup:.2}× | {split} | {read} |",
                best * 1e3
            );
            if let Some((lookups, rate)) = cpu {
                println!(
                    "    cpu gain: {} prefix lookups (the GPU gain kernel's) over the whole call at {}/s",
                    si(lookups as f64),
                    si(rate)
                );
            }
            for k in kernels.iter().flatten() {
                println!("{}", kernel_line(k));
            }
        }
    }
}

/// One kernel's line under a GPU row: device time, modelled bytes (read +
/// written, no cache reuse) and work, and the achieved rates.
fn kernel_line(k: &KernelRate) -> String {
    let (c, dash) = (&k.cost, || "–".to_string());
    let time = k
        .seconds
        .map_or_else(dash, |t| format!("{:.3} ms", t * 1e3));
    let gb = k.gb_per_s().map_or_else(dash, |r| format!("{r:.2} GB/s"));
    let work = k.work_per_s().map_or_else(dash, |r| format!("{}/s", si(r)));
    format!(
        "    gpu {:<8} {time:>11}  {:>8}B ({}B read + {}B written)  {gb:>12}  {} {} at {work}",
        c.kernel.name(),
        si(c.bytes() as f64),
        si(c.bytes_read as f64),
        si(c.bytes_written as f64),
        si(c.work as f64),
        c.kernel.work_unit(),
    )
}

/// `x` with three significant digits and an SI prefix: `6.04 G`, `512 k`.
fn si(x: f64) -> String {
    let prefixes = [(1e12, "T"), (1e9, "G"), (1e6, "M"), (1e3, "k")];
    let (scale, prefix) = (prefixes.iter())
        .find(|(scale, _)| x.abs() >= *scale)
        .copied()
        .unwrap_or((1.0, ""));
    let v = x / scale;
    let digits = if v.abs() >= 100.0 {
        0
    } else if v.abs() >= 10.0 {
        1
    } else {
        2
    };
    format!("{v:.digits$} {prefix}")
}

/// `n` seeded track cones in a `side` × `side` world: apexes in its middle
/// half, any heading, alternately partially and fully observed.
fn synthetic_tracks(side: usize, n: u32) -> Vec<marcopolo::fields::ctarget::TrackCone> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(14);
    let side = side as f32;
    (0..n)
        .map(|t| {
            let heading: f32 = rng.random_range(0.0..std::f32::consts::TAU);
            marcopolo::fields::ctarget::TrackCone {
                target: t as u64,
                origin: glam::Vec2::new(
                    rng.random_range(0.25..0.75) * side,
                    rng.random_range(0.25..0.75) * side,
                ),
                axis: glam::Vec2::new(heading.cos(), heading.sin()),
                partial: t % 2 == 0,
                speed: 1.0,
                last_time: 0.0,
            }
        })
        .collect()
}
