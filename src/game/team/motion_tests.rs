//! The sensors' motion on `open_field` (UGVs 0–2 at 2 m/s, UAV 3 at 5 m/s,
//! 2 m cells): the speed along a route, the odometer, and the look-ahead
//! letting every pair through.

use super::lookahead::Avoidance;
use super::Team;
use crate::grid::CellGrid;
use crate::world::Scenario;
use glam::Vec2;

const DT: f64 = 0.5;
const MIN_SEPARATION: f32 = 1.0;

fn field() -> Scenario {
    let text = include_str!("../../../scenarios/open_field.toml");
    Scenario::from_toml_str(text, "open_field").unwrap()
}

/// One step of the game's motion rule for every sensor: the control along
/// its route, the look-ahead, the move, and detours for those held.
fn step(team: &mut Team, scenario: &Scenario, grid: &CellGrid) -> Vec<Avoidance> {
    let controls: Vec<Vec2> = (0..team.len())
        .map(|j| team.velocity(j, 1.0, DT, &scenario.world))
        .collect();
    let avoid = team.look_ahead(&controls, DT, MIN_SEPARATION, &scenario.world);
    team.advance(&controls, &avoid, DT);
    for j in 0..team.len() {
        team.detour_if_held(j, grid, MIN_SEPARATION);
    }
    avoid
}

/// Steps until every listed sensor's route is done; `None` past `limit`.
fn steps_to_finish(
    team: &mut Team,
    scenario: &Scenario,
    grid: &CellGrid,
    sensors: &[usize],
    limit: usize,
) -> Option<usize> {
    (1..=limit).find(|_| {
        step(team, scenario, grid);
        sensors.iter().all(|&j| team.sensor(j).route().is_empty())
    })
}

/// Cell centres from `a` along `direction` (a unit step of the grid), `n` cells.
fn straight(a: Vec2, direction: Vec2, n: usize) -> Vec<Vec2> {
    (1..=n).map(|i| a + direction * (2.0 * i as f32)).collect()
}

#[test]
fn a_straight_route_of_n_cells_takes_n_h_over_v() {
    let scenario = field();
    let grid = CellGrid::new(&scenario);
    let start = Vec2::new(11.0, 11.0);
    for n in [1, 5, 20] {
        let mut team = Team::new(
            &scenario,
            &[
                start,
                Vec2::new(91.0, 11.0),
                Vec2::new(11.0, 91.0),
                Vec2::new(51.0, 51.0),
            ],
        );
        team.set_route(0, straight(start, Vec2::X, n));
        let steps = steps_to_finish(&mut team, &scenario, &grid, &[0], 1000).unwrap();
        // n·h / v seconds, to a step: 2 m cells at 2 m/s and 0.5 s steps.
        let expected = (n as f64 * 2.0 / 2.0 / DT).ceil() as usize;
        assert_eq!(steps, expected, "{n} cells");
        let travelled = team.sensor(0).distance();
        assert!(
            (travelled - 2.0 * n as f64).abs() < 1e-4,
            "odometer {travelled}"
        );
    }
}

#[test]
fn a_step_that_turns_carries_on_and_the_odometer_counts_the_route() {
    let scenario = field();
    let grid = CellGrid::new(&scenario);
    let start = Vec2::new(11.0, 11.0);
    let mut team = Team::new(
        &scenario,
        &[
            start,
            Vec2::new(91.0, 11.0),
            Vec2::new(11.0, 91.0),
            Vec2::new(51.0, 51.0),
        ],
    );
    // Diagonal, then along x, then along y: 3·2√2 + 4·2 + 4·2 m.
    let mut route = straight(start, Vec2::ONE, 3);
    route.extend(straight(*route.last().unwrap(), Vec2::X, 4));
    route.extend(straight(*route.last().unwrap(), Vec2::Y, 4));
    let length = 6.0 * 2f64.sqrt() + 16.0;
    team.set_route(0, route);
    let steps = steps_to_finish(&mut team, &scenario, &grid, &[0], 1000).unwrap();
    assert_eq!(steps, (length / 2.0 / DT).ceil() as usize);
    assert!((team.sensor(0).distance() - length).abs() < 1e-3);
}

#[test]
fn a_head_on_pair_of_ugvs_both_get_through() {
    let scenario = field();
    let grid = CellGrid::new(&scenario);
    let (a, b) = (Vec2::new(11.0, 21.0), Vec2::new(31.0, 21.0));
    let mut team = Team::new(
        &scenario,
        &[a, b, Vec2::new(11.0, 91.0), Vec2::new(51.0, 51.0)],
    );
    team.set_route(0, straight(a, Vec2::X, 10));
    team.set_route(1, straight(b, -Vec2::X, 10));
    // 10 cells at full speed is 20 steps; the side-steps cost a few more.
    let steps = steps_to_finish(&mut team, &scenario, &grid, &[0, 1], 60)
        .expect("both reach the other's start");
    assert!(steps >= 20);
    assert!(team.sensor(0).position().distance(b) < 1e-3);
    assert!(team.sensor(1).position().distance(a) < 1e-3);
}

#[test]
fn a_ugv_passes_under_a_uav_and_into_a_standing_ugv_by_a_side_step() {
    let scenario = field();
    let grid = CellGrid::new(&scenario);
    let a = Vec2::new(11.0, 21.0);
    // The UAV hovers on the route, and UGV 1 stands on it further on.
    let (uav, standing) = (Vec2::new(17.0, 21.0), Vec2::new(25.0, 21.0));
    let mut team = Team::new(&scenario, &[a, standing, Vec2::new(11.0, 91.0), uav]);
    team.set_route(0, straight(a, Vec2::X, 10));
    let mut yields = Vec::new();
    let mut detoured = false;
    for _ in 0..60 {
        let avoid = step(&mut team, &scenario, &grid);
        let route = team.sensor(0).route();
        detoured |= !route.is_empty() && !route.contains(&standing);
        yields.push((team.sensor(0).position(), avoid[0], avoid[1], avoid[3]));
        if team.sensor(0).route().is_empty() {
            break;
        }
    }
    assert!(team.sensor(0).route().is_empty(), "UGV 0 got through");
    assert_eq!(
        team.sensor(1).position(),
        standing,
        "the standing UGV never moved"
    );
    assert_eq!(team.sensor(3).position(), uav, "the UAV never moved");
    for (p, ugv, other, above) in &yields {
        assert_eq!((*other, *above), (Avoidance::Clear, Avoidance::Clear));
        if p.x < 15.0 {
            assert_eq!(*ugv, Avoidance::Clear, "no yield to the UAV overhead");
        }
    }
    assert!(
        yields
            .iter()
            .any(|y| matches!(y.1, Avoidance::SideStep(..))),
        "the mover side-stepped round the standing UGV"
    );
    // The standing UGV is on a route point: after 4 yields in a row the
    // mover detours, dropping the points next to it.
    assert!(detoured, "the mover detoured round the standing UGV's cell");
}

#[test]
fn homing_heads_for_measured_positions_never_the_true_one() {
    use crate::game::sensor::Task;
    use crate::game::target::{TargetMode, TargetState};
    use crate::game::targets::TargetAgent;
    use crate::hybrid::Execution;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    let scenario = field();
    let pursuer = Vec2::new(11.0, 21.0);
    let mut team = Team::new(
        &scenario,
        &[
            pursuer,
            Vec2::new(91.0, 11.0),
            Vec2::new(11.0, 91.0),
            Vec2::new(51.0, 51.0),
        ],
    );
    team.assign(0, Task::Pursue { target: 0 }, f64::INFINITY, [], []);
    let truth = pursuer + Vec2::new(4.0, 1.0);
    let target = TargetAgent {
        id: 0,
        run: Execution::new(
            TargetMode::Active,
            TargetState {
                position: truth,
                velocity: Vec2::X,
                heading0: Vec2::X,
                entry_time: 0.0,
                next_turn: f64::INFINITY,
            },
            0.0,
        ),
        trail: Vec::new(),
        captured_by: None,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut homed = Vec::new();
    for _ in 0..3 {
        let mut same = rng.clone();
        team.home_in(0, std::slice::from_ref(&target), 2.0, &mut rng);
        let measured = super::motion::measure(truth, 2.0, &mut same);
        assert_eq!(team.sensor(0).route(), &[measured]);
        assert_ne!(measured, truth);
        homed.push(measured);
    }
    assert!(
        homed[0] != homed[1] && homed[1] != homed[2],
        "a new measurement each step"
    );
    // Without noise the measurement is the truth.
    team.home_in(0, std::slice::from_ref(&target), 0.0, &mut rng);
    assert_eq!(team.sensor(0).route(), &[truth]);
}
