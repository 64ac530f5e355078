//! Which layout of 12 sensors maximises track coverage P_S^k? A test of the
//! paper's remark (§II) that sensors grouped in the corners of S are best.
//!
//! Run: `cargo run --release --example layouts` (about 35 s on 2 cores; the
//! tables go to stdout, the elapsed time to stderr).
//!
//! S is a 100 m square; 12 UGVs of radius r = 8 m. P_S^k is SPEC §4's line
//! measure at 360 × 1024 lines, computed by the CPU backend, isotropic (the
//! motion-invariant measure dρ dθ) and under heading priors for tracks heading
//! south to north (direction 90°) with half-widths 10°, 30° and 60° (a half-width
//! of 90° accepts every line and equals the isotropic measure exactly).
//! Area coverage is measured on a 1 m grid. One table per k = 1, 2, 3.
//!
//! Layouts (positions are disc centres, 3 sensors per group):
//! - `corners, packed`: per corner, one disc touching both walls, at (r, r)
//!   from the corner, and one disc on each side of it along the walls, at
//!   (3r, r) and (r, 3r): each touches a wall and the first disc, none overlap.
//! - `huddles in the corners`: per corner, three robots 1 m apart, at (r, r),
//!   (r + 1, r) and (r, r + 1) from the corner: discs that nearly coincide, the
//!   literal "grouped in the corners" (the limit of coincident discs gives
//!   0.461 for every k, the inclusion–exclusion value `tests/layouts.rs` checks).
//! - `huddles at 25 and 75 m`: the same huddles at the corners of the middle
//!   square, (25 or 75, 25 or 75), to separate grouping from the corners.
//! - `huddles in a row`: the same huddles side by side across the tracks,
//!   at x = 12.5, 37.5, 62.5, 87.5 and y = 50.
//! - `grid 4 × 3`: centres of a 4 × 3 subdivision, x = 12.5 + 25i, y = 100/6 + 100j/3.
//! - `ring`: 12 discs evenly on a circle centred in S, the first at angle 0;
//!   its radius is the best of 10, 12, …, 42 m for each column, printed after @
//!   (neighbouring discs overlap below 30.9 m).
//! - `place from …`: `plan::placement::place` (coordinate ascent on the gain
//!   fields, on 2 m cells to keep the run short, `min_area_coverage` 0, the
//!   default; at most 40 rounds, never reached) started from the grid or from
//!   the packed corners, run for each column's measure.
//!
//! P_S^k depends on the discs and the line space only, not on the cell grid, so
//! it is evaluated on a coarse grid (`tests/layouts.rs` checks the values are
//! identical). For rows whose layout depends on the column (ring, placement)
//! the area-coverage column gives the range over the four columns' layouts.

use marcopolo::fields::{cpu::CpuBackend, FieldBackend, FieldProblem};
use marcopolo::grid::CellGrid;
use marcopolo::plan::placement::place;
use marcopolo::plan::LocalPlanner;
use marcopolo::world::Scenario;
use std::fmt::Write;
use std::time::Instant;

const SIDE: f64 = 100.0;
const RADIUS: f64 = 8.0;
const N_THETA: u32 = 360;
const N_RHO: u32 = 1024;
/// Heading-prior half-widths of the columns after the isotropic one, degrees.
const SPREADS: [f64; 3] = [10.0, 30.0, 60.0];
const RING_RADII: std::ops::RangeInclusive<u32> = 5..=21; // × 2 m: 10 … 42 m
const PLACE_ROUNDS: usize = 40;
/// Cell side of the grid placement moves on, m.
const PLACE_CELL: f64 = 2.0;
/// Distance between the robots of a huddle, m.
const HUDDLE_GAP: f64 = 1.0;

type Layout = Vec<(f64, f64)>;

/// Scenario text: the square, `[coverage]` with an optional prior, the discs.
fn scenario_text(cell: f64, k: u32, spread: Option<f64>, layout: &[(f64, f64)]) -> String {
    let mut t = format!(
        "[area]\npolygon = [[0.0, 0.0], [{SIDE}, 0.0], [{SIDE}, {SIDE}], [0.0, {SIDE}]]\n\
         [grid]\ncell = {cell}\n\
         [coverage]\nk = {k}\nepsilon = 0.2\nn_theta = {N_THETA}\nn_rho = {N_RHO}\n"
    );
    if let Some(s) = spread {
        writeln!(
            t,
            "heading_prior = {{ direction_deg = 90.0, spread_deg = {s} }}"
        )
        .unwrap();
    }
    for (x, y) in layout {
        write!(
            t,
            "[[sensors]]\nkind = \"ugv\"\nposition = [{x}, {y}]\nradius = {RADIUS}\nspeed = 1.0\n"
        )
        .unwrap();
    }
    t
}

fn scenario(cell: f64, k: u32, spread: Option<f64>, layout: &[(f64, f64)]) -> Scenario {
    Scenario::from_toml_str(&scenario_text(cell, k, spread, layout), "layouts")
        .unwrap_or_else(|e| panic!("{e}"))
}

/// P_S^k and area coverage by the CPU backend.
fn fields(s: &Scenario) -> (f64, f64) {
    let grid = CellGrid::new(s);
    let problem = FieldProblem::new(s, &grid);
    let f = CpuBackend::new().compute(&problem).expect("cpu fields");
    (f.p_track_k, f.area_coverage)
}

/// P_S^k (grid-independent: evaluated on 4 × 4 cells of 25 m).
fn p_track(k: u32, spread: Option<f64>, layout: &[(f64, f64)]) -> f64 {
    fields(&scenario(25.0, k, spread, layout)).0
}

/// Area coverage on 1 m cells.
fn area(layout: &[(f64, f64)]) -> f64 {
    fields(&scenario(1.0, 1, None, layout)).1
}

/// The four corners of S with the inward unit directions.
fn corners() -> [(f64, f64, f64, f64); 4] {
    [
        (0.0, 0.0, 1.0, 1.0),
        (SIDE, 0.0, -1.0, 1.0),
        (SIDE, SIDE, -1.0, -1.0),
        (0.0, SIDE, 1.0, -1.0),
    ]
}

fn corners_packed() -> Layout {
    let r = RADIUS;
    corners()
        .iter()
        .flat_map(|&(cx, cy, sx, sy)| {
            [(r, r), (3.0 * r, r), (r, 3.0 * r)].map(|(u, v)| (cx + sx * u, cy + sy * v))
        })
        .collect()
}

/// Three robots shoulder to shoulder, 1 m apart, around `(x, y)`, the corner
/// of the huddle nearest the corner of S (inward directions `sx`, `sy`).
fn huddle(x: f64, y: f64, sx: f64, sy: f64) -> [(f64, f64); 3] {
    [(x, y), (x + sx * HUDDLE_GAP, y), (x, y + sy * HUDDLE_GAP)]
}

fn corners_huddled() -> Layout {
    corners()
        .iter()
        .flat_map(|&(cx, cy, sx, sy)| huddle(cx + sx * RADIUS, cy + sy * RADIUS, sx, sy))
        .collect()
}

/// The same huddles at the corners of the middle square, (25 | 75, 25 | 75).
fn inner_huddled() -> Layout {
    corners()
        .iter()
        .flat_map(|&(cx, cy, sx, sy)| huddle(cx + sx * SIDE / 4.0, cy + sy * SIDE / 4.0, sx, sy))
        .collect()
}

/// Four huddles side by side across the tracks: x = 12.5, 37.5, 62.5, 87.5; y = 50.
fn huddle_row() -> Layout {
    (0..4)
        .flat_map(|i| huddle(SIDE / 8.0 + SIDE / 4.0 * i as f64, SIDE / 2.0, 1.0, 1.0))
        .collect()
}

fn grid_4x3() -> Layout {
    (0..3)
        .flat_map(|j| {
            (0..4).map(move |i| {
                (
                    SIDE / 8.0 + SIDE / 4.0 * i as f64,
                    SIDE / 6.0 + SIDE / 3.0 * j as f64,
                )
            })
        })
        .collect()
}

fn ring(radius: f64) -> Layout {
    (0..12)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 12.0;
            (SIDE / 2.0 + radius * a.cos(), SIDE / 2.0 + radius * a.sin())
        })
        .collect()
}

/// One table cell: P_S^k, its layout, and a note (the ring's radius).
struct Entry {
    p: f64,
    layout: Layout,
    note: String,
}

struct Row {
    name: &'static str,
    entries: Vec<Entry>,
}

/// The measures of the columns: isotropic, then the priors.
fn measures() -> Vec<Option<f64>> {
    std::iter::once(None)
        .chain(SPREADS.iter().map(|&s| Some(s)))
        .collect()
}

fn fixed(name: &'static str, k: u32, layout: Layout) -> Row {
    let entries = measures()
        .into_iter()
        .map(|m| Entry {
            p: p_track(k, m, &layout),
            layout: layout.clone(),
            note: String::new(),
        })
        .collect();
    Row { name, entries }
}

fn best_ring(k: u32) -> Row {
    let entries = measures()
        .into_iter()
        .map(|m| {
            let (radius, p) = RING_RADII
                .map(|i| 2.0 * i as f64)
                .map(|radius| (radius, p_track(k, m, &ring(radius))))
                .fold((0.0, f64::NEG_INFINITY), |best, x| {
                    if x.1 > best.1 {
                        x
                    } else {
                        best
                    }
                });
            Entry {
                p,
                layout: ring(radius),
                note: format!(" @{radius:.0}"),
            }
        })
        .collect();
    Row {
        name: "ring (best radius, m)",
        entries,
    }
}

fn placed(name: &'static str, k: u32, start: &[(f64, f64)]) -> Row {
    let entries = measures()
        .into_iter()
        .map(|m| {
            let s = scenario(PLACE_CELL, k, m, start);
            let report = place(&s, &mut LocalPlanner::new(CpuBackend::new()), PLACE_ROUNDS)
                .expect("placement");
            if report.rounds == PLACE_ROUNDS {
                eprintln!(
                    "warning: {name}, k = {k}, {m:?}: placement used all {PLACE_ROUNDS} rounds"
                );
            }
            let layout: Layout = report
                .positions
                .iter()
                .map(|p| (p.x as f64, p.y as f64))
                .collect();
            Entry {
                p: p_track(k, m, &layout),
                layout,
                note: String::new(),
            }
        })
        .collect();
    Row { name, entries }
}

fn print_table(k: u32, rows: &[Row]) {
    let mut header = format!("| k = {k} | isotropic |");
    for s in SPREADS {
        write!(header, " 90° ± {s:.0}° |").unwrap();
    }
    header += " area coverage |";
    println!("{header}");
    println!("|---|---:|{}---:|", "---:|".repeat(SPREADS.len()));
    for row in rows {
        let mut line = format!("| {} |", row.name);
        for e in &row.entries {
            write!(line, " {:.3}{} |", e.p, e.note).unwrap();
        }
        let mut areas: Vec<f64> = Vec::new();
        for (i, e) in row.entries.iter().enumerate() {
            // Fixed layouts repeat across the columns: measure them once.
            let same = (0..i).find(|&j| row.entries[j].layout == e.layout);
            areas.push(same.map_or_else(|| area(&e.layout), |j| areas[j]));
        }
        let (lo, hi) = areas
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &a| {
                (lo.min(a), hi.max(a))
            });
        if hi - lo < 5e-4 {
            write!(line, " {lo:.3} |").unwrap();
        } else {
            write!(line, " {lo:.3}–{hi:.3} |").unwrap();
        }
        println!("{line}");
    }
    println!();
}

fn main() {
    let started = Instant::now();
    println!(
        "P_S^k of 12 sensors (r = {RADIUS} m) in a {SIDE} m square, {N_THETA} × {N_RHO} lines; \
         columns: isotropic measure, then heading priors (direction ± half-width).\n"
    );
    for k in 1..=3 {
        let rows = [
            fixed("corners, packed", k, corners_packed()),
            fixed("huddles in the corners", k, corners_huddled()),
            fixed("huddles at 25 and 75 m", k, inner_huddled()),
            fixed("huddles in a row", k, huddle_row()),
            fixed("grid 4 × 3", k, grid_4x3()),
            best_ring(k),
            placed("place from grid", k, &grid_4x3()),
            placed("place from corners", k, &corners_packed()),
        ];
        print_table(k, &rows);
    }
    eprintln!("({:.1} s)", started.elapsed().as_secs_f64());
}
