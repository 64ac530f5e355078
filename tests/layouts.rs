//! Which layout of 12 sensors (r = 8 m) in a 100 m square maximises P_S^k:
//! the rankings `examples/layouts.rs` prints, pinned with margins well above
//! the line-space discretisation, plus two closed forms (Cauchy–Crofton with
//! inclusion–exclusion; one disc under a heading prior).
//!
//! The paper (§II) says sensors grouped in the corners are best. Under SPEC
//! §4's isotropic measure, discs packed side by side in the corners are the
//! worst layout here at k = 3; what wins there is huddling three discs on
//! nearly one spot, and the corners only help by keeping the huddles apart.

mod common;
use common::*;
use std::f64::consts::PI;

const SIDE: f64 = 100.0;
const R: f64 = 8.0;
/// Line space for the rankings: coarse enough for opt-level 2, fine enough
/// that every margin below is several times the change from 360 × 1024.
const RANKING_LINES: (u32, u32) = (180, 512);

type Layout = Vec<(f64, f64)>;

fn text(
    cell: f64,
    k: u32,
    lines: (u32, u32),
    spread: Option<f64>,
    layout: &[(f64, f64)],
) -> String {
    let mut coverage = format!("k = {k}\nn_theta = {}\nn_rho = {}\n", lines.0, lines.1);
    if let Some(s) = spread {
        coverage += &format!("heading_prior = {{ direction_deg = 90.0, spread_deg = {s} }}\n");
    }
    let sensors: String = layout
        .iter()
        .map(|&(x, y)| sensor("ugv", x, y, R))
        .collect();
    square(SIDE, cell, &coverage, &sensors)
}

/// (P_S^k, area coverage) by the CPU backend.
fn evaluate(
    cell: f64,
    k: u32,
    lines: (u32, u32),
    spread: Option<f64>,
    layout: &[(f64, f64)],
) -> (f64, f64) {
    let f = cpu_fields(&scenario(&text(cell, k, lines, spread, layout))).2;
    (f.p_track_k, f.area_coverage)
}

/// P_S^k at the ranking resolution, on a coarse cell grid (P_S^k does not
/// depend on it: see `p_track_does_not_depend_on_the_cell_grid`).
fn p(k: u32, spread: Option<f64>, layout: &[(f64, f64)]) -> f64 {
    evaluate(25.0, k, RANKING_LINES, spread, layout).0
}

/// Corners of S with their inward directions.
const CORNERS: [(f64, f64, f64, f64); 4] = [
    (0.0, 0.0, 1.0, 1.0),
    (SIDE, 0.0, -1.0, 1.0),
    (SIDE, SIDE, -1.0, -1.0),
    (0.0, SIDE, 1.0, -1.0),
];

/// Per corner: discs at (r, r), (3r, r), (r, 3r) from it, touching the walls
/// and each other without overlapping.
fn corners_packed() -> Layout {
    CORNERS
        .iter()
        .flat_map(|&(cx, cy, sx, sy)| {
            [(R, R), (3.0 * R, R), (R, 3.0 * R)].map(|(u, v)| (cx + sx * u, cy + sy * v))
        })
        .collect()
}

/// Per corner: three robots `gap` apart, the first at (inset, inset) from it.
fn huddles(inset: f64, gap: f64) -> Layout {
    CORNERS
        .iter()
        .flat_map(|&(cx, cy, sx, sy)| {
            let (x, y) = (cx + sx * inset, cy + sy * inset);
            [(x, y), (x + sx * gap, y), (x, y + sy * gap)]
        })
        .collect()
}

/// The same huddles side by side across the tracks, at y = 50.
fn huddle_row() -> Layout {
    (0..4)
        .flat_map(|i| {
            let x = 12.5 + 25.0 * i as f64;
            [(x, 50.0), (x + 1.0, 50.0), (x, 51.0)]
        })
        .collect()
}

fn grid_4x3() -> Layout {
    (0..3)
        .flat_map(|j| {
            (0..4).map(move |i| (12.5 + 25.0 * i as f64, SIDE / 6.0 + SIDE / 3.0 * j as f64))
        })
        .collect()
}

fn ring(radius: f64) -> Layout {
    (0..12)
        .map(|i| {
            let a = 2.0 * PI * i as f64 / 12.0;
            (50.0 + radius * a.cos(), 50.0 + radius * a.sin())
        })
        .collect()
}

/// The best ring over radii 10, 12, …, 42 m: (P_S^k, radius).
fn best_ring(k: u32, spread: Option<f64>) -> (f64, f64) {
    (5..=21)
        .map(|i| {
            let radius = 2.0 * i as f64;
            (p(k, spread, &ring(radius)), radius)
        })
        .fold(
            (f64::NEG_INFINITY, 0.0),
            |a, b| if b.0 > a.0 { b } else { a },
        )
}

fn assert_above(a: (&str, f64), b: (&str, f64), margin: f64) {
    assert!(
        a.1 > b.1 + margin,
        "expected {} ({:.4}) above {} ({:.4}) by more than {margin}",
        a.0,
        a.1,
        b.0,
        b.1
    );
}

#[test]
fn isotropic_k3_ring_beats_grid_and_packed_corners() {
    let ring = p(3, None, &ring(20.0));
    let grid = p(3, None, &grid_4x3());
    let corners = p(3, None, &corners_packed());
    assert_above(("ring R = 20", ring), ("grid", grid), 0.1);
    assert_above(("ring R = 20", ring), ("packed corners", corners), 0.1);
    // Side by side, the corner discs are met together by fewer lines than
    // even the grid's rows and columns.
    assert_above(("grid", grid), ("packed corners", corners), 0.01);
}

#[test]
fn isotropic_k3_huddled_corners_beat_every_ring() {
    let huddled = p(3, None, &huddles(R, 1.0));
    let (ring, radius) = best_ring(3, None);
    assert_above(
        ("corner huddles", huddled),
        (&format!("best ring (R = {radius})"), ring),
        0.04,
    );
}

#[test]
fn grouping_matters_much_more_than_the_corner_position() {
    let corners = p(3, None, &huddles(R, 1.0));
    let inner = p(3, None, &huddles(SIDE / 4.0, 1.0));
    let packed = p(3, None, &corners_packed());
    // Farther apart, the groups share fewer lines, so the corners do help...
    assert_above(("corner huddles", corners), ("inner huddles", inner), 0.01);
    // ...but grouping the discs is what counts.
    assert!(
        corners - inner < 0.2 * (corners - packed),
        "huddles {corners:.4}, inner huddles {inner:.4}, packed {packed:.4}"
    );
}

#[test]
fn isotropic_k1_spread_wins_and_packed_corners_beat_grid_and_ring() {
    let packed = p(1, None, &corners_packed());
    let grid = p(1, None, &grid_4x3());
    let (ring, radius) = best_ring(1, None);
    let huddled = p(1, None, &huddles(R, 1.0));
    assert_above(("packed corners", packed), ("grid", grid), 0.015);
    assert_above(
        ("grid", grid),
        (&format!("best ring (R = {radius})"), ring),
        0.015,
    );
    // With k = 1 a huddle wastes two sensors.
    assert_above(("grid", grid), ("corner huddles", huddled), 0.2);
}

#[test]
fn isotropic_k2_ring_beats_the_fixed_layouts() {
    let ring = p(2, None, &ring(36.0));
    for (name, layout) in [
        ("packed corners", corners_packed()),
        ("corner huddles", huddles(R, 1.0)),
        ("grid", grid_4x3()),
    ] {
        assert_above(("ring R = 36", ring), (name, p(2, None, &layout)), 0.05);
    }
}

#[test]
fn narrow_prior_k3_favours_layouts_spread_across_the_tracks() {
    let prior = Some(10.0);
    let grid = p(3, prior, &grid_4x3());
    let packed = p(3, prior, &corners_packed());
    let huddled = p(3, prior, &huddles(R, 1.0));
    let (ring, radius) = best_ring(3, prior);
    // The grid's columns of three catch near-vertical tracks: more than
    // twice its isotropic value, and well above the packed corners.
    assert_above(
        ("grid, prior", grid),
        ("2 × grid, isotropic", 2.0 * p(3, None, &grid_4x3())),
        0.0,
    );
    assert_above(("grid", grid), ("packed corners", packed), 0.05);
    // The corner huddles line up in pairs along the tracks: their lead over
    // the ring (0.08 isotropic) is gone.
    assert_above(
        (&format!("best ring (R = {radius})"), ring),
        ("corner huddles", huddled),
        0.01,
    );
}

#[test]
fn the_prior_decides_where_the_huddles_go() {
    let (corners, row) = (huddles(R, 1.0), huddle_row());
    // Isotropic: as far apart as possible.
    assert_above(
        ("corner huddles", p(3, None, &corners)),
        ("huddles in a row", p(3, None, &row)),
        0.015,
    );
    // Tracks heading north: side by side across them, none behind another.
    let prior = Some(10.0);
    assert_above(
        ("huddles in a row", p(3, prior, &row)),
        ("corner huddles", p(3, prior, &corners)),
        0.1,
    );
}

/// Three coincident discs in each corner: every line meeting a disc has depth
/// ≥ 3, so by Cauchy–Crofton and inclusion–exclusion P_S^3 = (4·2πr − 4·m(d)
/// − 2·m(d√2)) / L, with d = 100 − 2r the side of the corners' square and m(d)
/// SPEC §4's measure of lines meeting two discs d apart (no line meets three).
#[test]
fn stacked_corners_match_inclusion_exclusion() {
    let stacked = huddles(R, 0.0);
    let got = evaluate(25.0, 3, (360, 1024), None, &stacked).0;
    let pair =
        |d: f64| 2.0 * (d * d - 4.0 * R * R).sqrt() + 4.0 * R * (2.0 * R / d).asin() - 2.0 * d;
    let d = SIDE - 2.0 * R;
    let expected =
        (4.0 * 2.0 * PI * R - 4.0 * pair(d) - 2.0 * pair(d * 2f64.sqrt())) / (4.0 * SIDE);
    assert!(
        (got - expected).abs() / expected < 0.002,
        "got {got}, expected {expected}"
    );
}

/// One disc, tracks within α of north: lines with normals within α of the x
/// axis. Per normal angle θ the disc meets 2r of offsets and S meets
/// s(|cos θ| + |sin θ|), so P_S^1 = 4rα / (s·2(sin α + 1 − cos α)).
#[test]
fn one_disc_under_a_heading_prior_matches_the_closed_form() {
    for (spread, x, y) in [
        (10.0f64, 31.7, 58.2),
        (30.0, 63.0, 27.5),
        (60.0, 45.0, 70.0),
    ] {
        let a = spread.to_radians();
        let expected = 2.0 * R * a / (SIDE * (a.sin() + 1.0 - a.cos()));
        let got = evaluate(25.0, 1, (360, 1024), Some(spread), &[(x, y)]).0;
        assert!(
            (got - expected).abs() / expected < 0.002,
            "spread {spread}°: got {got}, expected {expected}"
        );
    }
}

/// The example evaluates P_S^k on a coarse grid and area coverage on a fine one.
#[test]
fn p_track_does_not_depend_on_the_cell_grid() {
    for layout in [grid_4x3(), huddles(R, 1.0), ring(30.0)] {
        let fine = evaluate(1.0, 3, RANKING_LINES, Some(30.0), &layout);
        let coarse = evaluate(25.0, 3, RANKING_LINES, Some(30.0), &layout);
        assert_eq!(fine.0.to_bits(), coarse.0.to_bits());
        // Area coverage does depend on it; 12 disjoint discs cover 12πr²/s².
        let disjoint = 12.0 * PI * R * R / (SIDE * SIDE);
        if layout == grid_4x3() {
            assert!((fine.1 - disjoint).abs() < 0.01, "{}", fine.1);
        }
    }
}

/// A half-width of 90° accepts every line: the prior is the isotropic measure.
#[test]
fn a_90_degree_spread_is_the_isotropic_measure() {
    let layout = corners_packed();
    assert_eq!(
        p(2, Some(90.0), &layout).to_bits(),
        p(2, None, &layout).to_bits()
    );
}

/// Placement's local optimum from the even grid (2 m cells, 120 × 256 lines
/// to keep it quick), scored at the ranking resolution.
fn placed_from_grid(k: u32, spread: Option<f64>) -> f64 {
    let s = scenario(&text(2.0, k, (120, 256), spread, &grid_4x3()));
    let mut backend = marcopolo::fields::cpu::CpuBackend::new();
    let report = marcopolo::plan::placement::place(
        &s,
        &mut marcopolo::plan::LocalPlanner::new(&mut backend),
        40,
    )
    .unwrap();
    let layout: Layout = report
        .positions
        .iter()
        .map(|p| (p.x as f64, p.y as f64))
        .collect();
    p(k, spread, &layout)
}

#[test]
fn placement_beats_the_fixed_spread_layouts_at_k3() {
    let grid = p(3, None, &grid_4x3());
    let (ring, _) = best_ring(3, None);
    let placed = placed_from_grid(3, None);
    // Isotropic: 0.386 against 0.171 (grid) and 0.356 (best ring) at 360 × 1024.
    assert_above(("place from grid", placed), ("grid", grid), 0.15);
    assert_above(("place from grid", placed), ("best ring", ring), 0.0);
    // North-south tracks (±10°): placement builds columns along them.
    let placed = placed_from_grid(3, Some(10.0));
    let (ring, _) = best_ring(3, Some(10.0));
    let huddled = p(3, Some(10.0), &huddles(8.0, 1.0));
    assert_above(
        ("place from grid, ±10°", placed),
        ("best ring, ±10°", ring),
        0.08,
    );
    assert_above(
        ("place from grid, ±10°", placed),
        ("corner huddles, ±10°", huddled),
        0.1,
    );
}
