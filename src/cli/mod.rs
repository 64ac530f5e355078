//! The `marcopolo` command line: argument parsing and one module per command.
//!
//! Commands print human text by default and one JSON object with `--json`;
//! the files they write are named by `--out FILE` (by extension,
//! `outputs.rs`), each announced as `wrote FILE` on stderr.
//! Errors travel up as `anyhow` chains; `main` prints them without a backtrace.

mod batch;
mod bench;
mod compare;
mod coverage;
mod outputs;
mod plan;
mod plot;
mod remote;
mod serve;
mod sim;
mod view;

use clap::{Parser, Subcommand, ValueEnum};
use marcopolo::fields::select::BackendChoice;
use std::process::ExitCode;

/// Cooperative multi-target tracking by heterogeneous mobile robot sensors.
#[derive(Debug, Parser)]
#[command(name = "marcopolo", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Evaluate track coverage, gain, area coverage and P_R fields of a scenario.
    Coverage(coverage::CoverageArgs),
    /// Run the game: targets, detections, deployments, captures.
    Sim(sim::SimArgs),
    /// Serve fields, paths and deployments over gRPC (marcopolo.v1).
    Serve(serve::ServeArgs),
    /// Write a scenario as a binary marcopolo.v1.WorldSnapshot.
    Snapshot(serve::SnapshotArgs),
    /// Write a trace as a self-contained HTML replay.
    View(view::ViewArgs),
    /// Monte Carlo: many seeded runs (sharded if asked), one summary line each.
    Batch(batch::BatchArgs),
    /// Statistics (mean, spread, 95% intervals) and a figure over batch outputs.
    Report(batch::ReportArgs),
    /// Compare settings of a scenario on the same seeds, with paired differences.
    Compare(compare::CompareArgs),
    /// Plan one sensor's A* path to a point over the reward costs.
    Plan(plan::PlanArgs),
    /// Place the sensors to maximise P_S^k subject to area coverage ≥ A_min.
    Place(plan::PlaceArgs),
    /// Benchmarks (timings are printed, not asserted).
    #[command(subcommand)]
    Bench(bench::BenchCommand),
}

/// Which field backend evaluates the fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    /// The rayon CPU backend (the reference).
    Cpu,
    /// The wgpu backend on any adapter (a software one too); an error without one.
    Gpu,
    /// A real GPU when present, else the CPU; falls back to the CPU if the GPU fails.
    Auto,
}

impl BackendArg {
    /// The library's choice for this flag value.
    pub fn choice(self) -> BackendChoice {
        match self {
            BackendArg::Cpu => BackendChoice::Cpu,
            BackendArg::Gpu => BackendChoice::Gpu,
            BackendArg::Auto => BackendChoice::Auto,
        }
    }

    /// Opens the backend.
    pub fn open(self) -> anyhow::Result<Box<dyn marcopolo::fields::FieldBackend + Send>> {
        Ok(self.choice().open()?)
    }
}

/// Loads and validates a scenario file; an error names the file once, and
/// where in it the problem is as `file:line:column` when the text says.
pub(crate) fn load_scenario(path: &std::path::Path) -> anyhow::Result<marcopolo::world::Scenario> {
    use anyhow::Context;
    let text = match std::fs::read_to_string(path) {
        Ok(text) => text,
        Err(_) => {
            // The library's own error names the I/O reason.
            return marcopolo::world::Scenario::load(path)
                .with_context(|| format!("invalid scenario {}", path.display()));
        }
    };
    scenario_from_text(&text, path)
}

/// Validates scenario `text` read from `path`, an error as
/// [`load_scenario`] gives it.
pub(crate) fn scenario_from_text(
    text: &str,
    path: &std::path::Path,
) -> anyhow::Result<marcopolo::world::Scenario> {
    use marcopolo::world::{locate, Scenario, ScenarioError};
    let shown = path.display();
    Scenario::from_toml_str(text, &shown.to_string()).map_err(|e| match &e {
        ScenarioError::Syntax {
            message,
            at: Some((line, column)),
            excerpt,
            ..
        } => anyhow::anyhow!("invalid scenario {shown}:{line}:{column}: {message}\n{excerpt}"),
        _ => match (e.field() != "scenario")
            .then(|| locate(text, e.field()))
            .flatten()
        {
            Some((line, column)) => {
                anyhow::anyhow!("invalid scenario {shown}:{line}:{column}: {e}")
            }
            None => anyhow::Error::new(e).context(format!("invalid scenario {shown}")),
        },
    })
}

/// Runs the parsed command.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Coverage(args) => coverage::run(args),
        Command::Sim(args) => sim::run(args),
        Command::Serve(args) => serve::run_serve(args),
        Command::Snapshot(args) => serve::run_snapshot(args),
        Command::View(args) => view::run(args),
        Command::Batch(args) => batch::run_batch(args),
        Command::Report(args) => batch::run_report(args),
        Command::Compare(args) => compare::run(args),
        Command::Plan(args) => plan::run_plan(args),
        Command::Place(args) => plan::run_place(args),
        Command::Bench(cmd) => bench::run(cmd),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
    }
}
