//! `marcopolo bench`: timings of whole field sets on synthetic worlds.
//!
//! Prints one table row per (size, sensors, backend) as soon as it is
//! measured, so long runs show progress. The figure of merit is cell·sensor·θ
//! gain-window evaluations per second; GPU rows add the time split into
//! upload, compute (host-measured, and device-measured with timestamp
//! queries when the adapter has them) and read-back, and every row after the first backend of a
//! case gives its speed-up over that first one, measured side by side.

mod deploy;

use marcopolo::fields::cpu::CpuBackend;
use marcopolo::fields::gpu::{GpuBackend, GpuOptions, GpuTimings};
use marcopolo::fields::{FieldBackend, FieldProblem};
use marcopolo::grid::CellGrid;
use marcopolo::world::synthetic::square_world;
use std::process::ExitCode;
use std::time::Instant;

/// Benchmarks.
#[derive(Debug, clap::Subcommand)]
pub enum BenchCommand {
    /// Time full field sets at several grid sizes and sensor counts.
    Fields(FieldsArgs),
    /// Load the gRPC service on loopback: C clients for T seconds per size.
    Load(LoadArgs),
    /// Time an investigation decision against the field set it reads.
    Deploy(deploy::DeployArgs),
}

/// Arguments of `marcopolo bench load`.
#[derive(Debug, clap::Args)]
pub struct LoadArgs {
    /// Grid sides in cells.
    #[arg(long, value_delimiter = ',', default_values_t = [128usize, 256])]
    pub sizes: Vec<usize>,
    /// Concurrent clients.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=256))]
    pub clients: u32,
    /// Seconds of load per size.
    #[arg(long, default_value_t = 5.0)]
    pub seconds: f64,
    /// Sensors in each snapshot.
    #[arg(long, default_value_t = 16)]
    pub sensors: usize,
    /// Line-space angles N_θ (N_ρ is four times this).
    #[arg(long, default_value_t = 90)]
    pub n_theta: u32,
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
        BenchCommand::Load(args) => load(args),
        BenchCommand::Deploy(args) => deploy::run(args),
    }
}

enum Timed {
    Cpu(CpuBackend),
    Gpu(Box<GpuBackend>),
}

impl Timed {
    fn backend(&mut self) -> &mut dyn FieldBackend {
        match self {
            Timed::Cpu(b) => b,
            Timed::Gpu(b) => b.as_mut(),
        }
    }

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
    let FieldsArgs {
        sizes,
        sensors,
        backend,
        tracks,
        timing:
            TimingArgs {
                n_theta,
                n_rho,
                repeats,
                json,
            },
    } = args;
    let mut backends = Vec::new();
    for b in &backend {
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
    if !json {
        println!(
            "| cells | sensors | tracks | backend | ms per field set | Meval/s | speed-up | upload / compute / read-back ms | MiB read back |"
        );
        println!("|---|---|---|---|---|---|---|---|---|");
    }
    for &size in &sizes {
        for &n in &sensors {
            let scenario = square_world(size, n, n_theta, n_rho, 7);
            let grid = CellGrid::new(&scenario);
            let mut problem = FieldProblem::new(&scenario, &grid);
            problem.tracks = synthetic_tracks(size, tracks);
            let mut reference = None;
            for timed in &mut backends {
                std::hint::black_box(timed.backend().compute(&problem)?);
                let mut best = f64::INFINITY;
                let mut split = None;
                for _ in 0..repeats {
                    let t = Instant::now();
                    let out = timed.backend().compute(&problem)?;
                    let secs = t.elapsed().as_secs_f64();
                    std::hint::black_box(out);
                    if secs < best {
                        best = secs;
                        split = timed.split();
                    }
                }
                let reference_secs = *reference.get_or_insert(best);
                let speedup = reference_secs / best;
                let evals = (size * size * n) as f64 * n_theta as f64;
                let rate = evals / best / 1e6;
                let name = timed.backend().name().to_string();
                if json {
                    let split = split.map(|s| {
                        serde_json::json!({
                            "upload_s": s.upload.as_secs_f64(),
                            "compute_s": s.compute.as_secs_f64(),
                            "device_compute_s": s.device_compute.map(|d| d.as_secs_f64()),
                            "readback_s": s.readback.as_secs_f64(),
                            "readback_bytes": s.readback_bytes,
                            "tiles": [s.tiles.0, s.tiles.1],
                        })
                    });
                    println!(
                        "{}",
                        serde_json::json!({
                            "cells": size * size, "side": size, "sensors": n, "tracks": tracks,
                            "backend": name, "seconds": best, "meval_per_s": rate,
                            "speedup_vs_first": speedup, "gpu": split,
                            "n_theta": n_theta, "n_rho": n_rho,
                        })
                    );
                } else {
                    let read = split.map_or("–".to_string(), |s| {
                        format!("{:.2}", s.readback_bytes as f64 / (1 << 20) as f64)
                    });
                    let split = split.map_or("–".to_string(), |s| {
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
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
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

/// Peak resident memory of this process (the in-process server's), MiB.
fn peak_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

fn load(args: LoadArgs) -> anyhow::Result<ExitCode> {
    use marcopolo::service::proto::field_service_client::FieldServiceClient;
    use marcopolo::service::proto::ComputeFieldsRequest;
    use marcopolo::service::{serve, snapshot_of, Limits, ServiceConfig};
    if !(0.1..=600.0).contains(&args.seconds) {
        anyhow::bail!(
            "--seconds: {} is out of range, expected 0.1..=600",
            args.seconds
        );
    }
    if let Some(bad) = args.sizes.iter().find(|&&s| !(8..=1024).contains(&s)) {
        anyhow::bail!("--sizes: {bad} is out of range, expected 8..=1024");
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    println!("| cells | clients | requests/s | p50 ms | p99 ms | errors | gRPC / in-process (p50) | peak MiB |");
    println!("|---|---|---|---|---|---|---|---|");
    for &size in &args.sizes {
        let scenario = square_world(size, args.sensors, args.n_theta, 4 * args.n_theta, 7);
        let snapshot = snapshot_of(&scenario, &scenario.world, 0.0);
        // In-process reference: the same request's work without gRPC.
        let grid = CellGrid::new(&scenario);
        let problem = FieldProblem::new(&scenario, &grid);
        let mut local: Vec<f64> = (0..5)
            .map(|_| {
                let t = Instant::now();
                std::hint::black_box(CpuBackend::new().compute(&problem).expect("fields"));
                t.elapsed().as_secs_f64()
            })
            .collect();
        local.sort_by(f64::total_cmp);
        let local_p50 = local[local.len() / 2];
        let seconds = args.seconds;
        let clients = args.clients;
        let (latencies, errors, wall) = runtime.block_on(async move {
            let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await?;
            let addr = listener.local_addr()?;
            let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
            let config = ServiceConfig {
                limits: Limits {
                    max_cells: 4 << 20,
                    ..Limits::default()
                },
                ..ServiceConfig::default()
            };
            let server = tokio::spawn(serve(listener, config, async {
                let _ = stopped.await;
            }));
            let url = format!("http://{addr}");
            let started = Instant::now();
            let deadline = started + std::time::Duration::from_secs_f64(seconds);
            let mut tasks = Vec::new();
            for _ in 0..clients {
                let url = url.clone();
                let snapshot = snapshot.clone();
                tasks.push(tokio::spawn(async move {
                    let mut client = loop {
                        match FieldServiceClient::connect(url.clone()).await {
                            Ok(c) => break c.max_decoding_message_size(usize::MAX),
                            Err(_) => {
                                tokio::time::sleep(std::time::Duration::from_millis(10)).await
                            }
                        }
                    };
                    let (mut lat, mut errors) = (Vec::new(), 0u64);
                    // Bounded: stops by itself at the deadline.
                    while Instant::now() < deadline {
                        let t = Instant::now();
                        let request = ComputeFieldsRequest {
                            snapshot: Some(snapshot.clone()),
                            gain: true,
                            ..Default::default()
                        };
                        match client.compute_fields(request).await {
                            Ok(_) => lat.push(t.elapsed().as_secs_f64()),
                            Err(_) => errors += 1,
                        }
                    }
                    (lat, errors)
                }));
            }
            let mut latencies = Vec::new();
            let mut errors = 0;
            for t in tasks {
                let (l, e) = t.await?;
                latencies.extend(l);
                errors += e;
            }
            let wall = started.elapsed().as_secs_f64();
            let _ = stop.send(());
            server.await?.map_err(|e| anyhow::anyhow!("{e}"))?;
            anyhow::Ok((latencies, errors, wall))
        })?;
        let mut sorted = latencies.clone();
        sorted.sort_by(f64::total_cmp);
        let pct = |q: f64| {
            sorted
                .get(((sorted.len() as f64 - 1.0) * q).round() as usize)
                .copied()
                .unwrap_or(f64::NAN)
        };
        println!(
            "| {size}² | {} | {:.1} | {:.1} | {:.1} | {errors} | {:.2}× | {:.0} |",
            args.clients,
            latencies.len() as f64 / wall,
            pct(0.5) * 1e3,
            pct(0.99) * 1e3,
            pct(0.5) / local_p50,
            peak_mib().unwrap_or(f64::NAN)
        );
    }
    Ok(ExitCode::SUCCESS)
}
