//! `marcopolo compare`: one scenario under several settings, every variant on
//! the same seeds (common random numbers), with per-metric estimates and the
//! paired differences from the first variant.
//!
//! A variant is the scenario text with some `section.key` values replaced
//! (`variants.rs`); the runs go through batch's runner
//! ([`super::batch::run_games`]); `table.rs` estimates and prints, `chart.rs`
//! draws, `front.rs` finds and draws the front of captures against distance.

mod chart;
mod front;
mod table;
mod variants;

use super::batch;
use super::BackendArg;
use anyhow::{bail, Context};
use marcopolo::game::Summary;
use marcopolo::world::Scenario;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use variants::Variant;

/// Arguments of `marcopolo compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// A scenario key `section.key` and its values; several flags make the
    /// cartesian product, and the first variant is the baseline.
    #[arg(long = "vary", value_name = "KEY=V1,V2,…", required = true)]
    pub vary: Vec<String>,
    /// Runs per variant, with seeds from the scenario's `[game] seed` upwards.
    #[arg(long, conflicts_with = "seeds")]
    pub runs: Option<u64>,
    /// Seeds `A..B` (half-open), the same for every variant.
    #[arg(long, value_parser = batch::parse_seeds)]
    pub seeds: Option<(u64, u64)>,
    /// Parallel runs (default: all cores); the results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Field backend of every run.
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: BackendArg,
    /// Print one JSON object instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Write a file, by its extension: `.svg` or `.png` the chart (every
    /// compared metric per variant with 95% error bars), `.json` the
    /// tables as JSON. Repeat for several.
    #[arg(long, value_name = "FILE")]
    pub out: Vec<PathBuf>,
    /// The chart as PNG; the same as `--out FILE.png`.
    #[arg(long, value_name = "FILE.png")]
    pub png: Option<PathBuf>,
    /// The chart as SVG; the same as `--out FILE.svg`.
    #[arg(long, value_name = "FILE.svg")]
    pub svg: Option<PathBuf>,
    /// Draw the front above the chart's panels: capture rate and captures
    /// by pursuer against distance per sensor, each variant with both
    /// intervals, the variants no other beats on both joined (always in a
    /// PNG). The printed tables and the JSON name the front either way.
    #[arg(long)]
    pub front: bool,
}

pub fn run(args: CompareArgs) -> anyhow::Result<ExitCode> {
    let (base, doc) = read_scenario(&args.scenario)?;
    let varies = variants::parse_varies(&args.vary)?;
    let outputs = crate::cli::outputs::ChartOutputs::sort(
        &args.out,
        args.png.as_deref(),
        args.svg.as_deref(),
    )?;
    if args.front && outputs.charts.is_empty() {
        bail!("--front draws on the chart: give --out FILE.svg or FILE.png (the tables and the JSON name the front without it)");
    }
    let variants = variants::variants(&doc, &varies, &args.scenario)?;
    let (a, b) = batch::seed_range(&base, args.runs, args.seeds)?;
    let seeds: Vec<u64> = (a..b).collect();
    if seeds.is_empty() {
        bail!("no seeds in {a}..{b}");
    }
    let runs = run_variants(&variants, &seeds, &args)?;
    let table = table::table(&runs)?;
    let fixed = variants::fixed(&varies);
    let on_front = front::front(&table);
    let json = || table::to_json(&args.scenario, &fixed, &variants, (a, b), &table, &on_front);
    if args.json {
        println!("{}", json());
    } else {
        table::print_tables(&args.scenario, &fixed, &variants, (a, b), &table, &on_front);
    }
    if let Some(path) = &outputs.json {
        std::fs::write(path, json().to_string() + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?;
        crate::cli::outputs::wrote(path);
    }
    let png = outputs
        .charts
        .iter()
        .any(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")));
    write_charts(
        &args.scenario,
        &outputs.charts,
        (a, b),
        &fixed,
        &variants,
        &table,
        args.front || png,
    )?;
    Ok(ExitCode::SUCCESS)
}

/// The scenario, validated as it stands, and its text as a document for the
/// variants to edit.
fn read_scenario(path: &Path) -> anyhow::Result<(Scenario, toml_edit::DocumentMut)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let base = crate::cli::scenario_from_text(&text, path)?;
    let doc: toml_edit::DocumentMut = text
        .parse()
        .with_context(|| format!("invalid scenario {}", path.display()))?;
    Ok((base, doc))
}

/// Every variant on every seed in one pool; the summaries as
/// `[variant][seed]`, a failed run's error naming its variant.
fn run_variants(
    variants: &[Variant],
    seeds: &[u64],
    args: &CompareArgs,
) -> anyhow::Result<Vec<Vec<Summary>>> {
    let started = std::time::Instant::now();
    let work: Vec<(&Scenario, u64)> = variants
        .iter()
        .flat_map(|v| seeds.iter().map(move |&s| (&v.scenario, s)))
        .collect();
    let mut results = batch::run_games(&work, args.jobs, args.backend)?.into_iter();
    let mut runs: Vec<Vec<Summary>> = Vec::new();
    for v in variants {
        let r = results
            .by_ref()
            .take(seeds.len())
            .collect::<anyhow::Result<Vec<_>>>()
            .with_context(|| format!("variant {}", v.label))?;
        runs.push(r);
    }
    let wall = started.elapsed().as_secs_f64();
    eprintln!(
        "{} variants × {} seeds = {} runs in {wall:.2} s",
        variants.len(),
        seeds.len(),
        work.len()
    );
    Ok(runs)
}

/// The chart into each of `charts` (SVG or PNG by extension).
fn write_charts(
    scenario: &Path,
    charts: &[PathBuf],
    seeds: (u64, u64),
    fixed: &[(String, toml_edit::Value)],
    variants: &[Variant],
    table: &table::Table,
    with_front: bool,
) -> anyhow::Result<()> {
    if charts.is_empty() {
        return Ok(());
    }
    let name = (scenario.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| scenario.display().to_string());
    let svg = chart::chart(&name, seeds, fixed, variants, table, with_front)?;
    for path in charts {
        super::plot::write(path, &svg, 1500)?;
        crate::cli::outputs::wrote(path);
    }
    Ok(())
}
