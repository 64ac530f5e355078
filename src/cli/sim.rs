//! `marcopolo sim`: one game run, its summary, trace and picture.

use super::BackendArg;
use anyhow::Context;
use marcopolo::game::{Game, Summary};
use marcopolo::plan::{LocalPlanner, Planner};
use marcopolo::render::{render_file, FieldOverlay};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `marcopolo sim`.
#[derive(Debug, clap::Args)]
pub struct SimArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Seed (default: the scenario's `[game] seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Field backend.
    #[arg(long, value_enum, default_value = "cpu", conflicts_with = "server")]
    pub backend: BackendArg,
    #[command(flatten)]
    pub remote: super::remote::ServerArgs,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write a file, what goes in it chosen by its extension: `.jsonl` the
    /// trace, `.html` the replay page, `.svg` or `.png` the final state
    /// drawn as Figure 2, `.json` the summary. Repeat for several.
    #[arg(long, value_name = "FILE")]
    pub out: Vec<PathBuf>,
    /// The trace (JSON Lines); the same as `--out FILE.jsonl`.
    #[arg(long, value_name = "FILE")]
    pub trace: Option<PathBuf>,
    /// The final state drawn (Figure 2 style) as .svg or .png; the same as
    /// `--out FILE.svg`.
    #[arg(long, value_name = "FILE")]
    pub render: Option<PathBuf>,
    /// The replay page; the same as `--out FILE.html`.
    #[arg(long, value_name = "FILE.html")]
    pub view: Option<PathBuf>,
    /// Also write, at each map refresh, the best gain and the best P_R per
    /// cell into the trace (8-bit, compressed), for the replay's heat map.
    #[arg(long)]
    pub trace_fields: bool,
    /// Overlay a heat map on the picture.
    #[arg(long, value_enum)]
    pub render_field: Option<FieldOverlay>,
}

/// The files a run writes: `--out` sorted by extension into the aliases'
/// places.
fn sort_outputs(args: &mut SimArgs) -> anyhow::Result<Option<PathBuf>> {
    let mut slots = [
        args.trace.take(),
        args.view.take(),
        args.render.take(),
        None,
    ];
    let kinds = [
        ("jsonl", 0),
        ("html", 1),
        ("svg", 2),
        ("png", 2),
        ("json", 3),
    ];
    let names = ["trace", "replay page", "picture", "summary"];
    crate::cli::outputs::sort_outputs(&args.out, &kinds, names, &mut slots)?;
    let [trace, view, render, summary] = slots;
    (args.trace, args.view, args.render) = (trace, view, render);
    if args.render_field.is_some() && args.render.is_none() {
        anyhow::bail!(
            "--render-field draws under the picture: it needs --out FILE.svg or FILE.png"
        );
    }
    Ok(summary)
}

pub fn run(mut args: SimArgs) -> anyhow::Result<ExitCode> {
    let summary_file = sort_outputs(&mut args)?;
    let scenario = crate::cli::load_scenario(&args.scenario)?;
    if let Some(path) = &args.render {
        marcopolo::render::check_extension(path)?;
    }
    let seed = args.seed.unwrap_or(scenario.game.seed);
    let planner = open_planner(&args)?;
    let backend_name = planner.name().to_string();
    let mut trace_file = create_trace(args.trace.as_deref())?;
    // Without --trace, --view keeps the trace in memory.
    let mut in_memory = Vec::new();
    let started = Instant::now();
    let sink: Option<&mut dyn std::io::Write> = match (&mut trace_file, &args.view) {
        (Some(w), _) => Some(w),
        (None, Some(_)) => Some(&mut in_memory),
        (None, None) => None,
    };
    if args.trace_fields && sink.is_none() {
        anyhow::bail!(
            "--trace-fields writes into the trace: it needs --out FILE.jsonl or --out FILE.html"
        );
    }
    let mut game = Game::with_planner(&scenario, planner, seed, sink)?;
    game.trace_fields(args.trace_fields);
    if let Some(stem) = args.scenario.file_stem() {
        game.name_scenario(&stem.to_string_lossy());
    }
    let (summary, final_state) = game.run()?;
    let wall = started.elapsed().as_secs_f64();
    if let Some(mut file) = trace_file {
        std::io::Write::flush(&mut file)?;
        crate::cli::outputs::wrote(args.trace.as_deref().expect("a trace file"));
    }
    if let Some(view) = &args.view {
        write_view(view, args.trace.as_deref(), in_memory)?;
        crate::cli::outputs::wrote(view);
    }
    if let Some(path) = &args.render {
        let title = args
            .scenario
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| args.scenario.display().to_string());
        render_file(path, &scenario, &final_state, args.render_field, &title)
            .with_context(|| format!("cannot render {}", path.display()))?;
        crate::cli::outputs::wrote(path);
    }
    if let Some(path) = &summary_file {
        let text = summary_json(&summary, wall, &backend_name)?;
        std::fs::write(path, text + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?;
        crate::cli::outputs::wrote(path);
    }
    if args.json {
        println!("{}", summary_json(&summary, wall, &backend_name)?);
    } else {
        print_text(&args.scenario, seed, &summary, wall, &backend_name);
    }
    Ok(ExitCode::SUCCESS)
}

/// The planner everything the game computes comes from: in this process on
/// `--backend`, or on the `--server`.
fn open_planner(args: &SimArgs) -> anyhow::Result<Box<dyn Planner>> {
    Ok(match args.remote.options()? {
        // P_R travels only for what shows it: field records, a P_R rendering.
        Some(options) => Box::new(
            marcopolo::service::RemotePlanner::connect_to(&options)?
                .asking_p_r(args.trace_fields || args.render_field == Some(FieldOverlay::PR)),
        ),
        None => Box::new(LocalPlanner::new(args.backend.open()?)),
    })
}

/// The `--trace` file, created before the game runs.
fn create_trace(path: Option<&Path>) -> anyhow::Result<Option<BufWriter<std::fs::File>>> {
    path.map(|path| {
        let file = std::fs::File::create(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        Ok(BufWriter::new(file))
    })
    .transpose()
}

/// Checks the trace (the `--trace` file once written, else the one kept in
/// memory) and writes it as the HTML replay `view`.
fn write_view(view: &Path, trace: Option<&Path>, in_memory: Vec<u8>) -> anyhow::Result<()> {
    let text = match trace {
        Some(path) => std::fs::read_to_string(path)?,
        None => String::from_utf8(in_memory)?,
    };
    marcopolo::view::check_trace(&text, "trace")?;
    std::fs::write(view, marcopolo::view::html(&text))
        .with_context(|| format!("cannot write {}", view.display()))
}

/// The summary as one JSON object, with the wall time (s), the simulated
/// seconds per wall second and the backend's name added.
fn summary_json(summary: &Summary, wall: f64, backend_name: &str) -> anyhow::Result<String> {
    let mut v = serde_json::to_value(summary)?;
    v["wall_s"] = serde_json::json!(wall);
    v["real_time_factor"] = serde_json::json!(summary.sim_time / wall.max(1e-9));
    v["backend"] = serde_json::json!(backend_name);
    Ok(serde_json::to_string(&v)?)
}

/// The summary in four lines of text (five with imperfect sensors).
fn print_text(scenario: &Path, seed: u64, summary: &Summary, wall: f64, backend_name: &str) {
    println!(
        "{}: seed {seed}, {:.0} s simulated in {:.2} s ({:.0}× real time, backend {})",
        scenario.display(),
        summary.sim_time,
        wall,
        summary.sim_time / wall.max(1e-9),
        backend_name
    );
    println!(
        "targets: {} entered, {} detected, {} captured ({} by their pursuer), {} escaped",
        summary.targets_entered,
        summary.targets_detected,
        summary.targets_captured,
        summary.captures_by_pursuer,
        summary.targets_escaped
    );
    println!(
        "detections {}, investigations {} ({} succeeded), pursuits {}",
        summary.detections,
        summary.investigations,
        summary.investigations_succeeded,
        summary.pursuits
    );
    match summary.mean_capture_time {
        Some(m) => println!("mean time from entry to capture: {m:.1} s"),
        None => println!("no captures"),
    }
    if let Some(b) = &summary.sensing {
        let missed = if b.entries > 0 {
            format!(
                ", {} of {} disc entries missed",
                b.missed_entries, b.entries
            )
        } else {
            String::new()
        };
        println!(
            "sensing: {} false alarms{missed}; {} tracks ({} false), {} misassociated \
             detections; on false tracks {} investigations, {} pursuits",
            b.false_alarms,
            b.tracks_started,
            b.false_tracks,
            b.misassociated_detections,
            b.investigations_of_false_tracks,
            b.pursuits_of_false_tracks
        );
    }
}
