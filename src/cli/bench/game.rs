//! `marcopolo bench game`: environment steps per second of one held game,
//! driven through the Rust API (`in-process`) and through the GameService
//! over loopback (`grpc`), one after the other in the same run.
//!
//! Both modes play the same episodes: game `e` has seed `--seed + e`, and
//! one action RNG seeded with `--seed` draws every controlled sensor's
//! action uniformly from the ten discrete ones (AUTO, STAY, MOVE in each of
//! the eight directions), so a mode's n-th Step gives the same actions in
//! both. `in-process` calls what the service's game thread calls for a
//! Step (`Game::play`: the actions, one decision interval, the rewards, the
//! observation; and `finish` on the last one); `grpc` adds the messages, HTTP/2 on loopback, the server's
//! game thread hand-off and decoding the reply (the windows as
//! `--encoding`: little-endian bytes by default, as the Python environments
//! ask), with one client sending its Steps one after the other.
//!
//! What it measures: the wall time of each Step alone. Creating a game
//! (CreateGame, or `Game::new` + `take_control` + the first observation)
//! and closing it are not in the step rate; they are reported apart, as
//! games created and their mean set-up time. What it does not measure:
//! concurrent clients or games, GOTO actions (A* routes), a remote server,
//! TLS or tokens, and the cost of the RNG drawing the actions.

use super::load::WireEncoding;
use anyhow::Context;
use marcopolo::fields::cpu::CpuBackend;
use marcopolo::game::control::observation::{ObservationOptions, MAX_WINDOW};
use marcopolo::game::control::reward::RewardWeights;
use marcopolo::game::control::{decision_steps, Action, Direction};
use marcopolo::game::Game;
use marcopolo::service::proto::game_service_client::GameServiceClient;
use marcopolo::service::proto::{self, action::Action as A};
use marcopolo::service::{serve, ServiceConfig};
use marcopolo::world::Scenario;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Arguments of `marcopolo bench game`.
#[derive(Debug, clap::Args)]
pub struct GameArgs {
    /// The scenario file the games are played on.
    #[arg(default_value = "scenarios/figure2.toml")]
    pub scenario: PathBuf,
    /// Control the first N sensors (default: all of them).
    #[arg(long)]
    pub controlled: Option<usize>,
    /// W, the side of each controlled sensor's observation window, cells.
    #[arg(long, default_value_t = 32, value_parser = clap::value_parser!(u32).range(1..=MAX_WINDOW as i64))]
    pub window: u32,
    /// Seconds of game one Step plays: a positive whole multiple of the
    /// scenario's dt.
    #[arg(long, default_value_t = 1.0)]
    pub interval: f64,
    /// Seeds the action draws, and game e's seed is this + e.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Wall seconds per mode; a game that ends is replaced by a new one.
    #[arg(long, default_value_t = 5.0)]
    pub seconds: f64,
    /// How the grpc mode's replies carry the windows (the Python
    /// environments ask for little-endian bytes).
    #[arg(long, value_enum, default_value_t = WireEncoding::LittleEndian)]
    pub encoding: WireEncoding,
    /// Print one JSON object per mode instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// What one mode measured.
#[derive(Default)]
struct Measured {
    /// Seconds of each Step.
    steps: Vec<f64>,
    /// `dt` steps played, all Steps together.
    dt_steps: u64,
    /// Seconds of setting each game up, not in the step rate.
    creates: Vec<f64>,
}

/// The checked flags and what both modes play.
struct Plan {
    scenario: Scenario,
    toml: String,
    controlled: Vec<usize>,
    /// `dt` steps per Step.
    per_step: u64,
    options: ObservationOptions,
}

pub fn run(args: GameArgs) -> anyhow::Result<ExitCode> {
    if !(0.1..=600.0).contains(&args.seconds) {
        anyhow::bail!(
            "--seconds: {} is out of range, expected 0.1..=600",
            args.seconds
        );
    }
    let plan = plan(&args)?;
    let in_process = {
        eprintln!("bench game: in-process for {} s", args.seconds);
        in_process(&plan, &args)?
    };
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    eprintln!("bench game: grpc for {} s", args.seconds);
    let grpc = runtime.block_on(serve_and_play(&plan, &args))?;
    if !args.json {
        println!("| mode | env steps/s | mean ms | p50 ms | p99 ms | game s / wall s | gRPC / in-process (mean ms) | games created | mean create ms |");
        println!("|---|---|---|---|---|---|---|---|---|");
    }
    let reference = mean(&in_process.steps);
    print_row("in-process", &plan, &args, &in_process, reference);
    print_row("grpc", &plan, &args, &grpc, reference);
    Ok(ExitCode::SUCCESS)
}

/// The flags checked against the scenario.
fn plan(args: &GameArgs) -> anyhow::Result<Plan> {
    let scenario = crate::cli::load_scenario(&args.scenario)?;
    let toml = std::fs::read_to_string(&args.scenario)
        .with_context(|| format!("reading {}", args.scenario.display()))?;
    let n = scenario.world.sensors.len();
    let controlled = args.controlled.unwrap_or(n);
    if controlled > n {
        anyhow::bail!("--controlled: {controlled} is more than the scenario's {n} sensors");
    }
    let dt = scenario.game.dt;
    // CreateGame's own rule, so both modes accept the same flags.
    let Some(per_step) = decision_steps(args.interval, dt) else {
        anyhow::bail!(
            "--interval: {} s is not a positive whole multiple of the scenario's dt = {dt} s",
            args.interval
        );
    };
    Ok(Plan {
        scenario,
        toml,
        controlled: (0..controlled).collect(),
        per_step,
        options: ObservationOptions {
            window: args.window as usize,
        },
    })
}

/// Draws one of the ten discrete actions: 0 AUTO, 1 STAY, 2..10 MOVE.
fn draw(rng: &mut ChaCha8Rng) -> usize {
    rng.random_range(0..2 + Direction::ALL.len())
}

fn action(i: usize) -> Action {
    match i {
        0 => Action::Auto,
        1 => Action::Stay,
        d => Action::Move(Direction::ALL[d - 2]),
    }
}

fn proto_action(i: usize) -> A {
    match i {
        0 => A::Auto(proto::Auto {}),
        1 => A::Stay(proto::Stay {}),
        // Proto directions are 1..=8 in `Direction::ALL`'s order.
        d => A::Move(d as i32 - 1),
    }
}

/// Game `episode`'s seed, `--seed` + episode.
fn game_seed(args: &GameArgs, episode: u64) -> anyhow::Result<u64> {
    args.seed
        .checked_add(episode)
        .ok_or_else(|| anyhow::anyhow!("--seed: {} + {episode} games passes 2^64", args.seed))
}

/// The deadline of a mode starting now.
fn deadline(args: &GameArgs) -> Instant {
    Instant::now() + Duration::from_secs_f64(args.seconds)
}

/// The Rust API, as the service's game thread drives it.
fn in_process(plan: &Plan, args: &GameArgs) -> anyhow::Result<Measured> {
    let scenario = &plan.scenario;
    let reward = RewardWeights::with_w_d(scenario.plan.reward.w_d as f64);
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut m = Measured::default();
    let end = deadline(args);
    for episode in 0.. {
        if Instant::now() >= end {
            break;
        }
        let mut backend = CpuBackend::new();
        let t = Instant::now();
        let mut game = Game::new(scenario, &mut backend, game_seed(args, episode)?, None)?;
        game.take_control(&plan.controlled, false)?;
        std::hint::black_box(game.observe(&plan.controlled, &plan.options));
        m.creates.push(t.elapsed().as_secs_f64());
        // At least one Step, so a set-up longer than `--seconds` still has a rate.
        while m.steps.is_empty() || Instant::now() < end {
            let actions: Vec<(usize, Action)> = (plan.controlled.iter())
                .map(|&j| (j, action(draw(&mut rng))))
                .collect();
            let t = Instant::now();
            let played = game.play(
                &actions,
                plan.per_step,
                &plan.controlled,
                &reward,
                &plan.options,
            )?;
            m.dt_steps += played.interval.steps;
            std::hint::black_box(played);
            if game.is_over() {
                // The service's last Step finishes the game and sends its summary.
                let (summary, _) = game.finish()?;
                std::hint::black_box(serde_json::to_string(&summary)?);
                m.steps.push(t.elapsed().as_secs_f64());
                break;
            }
            m.steps.push(t.elapsed().as_secs_f64());
        }
    }
    Ok(m)
}

/// Serves on a loopback port, plays over it for `--seconds`, then stops
/// the server.
async fn serve_and_play(plan: &Plan, args: &GameArgs) -> anyhow::Result<Measured> {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await?;
    let addr = listener.local_addr()?;
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(serve(listener, ServiceConfig::default(), async {
        let _ = stopped.await;
    }));
    let played = play_grpc(&format!("http://{addr}"), plan, args).await;
    let _ = stop.send(());
    server.await?.map_err(|e| anyhow::anyhow!("{e}"))?;
    played
}

/// One client stepping games one after the other until the deadline.
async fn play_grpc(url: &str, plan: &Plan, args: &GameArgs) -> anyhow::Result<Measured> {
    let channel = tonic::transport::Endpoint::from_shared(url.to_string())?
        .connect()
        .await?;
    let mut client = GameServiceClient::new(channel).max_decoding_message_size(usize::MAX);
    let create = proto::CreateGameRequest {
        scenario: Some(proto::GameScenario {
            source: Some(proto::game_scenario::Source::ScenarioToml(
                plan.toml.clone(),
            )),
        }),
        controlled: plan.controlled.iter().map(|&j| j as u32).collect(),
        decision_interval: Some(args.interval),
        observation: Some(proto::ObservationOptions {
            window: Some(args.window),
            encoding: args.encoding.proto().into(),
        }),
        ..Default::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut m = Measured::default();
    let end = deadline(args);
    for episode in 0.. {
        if Instant::now() >= end {
            break;
        }
        let t = Instant::now();
        let request = proto::CreateGameRequest {
            seed: Some(game_seed(args, episode)?),
            ..create.clone()
        };
        let game_id = (client.create_game(request).await)
            .map_err(|s| anyhow::anyhow!("CreateGame refused: {}", s.message()))?
            .into_inner()
            .game_id;
        m.creates.push(t.elapsed().as_secs_f64());
        let mut over = false;
        while !over && (m.steps.is_empty() || Instant::now() < end) {
            let step = proto::StepRequest {
                game_id: game_id.clone(),
                actions: (plan.controlled.iter())
                    .map(|&j| proto::Action {
                        sensor: j as u32,
                        action: Some(proto_action(draw(&mut rng))),
                    })
                    .collect(),
            };
            let t = Instant::now();
            let reply = (client.step(step).await)
                .map_err(|s| anyhow::anyhow!("Step refused: {}", s.message()))?
                .into_inner();
            m.steps.push(t.elapsed().as_secs_f64());
            m.dt_steps += reply.steps;
            over = reply.truncated;
        }
        // Frees the game's slot; a game cut off by the deadline too.
        (client.close_game(proto::CloseGameRequest { game_id }).await)
            .map_err(|s| anyhow::anyhow!("CloseGame refused: {}", s.message()))?;
    }
    Ok(m)
}

fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// One mode's row: `reference` is the in-process mean Step, seconds.
fn print_row(mode: &str, plan: &Plan, args: &GameArgs, m: &Measured, reference: f64) {
    let mut sorted = m.steps.clone();
    sorted.sort_by(f64::total_cmp);
    let pct = |q: f64| {
        sorted
            .get(((sorted.len() as f64 - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    let stepping: f64 = m.steps.iter().sum();
    let rate = m.steps.len() as f64 / stepping;
    let game_rate = m.dt_steps as f64 * plan.scenario.game.dt / stepping;
    let ratio = mean(&m.steps) / reference;
    let create_ms = mean(&m.creates) * 1e3;
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "mode": mode, "scenario": args.scenario.display().to_string(),
                "sensors": plan.scenario.world.sensors.len(),
                "controlled": plan.controlled.len(), "window": args.window,
                "interval_s": args.interval, "seed": args.seed,
                "encoding": args.encoding.name(),
                "steps": m.steps.len(), "stepping_s": stepping,
                "steps_per_s": rate, "mean_ms": mean(&m.steps) * 1e3,
                "p50_ms": pct(0.5) * 1e3, "p99_ms": pct(0.99) * 1e3,
                "game_s_per_wall_s": game_rate, "grpc_over_in_process_mean": ratio,
                "games_created": m.creates.len(), "mean_create_ms": create_ms,
            })
        );
        return;
    }
    println!(
        "| {mode} | {rate:.1} | {:.2} | {:.2} | {:.2} | {game_rate:.1} | {ratio:.2}× | {} | {create_ms:.1} |",
        mean(&m.steps) * 1e3,
        pct(0.5) * 1e3,
        pct(0.99) * 1e3,
        m.creates.len(),
    );
}
