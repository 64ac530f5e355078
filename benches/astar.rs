//! Grid A* against the `pathfinding` crate's `astar` on the same 8-connected
//! grids (20% random obstacles, random reward costs), same start, goal,
//! costs and heuristic: time, expansions per second and the path cost, side
//! by side in one run. `cargo bench --bench astar [-- SIZES]`, e.g. `-- 256,1024`.

use glam::Vec2;
use marcopolo::grid::{CellGrid, GridShape};
use marcopolo::plan::astar::CostModel;
use marcopolo::plan::reward::RewardField;
use marcopolo::plan::{Goal, GridSearch, SearchOutcome};
use marcopolo::world::{RewardWeights, SensorKind};
use ordered_float::OrderedFloat;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

fn world(n: usize, seed: u64) -> (CellGrid, RewardField) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let cells = n * n;
    let ugv: Vec<u8> = (0..cells)
        .map(|_| (rng.random::<f32>() >= 0.2) as u8)
        .collect();
    let shape = GridShape {
        nx: n,
        ny: n,
        cell: 1.0,
        origin: Vec2::ZERO,
    };
    let grid = CellGrid {
        shape,
        free: [ugv, vec![1; cells]],
        inside: vec![1; cells],
        target_free: vec![1; cells],
    };
    let costs = RewardField {
        p_r: (0..cells).map(|_| rng.random::<f32>() * 0.3).collect(),
        gain: vec![0.0; cells],
        g_hat: (0..cells).map(|_| rng.random()).collect(),
        weights: RewardWeights {
            w_r: 0.5,
            w_s: 0.5,
            w_d: 1.0,
            w_d_pursuit: 1.0,
        },
        w_d: 1.0,
    };
    (grid, costs)
}

/// Free cells ordered by distance to `p`.
fn free_near(grid: &CellGrid, p: Vec2) -> Vec<usize> {
    let mut cells: Vec<usize> = (0..grid.shape.len())
        .filter(|&c| grid.is_free(SensorKind::Ugv, c))
        .collect();
    cells.sort_by(|&a, &b| {
        grid.shape
            .centre_of(a)
            .distance(p)
            .total_cmp(&grid.shape.centre_of(b).distance(p))
    });
    cells.truncate(64);
    cells
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .map(|a| {
            a.split(',')
                .map(|s| s.parse().expect("sizes are integers"))
                .collect()
        })
        .unwrap_or_else(|| vec![256, 1024, 2048]);
    println!("| cells | implementation | ms per search (median) | expansions | Mexp/s | path cost | speed-up |");
    println!("|---|---|---|---|---|---|---|");
    for n in sizes {
        let (grid, costs) = world(n, n as u64);
        let kind = SensorKind::Ugv;
        // Opposite corners, on the connected part of the grid (a corner cell
        // can be walled in by random obstacles).
        let mut probe = GridSearch::new(grid.shape.len());
        let (start, goal) = free_near(&grid, Vec2::ZERO)
            .into_iter()
            .flat_map(|s| {
                free_near(&grid, Vec2::splat(n as f32))
                    .into_iter()
                    .map(move |g| (s, g))
            })
            .find(|&(s, g)| {
                matches!(
                    probe.search(&grid, kind, s, &Goal::Cell(g), &costs),
                    Ok(SearchOutcome::Found(_))
                )
            })
            .expect("corners connect");
        let target = grid.shape.centre_of(goal);
        let per_length = costs.min_cost_per_length();
        let runs = if n >= 2048 { 3 } else { 5 };

        // Ours, search state reused across calls (as the game and service do),
        // and fresh each call (allocation included), for a fair comparison.
        let mut search = GridSearch::new(grid.shape.len());
        let mut ours = Vec::new();
        let mut fresh = Vec::new();
        let mut outcome = None;
        for _ in 0..runs {
            let t = Instant::now();
            outcome = Some(
                search
                    .search(&grid, kind, start, &Goal::Cell(goal), &costs)
                    .unwrap(),
            );
            ours.push(t.elapsed().as_secs_f64());
            let t = Instant::now();
            let mut once = GridSearch::new(grid.shape.len());
            std::hint::black_box(
                once.search(&grid, kind, start, &Goal::Cell(goal), &costs)
                    .unwrap(),
            );
            fresh.push(t.elapsed().as_secs_f64());
        }
        let SearchOutcome::Found(path) = outcome.unwrap() else {
            panic!("no path at {n}")
        };

        let mut theirs = Vec::new();
        let mut their_cost = 0.0;
        let mut their_expansions = 0usize;
        for _ in 0..runs {
            let mut expanded = 0usize;
            let t = Instant::now();
            let result = pathfinding::directed::astar::astar(
                &start,
                |&c| {
                    expanded += 1;
                    grid.neighbours(kind, c)
                        .map(|(m, len)| (m, OrderedFloat(costs.edge(c, m, len))))
                        .collect::<Vec<_>>()
                },
                |&c| OrderedFloat(per_length * grid.shape.centre_of(c).distance(target)),
                |&c| c == goal,
            );
            theirs.push(t.elapsed().as_secs_f64());
            let (_, cost) = result.expect("pathfinding finds the path");
            their_cost = cost.0;
            their_expansions = expanded;
        }
        assert!(
            (their_cost - path.cost).abs() <= 1e-3 * path.cost,
            "{n}: costs differ: ours {} theirs {their_cost}",
            path.cost
        );
        let (ours, fresh, theirs) = (median(ours), median(fresh), median(theirs));
        let row = |name: &str, secs: f64, exp: usize, cost: f32| {
            println!(
                "| {n}² | {name} | {:.2} | {exp} | {:.1} | {cost:.3} | {:.2}× |",
                secs * 1e3,
                exp as f64 / secs / 1e6,
                theirs / secs
            );
        };
        row("marcopolo (reused state)", ours, path.expansions, path.cost);
        row("marcopolo (fresh state)", fresh, path.expansions, path.cost);
        row("pathfinding::astar", theirs, their_expansions, their_cost);
    }
}
