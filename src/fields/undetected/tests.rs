//! The map's books and its motion on the bundled scenes.

use super::cpu::step;
use super::*;
use crate::grid::CellGrid;
use crate::world::Scenario;

fn scene(name: &str, text: &str, extra: &str) -> (Scenario, CellGrid) {
    let s = Scenario::from_toml_str(&format!("{text}\n{extra}"), name).unwrap();
    let grid = CellGrid::new(&s);
    (s, grid)
}

fn figure2() -> (Scenario, CellGrid) {
    scene(
        "figure2",
        include_str!("../../../scenarios/figure2.toml"),
        "",
    )
}

#[test]
fn expected_arrivals_of_the_finite_process() {
    // One target: P(its arrival ≤ t) = 1 − e^{−t/m}.
    for t in [1.0, 30.0, 200.0] {
        let want = 1.0 - (-t / 60.0f64).exp();
        assert!((expected_arrivals(t, 1, 60.0) - want).abs() < 1e-12);
    }
    // Many: the rate t/m while few have come, all n in the end.
    assert!((expected_arrivals(6.0, 50, 60.0) - 0.1).abs() < 1e-3);
    assert!((expected_arrivals(1e5, 12, 60.0) - 12.0).abs() < 1e-9);
    assert_eq!(expected_arrivals(0.0, 12, 60.0), 0.0);
}

#[test]
fn with_no_sensor_the_mass_is_arrivals_less_exits() {
    let (s, grid) = figure2();
    let problem = UndetectedProblem::new(&s, &grid, 2.0);
    assert!(!problem.entry.is_empty());
    let sum: f64 = problem.entry.iter().map(|e| e.2).sum();
    assert!((sum - 1.0).abs() < 1e-12);
    let mut map = UndetectedMap::empty(&problem);
    for _ in 0..300 {
        map = step(&problem, &map, &[]);
        let total = map.total();
        let books = map.arrived - map.exited;
        assert!(
            (total - books).abs() <= 1e-9 * map.arrived.max(1e-300),
            "t = {}: {total} against {books}",
            map.t
        );
        assert_eq!(map.detected, 0.0);
    }
    let due = expected_arrivals(600.0, s.targets.count, s.targets.mean_interarrival);
    assert!((map.arrived - due).abs() < 1e-9 * due);
    assert!(map.exited > 0.0, "targets leave");
}

#[test]
fn a_standing_disc_empties_under_itself_and_thins_what_enters() {
    let (s, grid) = figure2();
    let problem = UndetectedProblem::new(&s, &grid, 2.0);
    let disc = (glam::Vec2::new(100.0, 75.0), 20.0f32);
    let (mut with, mut without) = (
        UndetectedMap::empty(&problem),
        UndetectedMap::empty(&problem),
    );
    for _ in 0..200 {
        with = step(&problem, &with, &[disc]);
        without = step(&problem, &without, &[]);
        let density = with.density();
        for c in (0..grid.shape.len()).filter(|&c| with.covered[c] != 0) {
            assert_eq!(density[c], 0.0, "cell {c} under the disc at t = {}", with.t);
        }
        let books = with.arrived - with.exited - with.detected;
        assert!((with.total() - books).abs() <= 1e-9 * with.arrived.max(1e-300));
    }
    assert!(with.detected > 0.0);
    assert!(with.total() < without.total());
}

#[test]
fn half_a_detection_thins_by_half() {
    let (s, grid) = scene(
        "figure2",
        include_str!("../../../scenarios/figure2.toml"),
        "",
    );
    let mut problem = UndetectedProblem::new(&s, &grid, 2.0);
    let mut map = UndetectedMap::empty(&problem);
    for _ in 0..100 {
        map = step(&problem, &map, &[]);
    }
    // A disc that appears over the mass thins it by 1 − p_detect.
    problem.p_detect = 0.5;
    let disc = (glam::Vec2::new(100.0, 75.0), 40.0f32);
    let moved = step(&problem, &map, &[disc]);
    let unmoved = step(&problem, &map, &[]);
    let (a, b) = (moved.density(), unmoved.density());
    let covered: Vec<usize> = (0..grid.shape.len())
        .filter(|&c| moved.covered[c] != 0)
        .collect();
    let inside_a: f64 = covered.iter().map(|&c| a[c]).sum();
    let inside_b: f64 = covered.iter().map(|&c| b[c]).sum();
    assert!(inside_b > 0.0);
    assert!(
        (inside_a - 0.5 * inside_b).abs() < 1e-9 * inside_b,
        "{inside_a} against {inside_b}"
    );
}
