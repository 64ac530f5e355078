//! `marcopolo plan` (one A* path) and `marcopolo place` (initial placement).

use super::BackendArg;
use anyhow::Context;
use marcopolo::fields::FieldProblem;
use marcopolo::grid::CellGrid;
use marcopolo::plan::deploy::PlanContext;
use marcopolo::plan::placement::place;
use marcopolo::plan::LocalPlanner;
use marcopolo::plan::{GridSearch, SearchOutcome};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `marcopolo plan`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Sensor id (its index in the scenario's [[sensors]]).
    #[arg(long)]
    pub sensor: usize,
    /// Goal point `X,Y`; its cell must be free for the sensor's kind.
    #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
    pub to: glam::Vec2,
    /// Field backend for the reward fields.
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: BackendArg,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `marcopolo place`.
#[derive(Debug, clap::Args)]
pub struct PlaceArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Write the scenario with the placed sensor positions here.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Most rounds of coordinate ascent over all sensors.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub rounds: u32,
    /// Field backend.
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: BackendArg,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

fn parse_point(text: &str) -> Result<glam::Vec2, String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [x, y] = parts.as_slice() else {
        return Err(format!("expected X,Y, got {text:?}"));
    };
    let parse = |s: &str| {
        s.parse::<f32>()
            .map_err(|e| format!("{s:?} is not a number: {e}"))
    };
    let (x, y) = (parse(x)?, parse(y)?);
    if !x.is_finite() || !y.is_finite() {
        return Err(format!("{text:?} is not a finite point"));
    }
    Ok(glam::Vec2::new(x, y))
}

pub fn run_plan(args: PlanArgs) -> anyhow::Result<ExitCode> {
    let scenario = crate::cli::load_scenario(&args.scenario)?;
    let n = scenario.world.sensors.len();
    let sensor = *scenario.world.sensors.get(args.sensor).ok_or_else(|| {
        anyhow::anyhow!(
            "--sensor: unknown sensor id {} ({})",
            args.sensor,
            marcopolo::world::valid_sensor_ids(n)
        )
    })?;
    let grid = CellGrid::new(&scenario);
    let problem = FieldProblem::new(&scenario, &grid);
    let fields = args
        .backend
        .open()?
        .compute(&problem)
        .context("field computation failed")?;
    let ctx = PlanContext::for_scenario(&scenario, &grid, &problem, &fields);
    let mut search = GridSearch::new(grid.shape.len());
    let (outcome, reward) = ctx
        .path_to(&mut search, args.sensor, args.to, "point")
        .context("--to")?;
    match outcome {
        SearchOutcome::Found(path) => {
            if args.json {
                let points: Vec<[f32; 2]> = path.points.iter().map(|p| [p.x, p.y]).collect();
                println!(
                    "{}",
                    json!({
                        "found": true, "sensor": args.sensor, "kind": sensor.kind.name(),
                        "cost": path.cost, "reward": reward, "length": path.length,
                        "expansions": path.expansions, "path": points,
                    })
                );
            } else {
                println!(
                    "sensor {} ({}): {} cells, length {:.2}, cost {:.4}, reward {:.4}, {} expansions",
                    args.sensor,
                    sensor.kind,
                    path.cells.len(),
                    path.length,
                    path.cost,
                    reward,
                    path.expansions
                );
                let text: Vec<String> = path
                    .points
                    .iter()
                    .map(|p| format!("({:.1}, {:.1})", p.x, p.y))
                    .collect();
                println!("{}", text.join(" → "));
            }
            Ok(ExitCode::SUCCESS)
        }
        SearchOutcome::NoPath { expansions } => {
            if args.json {
                println!(
                    "{}",
                    json!({ "found": false, "sensor": args.sensor, "expansions": expansions })
                );
            } else {
                println!("no path: the goal is not reachable for sensor {} ({expansions} cells expanded)", args.sensor);
            }
            Ok(ExitCode::from(1))
        }
    }
}

pub fn run_place(args: PlaceArgs) -> anyhow::Result<ExitCode> {
    let scenario = crate::cli::load_scenario(&args.scenario)?;
    let mut planner = LocalPlanner::new(args.backend.open()?);
    let report = place(&scenario, &mut planner, args.rounds as usize)?;
    if let Some(out) = &args.out {
        let text = std::fs::read_to_string(&args.scenario)?;
        let placed = with_positions(&text, &report.positions)
            .with_context(|| format!("cannot rewrite {}", args.scenario.display()))?;
        std::fs::write(out, placed).with_context(|| format!("cannot write {}", out.display()))?;
        crate::cli::outputs::wrote(out);
    }
    let a_min = scenario.coverage.min_area_coverage;
    if args.json {
        let positions: Vec<[f32; 2]> = report.positions.iter().map(|p| [p.x, p.y]).collect();
        println!(
            "{}",
            json!({
                "before": { "p_track_k": report.before.p_track_k, "area_coverage": report.before.area_coverage },
                "after": { "p_track_k": report.after.p_track_k, "area_coverage": report.after.area_coverage },
                "min_area_coverage": a_min, "feasible": report.feasible,
                "moves": report.moves.len(), "rounds": report.rounds, "positions": positions,
                "out": args.out.as_ref().map(|p| p.display().to_string()),
            })
        );
    } else {
        println!(
            "P_S^{k}: {:.4} → {:.4}   area coverage: {:.4} → {:.4} (A_min {a_min:.2}{})",
            report.before.p_track_k,
            report.after.p_track_k,
            report.before.area_coverage,
            report.after.area_coverage,
            if report.feasible { "" } else { ", NOT met" },
            k = scenario.coverage.k
        );
        println!("{} moves in {} rounds", report.moves.len(), report.rounds);
        for (j, p) in report.positions.iter().enumerate() {
            println!("sensor {j}: ({:.1}, {:.1})", p.x, p.y);
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The scenario text with each `[[sensors]]` position replaced, comments kept.
fn with_positions(text: &str, positions: &[glam::Vec2]) -> anyhow::Result<String> {
    let mut doc: toml_edit::DocumentMut = text.parse()?;
    let sensors = doc["sensors"]
        .as_array_of_tables_mut()
        .ok_or_else(|| anyhow::anyhow!("no [[sensors]] tables"))?;
    for (table, p) in sensors.iter_mut().zip(positions) {
        let mut pos = toml_edit::Array::new();
        pos.push(p.x as f64);
        pos.push(p.y as f64);
        table["position"] = toml_edit::value(pos);
    }
    Ok(doc.to_string())
}
