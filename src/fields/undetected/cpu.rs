//! The map's step on the CPU, in f64 (the reference): transport of every
//! heading layer as a gather, heading redraws, arrivals and thinning.
//! Rows run in parallel; every sum is taken in a fixed order, so the result
//! does not depend on the thread count.

use super::{expected_arrivals, layer_velocity, UndetectedMap, UndetectedProblem};
use super::{HEADING_BINS, LAYERS, PER_THETA0, SPEED_CLASSES, THETA0_BINS};
use glam::Vec2;
use rayon::prelude::*;

/// Where the mass of one layer goes in one step: the four destination
/// offsets (dx, dy) and their bilinear weights.
#[derive(Debug, Clone, Copy)]
struct Shift {
    offsets: [(i64, i64); 4],
    weights: [f64; 4],
}

fn shift_of(problem: &UndetectedProblem, layer: usize) -> Shift {
    let d = layer_velocity(problem, layer) * (problem.dt / problem.shape.cell as f64);
    let (ix, iy) = (d.x.floor(), d.y.floor());
    let (fx, fy) = (d.x - ix, d.y - iy);
    let (ix, iy) = (ix as i64, iy as i64);
    Shift {
        offsets: [(ix, iy), (ix + 1, iy), (ix, iy + 1), (ix + 1, iy + 1)],
        weights: [
            (1.0 - fx) * (1.0 - fy),
            fx * (1.0 - fy),
            (1.0 - fx) * fy,
            fx * fy,
        ],
    }
}

/// Cells whose centre lies in some disc (the area-coverage rule), in S.
pub fn covered_by(problem: &UndetectedProblem, discs: &[(Vec2, f32)]) -> Vec<u8> {
    let shape = problem.shape;
    (0..shape.len())
        .into_par_iter()
        .map(|c| {
            let p = shape.centre_of(c);
            (problem.inside[c] != 0 && discs.iter().any(|(q, r)| p.distance_squared(*q) <= r * r))
                as u8
        })
        .collect()
}

/// What happens to mass leaving cell `from` for cell `to`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Fate {
    /// Off the grid or out of S: it leaves.
    Exits,
    /// Into an obstacle: it stays where it was.
    Stays,
    /// It arrives.
    Moves,
}

/// The map one step of `problem.dt` later, with `discs` (centre, radius)
/// where the sensors are at its end.
pub fn step(
    problem: &UndetectedProblem,
    map: &UndetectedMap,
    discs: &[(Vec2, f32)],
) -> UndetectedMap {
    let cells = problem.shape.len();
    let covered = covered_by(problem, discs);
    let mut u = vec![0.0; LAYERS * cells];
    // Mass an obstacle turned back, by layer: it stays and takes a new heading.
    let mut turned = vec![0.0; LAYERS * cells];
    let (mut exited, mut detected) = (0.0, 0.0);
    for layer in 0..LAYERS {
        let range = layer * cells..(layer + 1) * cells;
        let (out, seen) = transport(
            problem,
            (&map.covered, &covered),
            shift_of(problem, layer),
            &map.u[range.clone()],
            (&mut u[range.clone()], &mut turned[range]),
        );
        exited += out;
        detected += seen;
    }
    turn_back(&mut u, &turned, cells);
    redraw_headings(problem, &mut u, cells);
    let arrivals = expected_arrivals(map.t + problem.dt, problem.count, problem.mean_interarrival)
        - expected_arrivals(map.t, problem.count, problem.mean_interarrival);
    detected += arrive(problem, &covered, arrivals, &mut u);
    UndetectedMap {
        t: map.t + problem.dt,
        u,
        covered,
        arrived: map.arrived + arrivals,
        exited: map.exited + exited,
        detected: map.detected + detected,
    }
}

/// One layer's transport as a gather into `to` (and into `back`, what an
/// obstacle turned back), row by row; returns (exited, detected), the rows'
/// books summed in row order.
fn transport(
    problem: &UndetectedProblem,
    (before, now): (&[u8], &[u8]),
    shift: Shift,
    from: &[f64],
    (to, back): (&mut [f64], &mut [f64]),
) -> (f64, f64) {
    let shape = problem.shape;
    let (nx, ny) = (shape.nx as i64, shape.ny as i64);
    let keep = 1.0 - problem.p_detect;
    let fate = |x: i64, y: i64| -> Fate {
        if x < 0 || y < 0 || x >= nx || y >= ny || problem.inside[(y * nx + x) as usize] == 0 {
            Fate::Exits
        } else if problem.target_free[(y * nx + x) as usize] == 0 {
            Fate::Stays
        } else {
            Fate::Moves
        }
    };
    // Mass moving from `s` into `d` is thinned where it newly enters a disc.
    let newly = |s: usize, d: usize| now[d] != 0 && before[s] == 0;
    let books: Vec<(f64, f64)> = to
        .par_chunks_mut(shape.nx)
        .zip(back.par_chunks_mut(shape.nx))
        .enumerate()
        .map(|(y, (row, back_row))| {
            let y = y as i64;
            let (mut out, mut seen) = (0.0, 0.0);
            for (x, cell) in row.iter_mut().enumerate() {
                let x = x as i64;
                let d = (y * nx + x) as usize;
                if problem.target_free[d] == 0 {
                    continue;
                }
                let (mut sum, mut stays) = (0.0, 0.0);
                for (&(dx, dy), &w) in shift.offsets.iter().zip(&shift.weights) {
                    if w <= 0.0 {
                        continue;
                    }
                    // What arrives from the source this offset comes from.
                    let (sx, sy) = (x - dx, y - dy);
                    if sx >= 0 && sy >= 0 && sx < nx && sy < ny {
                        let s = (sy * nx + sx) as usize;
                        if problem.target_free[s] != 0 {
                            let m = w * from[s];
                            if newly(s, d) {
                                sum += m * keep;
                                seen += m * problem.p_detect;
                            } else {
                                sum += m;
                            }
                        }
                    }
                    // What this cell's own mass does along this offset.
                    let m = w * from[d];
                    match fate(x + dx, y + dy) {
                        Fate::Exits => out += m,
                        Fate::Stays if newly(d, d) => {
                            stays += m * keep;
                            seen += m * problem.p_detect;
                        }
                        Fate::Stays => stays += m,
                        Fate::Moves => {}
                    }
                }
                *cell = sum;
                back_row[x as usize] = stays;
            }
            (out, seen)
        })
        .collect();
    books
        .into_iter()
        .fold((0.0, 0.0), |(a, b), (o, s)| (a + o, b + s))
}

/// A target an obstacle stops takes another heading of its θ_0 (the game's
/// targets slide along the obstacle on the nearest free one): what each
/// cell's layers of one θ_0 turned back, shared over those layers.
fn turn_back(u: &mut [f64], turned: &[f64], cells: usize) {
    for b in 0..THETA0_BINS {
        for c in 0..cells {
            let pool: f64 = (0..PER_THETA0)
                .map(|l| turned[(b * PER_THETA0 + l) * cells + c])
                .sum();
            if pool != 0.0 {
                for l in 0..PER_THETA0 {
                    u[(b * PER_THETA0 + l) * cells + c] += pool / PER_THETA0 as f64;
                }
            }
        }
    }
}

/// This step's `arrivals` spread over the entry cells, each speed class at
/// heading θ_0 itself (the middle relative bin); returns what discs over
/// the entry cells detected (entering S inside a disc is entering the disc).
fn arrive(problem: &UndetectedProblem, covered: &[u8], arrivals: f64, u: &mut [f64]) -> f64 {
    let cells = problem.shape.len();
    let keep = 1.0 - problem.p_detect;
    let mut detected = 0.0;
    for &(cell, b, p) in &problem.entry {
        for class in 0..SPEED_CLASSES {
            let m = arrivals * p / SPEED_CLASSES as f64;
            let layer = b * PER_THETA0 + class * HEADING_BINS + HEADING_BINS / 2;
            if covered[cell] != 0 {
                u[layer * cells + cell] += m * keep;
                detected += m * problem.p_detect;
            } else {
                u[layer * cells + cell] += m;
            }
        }
    }
    detected
}

/// A share `redraw` of each cell's mass of each θ_0 takes a new heading
/// and speed, uniform over the relative bins and the speed classes.
fn redraw_headings(problem: &UndetectedProblem, u: &mut [f64], cells: usize) {
    let r = problem.redraw;
    for b in 0..THETA0_BINS {
        let block = &mut u[b * PER_THETA0 * cells..(b + 1) * PER_THETA0 * cells];
        for c in 0..cells {
            let total: f64 = (0..PER_THETA0).map(|l| block[l * cells + c]).sum();
            let share = r * total / PER_THETA0 as f64;
            for l in 0..PER_THETA0 {
                let v = &mut block[l * cells + c];
                *v = (1.0 - r) * *v + share;
            }
        }
    }
}
