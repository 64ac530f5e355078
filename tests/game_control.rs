//! The game under outside control (`game::control`), in process: AUTO for
//! every sensor is `sim`'s game, STAY, MOVE and GOTO move a sensor as
//! documented, a refused set of actions changes nothing, the window's shape
//! and free channel.

use glam::Vec2;
use marcopolo::fields::cpu::CpuBackend;
use marcopolo::game::control::observation::{ObservationOptions, CHANNELS};
use marcopolo::game::control::{Action, ControlError, Direction};
use marcopolo::game::{Game, Interval};
use marcopolo::world::Scenario;

fn scenario(name: &str) -> Scenario {
    let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scenario::load(std::path::Path::new(&path)).unwrap()
}

fn position(game: &Game<'_>, j: usize) -> Vec2 {
    game.sensors()[j].position
}

#[test]
fn every_sensor_on_auto_plays_the_game_sim_plays() {
    let s = scenario("figure2");
    let all: Vec<usize> = (0..s.world.sensors.len()).collect();
    let mut plain_trace = Vec::new();
    let mut backend = CpuBackend::new();
    let plain = Game::new(&s, &mut backend, 2, Some(&mut plain_trace)).unwrap();
    let (expected, _) = plain.run().unwrap();
    let mut trace = Vec::new();
    let mut backend = CpuBackend::new();
    let mut game = Game::new(&s, &mut backend, 2, Some(&mut trace)).unwrap();
    game.take_control(&all, false).unwrap();
    let auto: Vec<(usize, Action)> = all.iter().map(|&j| (j, Action::Auto)).collect();
    let mut steps = 0;
    while !game.is_over() {
        game.set_actions(&auto).unwrap();
        // An odd interval, so the last one is cut by the duration.
        steps += game.advance(7).unwrap().steps;
    }
    let (summary, _) = game.finish().unwrap();
    assert_eq!(summary, expected);
    assert_eq!(steps, expected.steps);
    assert!(trace == plain_trace, "the traces differ");
}

/// Open field, every sensor held by the client and on STAY but `moving`.
fn held(s: &Scenario, moving: usize, action: Action, steps: u64) -> (Vec<Vec2>, Interval) {
    let mut backend = CpuBackend::new();
    let mut game = Game::new(s, &mut backend, 1, None).unwrap();
    let all: Vec<usize> = (0..s.world.sensors.len()).collect();
    game.take_control(&all, true).unwrap();
    let actions: Vec<(usize, Action)> = all
        .iter()
        .map(|&j| (j, if j == moving { action } else { Action::Stay }))
        .collect();
    game.set_actions(&actions).unwrap();
    let mut path = vec![position(&game, moving)];
    let mut last = None;
    for _ in 0..steps {
        last = Some(game.advance(1).unwrap());
        path.push(position(&game, moving));
    }
    (path, last.unwrap())
}

#[test]
fn stay_holds_a_sensor_in_place() {
    let s = scenario("open_field");
    let (path, last) = held(&s, 0, Action::Stay, 30);
    assert!(path.iter().all(|&p| p == path[0]), "{path:?}");
    assert_eq!(last.moved, vec![0.0; 4]);
}

#[test]
fn move_goes_dt_speed_per_step_and_holds_at_the_area_edge() {
    let s = scenario("open_field");
    let (dt, speed) = (s.game.dt as f32, s.world.sensors[0].speed);
    let (path, _) = held(&s, 0, Action::Move(Direction::East), 10);
    for w in path.windows(2) {
        let step = w[1] - w[0];
        assert!(
            (step - Vec2::new(dt * speed, 0.0)).length() < 1e-4,
            "{step:?}"
        );
    }
    let (path, _) = held(&s, 0, Action::Move(Direction::SouthWest), 40);
    let end = *path.last().unwrap();
    let world = &s.world;
    let kind = s.world.sensors[0].kind;
    assert!(world.is_free(kind, end, 0.0));
    // It stopped where the next step would leave the area, not before.
    let next = end + Direction::SouthWest.unit() * dt * speed;
    assert!(
        !world.is_free(kind, next, 0.0),
        "held at {end:?} with {next:?} free"
    );
    assert_eq!(path[path.len() - 1], path[path.len() - 2]);
}

#[test]
fn goto_follows_an_a_star_route_around_the_obstacle() {
    let s = scenario("open_field");
    // From (10, 10) to the far side of the 40–60 m obstacle: the straight
    // line crosses it.
    let goal = Vec2::new(71.0, 71.0);
    let (path, _) = held(&s, 0, Action::Goto(goal), 400);
    let end = *path.last().unwrap();
    let grid = marcopolo::grid::CellGrid::new(&s);
    let cell = grid.shape.cell_at(goal).unwrap();
    assert!(
        end.distance(grid.shape.centre_of(cell)) < 1e-3,
        "ended at {end:?}"
    );
    let kind = s.world.sensors[0].kind;
    assert!(path.iter().all(|&p| s.world.is_free(kind, p, 0.0)));
}

#[test]
fn a_refused_set_of_actions_changes_nothing() {
    let s = scenario("open_field");
    let play = |bad: Option<&[(usize, Action)]>| {
        let mut backend = CpuBackend::new();
        let mut game = Game::new(&s, &mut backend, 4, None).unwrap();
        game.take_control(&[0, 2], false).unwrap();
        let good = [(0, Action::Move(Direction::North)), (2, Action::Stay)];
        game.set_actions(&good).unwrap();
        game.advance(3).unwrap();
        let refused = bad.map(|b| game.set_actions(b).unwrap_err());
        game.set_actions(&[(2, Action::Goto(Vec2::new(30.0, 70.0))), (0, Action::Auto)])
            .unwrap();
        let interval = game.advance(20).unwrap();
        let seen = game.observe(&[0, 1, 2, 3], &ObservationOptions::default());
        (refused, interval, seen)
    };
    let (_, interval, seen) = play(None);
    let goto = |x: f32, y: f32| Action::Goto(Vec2::new(x, y));
    let cases: Vec<(Vec<(usize, Action)>, &str)> = vec![
        (
            vec![(0, Action::Stay), (9, Action::Stay)],
            "actions[1].sensor",
        ),
        (
            vec![(0, Action::Stay), (1, Action::Stay)],
            "actions[1].sensor",
        ),
        (
            vec![(0, Action::Stay), (0, Action::Stay)],
            "actions[1].sensor",
        ),
        (vec![(0, Action::Stay)], "actions"),
        (
            vec![(0, Action::Stay), (2, goto(f32::NAN, 3.0))],
            "actions[1].goto.x",
        ),
        (
            vec![(2, goto(3.0, f32::INFINITY)), (0, Action::Stay)],
            "actions[0].goto.y",
        ),
        (
            vec![(0, Action::Stay), (2, goto(50.0, 50.0))],
            "actions[1].goto",
        ),
        (
            vec![(0, goto(-5.0, 50.0)), (2, Action::Stay)],
            "actions[0].goto",
        ),
    ];
    for (bad, field) in cases {
        let (refused, i, o) = play(Some(&bad));
        let refused: ControlError = refused.unwrap();
        assert_eq!(refused.field(), field, "{refused}");
        assert!(refused.to_string().starts_with(field), "{refused}");
        assert_eq!((i, o), (interval.clone(), seen.clone()), "after {bad:?}");
    }
}

#[test]
fn the_window_is_w_by_w_by_channels_and_its_free_channel_is_the_grid() {
    let s = scenario("open_field");
    let grid = marcopolo::grid::CellGrid::new(&s);
    let mut backend = CpuBackend::new();
    let mut game = Game::new(&s, &mut backend, 1, None).unwrap();
    game.advance(1).unwrap();
    for w in [1usize, 4, 9] {
        let seen = game.observe(&[0, 3], &ObservationOptions { window: w });
        for o in &seen.sensors {
            assert_eq!(o.window.len(), w * w * CHANNELS.len());
            let shape = &grid.shape;
            let ix = ((o.position.x - shape.origin.x) / shape.cell).floor() as i64;
            let iy = ((o.position.y - shape.origin.y) / shape.cell).floor() as i64;
            let free = grid.free_mask(o.kind);
            for row in 0..w {
                for col in 0..w {
                    let (x, y) = (
                        ix - (w / 2) as i64 + col as i64,
                        iy - (w / 2) as i64 + row as i64,
                    );
                    let inside = x >= 0 && y >= 0 && x < shape.nx as i64 && y < shape.ny as i64;
                    let expected = if inside {
                        free[y as usize * shape.nx + x as usize] as f32
                    } else {
                        0.0
                    };
                    assert_eq!(o.window[row * w + col], expected, "W {w} ({row}, {col})");
                }
            }
        }
        assert!(seen.p_track_k >= 0.0 && seen.area_coverage > 0.0);
    }
}
