//! `marcopolo bench load`: the gRPC service under load on loopback, C clients
//! asking for the same snapshot's fields for T seconds per grid size.
//!
//! By default the server runs in this process, so the peak memory column is
//! the server's (and the clients'), and each row compares the median request
//! with the same work done in-process on the CPU backend, which is the cost
//! of gRPC itself. With `--server URL[,URL…]` the clients load servers
//! started elsewhere (`serve --backend gpu`, say; client i talks to the
//! i-th server, modulo their number), with TLS and a token as `sim` takes
//! them: the row then has no in-process ratio and no peak memory, which
//! belong to those other processes. Each request asks for the gain alone,
//! in `--encoding` (packed floats, what every client gets by default, or
//! little-endian bytes).

use anyhow::Context;
use marcopolo::fields::cpu::CpuBackend;
use marcopolo::fields::{FieldBackend, FieldProblem};
use marcopolo::grid::CellGrid;
use marcopolo::service::proto::field_service_client::FieldServiceClient;
use marcopolo::service::proto::{ComputeFieldsRequest, FieldEncoding, WorldSnapshot};
use marcopolo::service::{serve, snapshot_of, Limits, RemoteOptions, ServiceConfig};
use marcopolo::world::synthetic::square_world;
use marcopolo::world::Scenario;
use std::process::ExitCode;
use std::time::{Duration, Instant};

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
    /// (`--server`: load these running servers instead of one started in
    /// this process.)
    #[command(flatten)]
    pub remote: crate::cli::remote::ServerArgs,
    /// How the replies carry the gain.
    #[arg(long, value_enum, default_value_t = WireEncoding::Floats)]
    pub encoding: WireEncoding,
    /// Print one JSON object per row instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// `ComputeFieldsRequest.encoding`, as a flag value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum WireEncoding {
    /// Packed floats (`Field.values`), the default of the service.
    Floats,
    /// Little-endian bytes (`Field.little_endian_values`).
    LittleEndian,
}

impl WireEncoding {
    pub(super) fn proto(self) -> FieldEncoding {
        match self {
            WireEncoding::Floats => FieldEncoding::Floats,
            WireEncoding::LittleEndian => FieldEncoding::LittleEndian,
        }
    }

    pub(super) fn name(self) -> &'static str {
        match self {
            WireEncoding::Floats => "floats",
            WireEncoding::LittleEndian => "little-endian",
        }
    }
}

/// What the clients of one size measured.
struct Load {
    /// Seconds per answered request.
    latencies: Vec<f64>,
    /// Requests that failed.
    errors: u64,
    /// Seconds from the first request to the last client's end.
    wall: f64,
}

pub fn run(args: LoadArgs) -> anyhow::Result<ExitCode> {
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
    let remote = args.remote.options()?;
    if let Some(options) = &remote {
        for url in &options.servers {
            options.endpoint(url).context("--server")?;
        }
    }
    if !args.json {
        println!("| cells | clients | encoding | requests/s | p50 ms | p99 ms | errors | gRPC / in-process (p50) | peak MiB |");
        println!("|---|---|---|---|---|---|---|---|---|");
    }
    for &size in &args.sizes {
        let scenario = square_world(size, args.sensors, args.n_theta, 4 * args.n_theta, 7);
        let snapshot = snapshot_of(&scenario, &scenario.world, 0.0);
        let (load, local_p50) = match &remote {
            Some(options) => {
                let load = runtime.block_on(load_server(options, &snapshot, &args))?;
                (load, None)
            }
            None => {
                let local_p50 = in_process_p50(&scenario);
                let load = runtime.block_on(serve_and_load(snapshot, &args))?;
                (load, Some(local_p50))
            }
        };
        print_row(size, &args, load, local_p50);
    }
    Ok(ExitCode::SUCCESS)
}

/// Lets the clients load the servers of `options` for `--seconds`.
async fn load_server(
    options: &RemoteOptions,
    snapshot: &WorldSnapshot,
    args: &LoadArgs,
) -> anyhow::Result<Load> {
    // Fail fast when nobody listens there, instead of retrying forever.
    for url in &options.servers {
        options
            .endpoint(url)?
            .connect()
            .await
            .map_err(|e| anyhow::anyhow!("--server: cannot reach {url}: {e}"))?;
    }
    clients_for(options, snapshot, args).await
}

/// The median of five in-process evaluations of the work a request asks
/// for, without gRPC, in seconds.
fn in_process_p50(scenario: &Scenario) -> f64 {
    let grid = CellGrid::new(scenario);
    let problem = FieldProblem::new(scenario, &grid);
    let mut local: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(CpuBackend::new().compute(&problem).expect("fields"));
            t.elapsed().as_secs_f64()
        })
        .collect();
    local.sort_by(f64::total_cmp);
    local[local.len() / 2]
}

/// Serves on a loopback port, lets `--clients` clients ask for `snapshot`'s
/// fields for `--seconds`, then stops the server.
async fn serve_and_load(snapshot: WorldSnapshot, args: &LoadArgs) -> anyhow::Result<Load> {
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
    let options = RemoteOptions::plain(&format!("http://{addr}"));
    let load = clients_for(&options, &snapshot, args).await?;
    let _ = stop.send(());
    server.await?.map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(load)
}

/// `--clients` clients asking the servers of `options` (client i the i-th,
/// round the list) for `snapshot`'s fields until `--seconds` have passed.
async fn clients_for(
    options: &RemoteOptions,
    snapshot: &WorldSnapshot,
    args: &LoadArgs,
) -> anyhow::Result<Load> {
    let started = Instant::now();
    let deadline = started + Duration::from_secs_f64(args.seconds);
    let request = ComputeFieldsRequest {
        snapshot: Some(snapshot.clone()),
        gain: true,
        encoding: args.encoding.proto().into(),
        ..Default::default()
    };
    let tasks: Vec<tokio::task::JoinHandle<_>> = (0..args.clients)
        .map(|i| {
            let url = &options.servers[i as usize % options.servers.len()];
            let endpoint = options.endpoint(url)?;
            let bearer = options.bearer()?;
            Ok(tokio::spawn(client(
                endpoint,
                bearer,
                request.clone(),
                deadline,
            )))
        })
        .collect::<anyhow::Result<_>>()?;
    let mut latencies = Vec::new();
    let mut errors = 0;
    for t in tasks {
        let (l, e) = t.await?;
        latencies.extend(l);
        errors += e;
    }
    Ok(Load {
        latencies,
        errors,
        wall: started.elapsed().as_secs_f64(),
    })
}

/// One client: connects (retrying until the server listens), then sends
/// `request` until `deadline`; its latencies in seconds and its failures.
async fn client(
    endpoint: tonic::transport::Endpoint,
    bearer: marcopolo::service::Bearer,
    request: ComputeFieldsRequest,
    deadline: Instant,
) -> (Vec<f64>, u64) {
    let mut client = loop {
        match endpoint.connect().await {
            Ok(channel) => {
                break FieldServiceClient::with_interceptor(channel, bearer)
                    .max_decoding_message_size(usize::MAX)
            }
            Err(_) => tokio::time::sleep(Duration::from_millis(10)).await,
        }
    };
    let (mut lat, mut errors) = (Vec::new(), 0u64);
    // Bounded: stops by itself at the deadline.
    while Instant::now() < deadline {
        let t = Instant::now();
        // The clone is part of what a client pays for a request.
        match client.compute_fields(request.clone()).await {
            Ok(_) => lat.push(t.elapsed().as_secs_f64()),
            Err(_) => errors += 1,
        }
    }
    (lat, errors)
}

/// One row, a table line or a JSON object: throughput, latency percentiles,
/// failures, and for an in-process server the median request over the same
/// work in-process and peak memory.
fn print_row(size: usize, args: &LoadArgs, load: Load, local_p50: Option<f64>) {
    let clients = args.clients;
    let Load {
        latencies: mut sorted,
        errors,
        wall,
    } = load;
    sorted.sort_by(f64::total_cmp);
    let pct = |q: f64| {
        sorted
            .get(((sorted.len() as f64 - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    let ratio = local_p50.map(|l| pct(0.5) / l);
    let peak = local_p50.and_then(|_| peak_mib());
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "cells": size * size, "side": size, "sensors": args.sensors, "clients": clients,
                "encoding": args.encoding.name(),
                "server": args.remote.server.as_deref().unwrap_or("in-process"),
                "seconds": wall, "ok": sorted.len(), "errors": errors,
                "requests_per_s": sorted.len() as f64 / wall,
                "p50_ms": pct(0.5) * 1e3, "p99_ms": pct(0.99) * 1e3,
                "grpc_over_in_process": ratio, "peak_mib": peak,
            })
        );
        return;
    }
    let or_dash = |v: Option<String>| v.unwrap_or_else(|| "–".to_string());
    println!(
        "| {size}² | {clients} | {} | {:.1} | {:.1} | {:.1} | {errors} | {} | {} |",
        args.encoding.name(),
        sorted.len() as f64 / wall,
        pct(0.5) * 1e3,
        pct(0.99) * 1e3,
        or_dash(ratio.map(|r| format!("{r:.2}×"))),
        or_dash(peak.map(|p| format!("{p:.0}")))
    );
}

/// Peak resident memory of this process (the in-process server's), MiB.
fn peak_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}
