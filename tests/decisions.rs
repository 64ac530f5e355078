//! The decision layer against SPEC §5–§6, checked by hand-made geometry and
//! brute force: the C-target's parameters, the investigation's best goal,
//! the sweep's legs, the pursuit's exit point, and area coverage.

mod common;
use common::*;
use glam::Vec2;
use marcopolo::fields::ctarget::ConeShape;
use marcopolo::plan::deploy::{investigate, sweep_waypoints, target_time_to, Bid, PlanContext};
use marcopolo::plan::pursuit::exit_point;
use marcopolo::plan::{Goal, GridSearch, SearchOutcome};
use marcopolo::world::SensorKind;

/// Three UGVs and two UAVs in an 80 m square; target 5 was seen by sensors 0
/// and 1 (k = 3), heading north-east from (37, 31).
fn deployment_world(extra_sensors: &str) -> String {
    let sensors = sensor("ugv", 30.0, 15.0, 5.0)
        + &sensor("ugv", 38.0, 30.0, 5.0)
        + &sensor("ugv", 10.0, 40.0, 5.0)
        + &sensor("uav", 70.0, 20.0, 8.0)
        + &sensor("uav", 15.0, 70.0, 8.0)
        + extra_sensors
        + "[[tracks]]\ntarget = 5\ndetections = [{ t = 0.0, position = [31.0, 11.0], sensor = 0 }, \
           { t = 20.0, position = [37.0, 31.0], sensor = 1 }]\n";
    square(80.0, 2.0, "k = 3\nn_theta = 90\nn_rho = 256", &sensors)
}

#[test]
fn cone_parameters_follow_proposition_1() {
    // ε = 0.2, r = 6: a = ε·r = 1.2, β = π·ε/2.
    let text = square(
        100.0,
        2.0,
        "k = 3\nepsilon = 0.2",
        &(sensor("ugv", 50.0, 10.0, 6.0) + &sensor("ugv", 20.0, 20.0, 6.0)),
    );
    let s = scenario(&text);
    let (_, problem, _) = cpu_fields(&s);
    let shape = problem.cone_shape(6.0);
    let (a, beta) = (0.2f32 * 6.0, std::f32::consts::PI * 0.2 / 2.0);
    assert!((shape.half_width - a).abs() < 1e-6, "{}", shape.half_width);
    assert!(
        (shape.half_angle - beta).abs() < 1e-6,
        "{}",
        shape.half_angle
    );
    let d = 1e-3;
    for y in [0.0f32, 5.0, 40.0] {
        let edge = a + y * beta.tan();
        for sign in [-1.0f32, 1.0] {
            assert!(shape.contains(Vec2::new(sign * (edge - d), y)), "y={y}");
            assert!(!shape.contains(Vec2::new(sign * (edge + d), y)), "y={y}");
        }
    }
    assert!(!shape.contains(Vec2::new(0.0, -d)), "behind the apex");
    // Overrides replace both.
    let text = text.replace(
        "epsilon = 0.2",
        "epsilon = 0.2\nctarget_apex_half_width = 2.0\nctarget_half_angle_deg = 18.0",
    );
    let s = scenario(&text);
    let (_, problem, _) = cpu_fields(&s);
    let shape = problem.cone_shape(6.0);
    assert!((shape.half_width - 2.0).abs() < 1e-6);
    assert!((shape.half_angle - 18f32.to_radians()).abs() < 1e-6);
}

/// Brute force over every cell: a single-goal A* over the same reward costs,
/// feasible when its length / speed beats the target, scored by Σ R.
fn brute_force_best(
    ctx: &PlanContext<'_>,
    search: &mut GridSearch,
    j: usize,
    now: f64,
) -> Option<(f32, usize)> {
    let sensor = ctx.world.sensors[j];
    let rewards = ctx.reward_field(j, Some(0), false);
    let start = marcopolo::plan::nearest_free_cell(ctx.grid, sensor.kind, sensor.position)?;
    let cone = ctx.problem.tracks[0];
    let mut best: Option<(f32, usize)> = None;
    for cell in 0..ctx.grid.shape.len() {
        let p_r = ctx.fields.p_r_of(0, j)[cell];
        if p_r.is_nan() || p_r <= ctx.problem.epsilon {
            continue;
        }
        let SearchOutcome::Found(path) = search
            .search(ctx.grid, sensor.kind, start, &Goal::Cell(cell), &rewards)
            .unwrap()
        else {
            continue;
        };
        let due = target_time_to(&cone, ctx.grid.shape.centre_of(cell), now);
        if path.length / sensor.speed < due {
            let r = rewards.path_reward(&path);
            if best.is_none_or(|(b, _)| r > b) {
                best = Some((r, cell));
            }
        }
    }
    best
}

#[test]
fn the_investigation_goal_has_the_greatest_path_reward_of_all_feasible_cells() {
    // A sixth sensor, a UAV, stands inside the cone ahead of the apex.
    let s = scenario(&deployment_world(&sensor("uav", 44.0, 40.0, 8.0)));
    let (grid, problem, fields) = cpu_fields(&s);
    let ctx = PlanContext::for_scenario(&s, &grid, &problem, &fields);
    let mut search = GridSearch::new(grid.shape.len());
    let now = 20.0;
    let d = investigate(&ctx, 5, &[false; 6], now).unwrap();
    assert!(matches!(d.bids[0], Bid::Ineligible(_)) && matches!(d.bids[1], Bid::Ineligible(_)));
    let (chosen, _, best) = d.chosen_path().expect("someone can investigate");
    let mut paths = 0;
    for (j, bid) in d.bids.iter().enumerate().skip(2) {
        let brute = brute_force_best(&ctx, &mut search, j, now);
        match (bid, brute) {
            (Bid::Path { path, reward }, Some((r, _))) => {
                paths += 1;
                // Ties between equally cheap paths may differ in Σ R by rounding.
                assert!(
                    *reward >= r - 1e-4 * r.abs().max(1.0),
                    "sensor {j}: bid {reward} below the brute-force best {r}"
                );
                let rewards = ctx.reward_field(j, Some(0), false);
                assert_eq!(rewards.path_reward(path), *reward, "sensor {j}");
                let goal = *path.cells.last().unwrap();
                assert!(fields.p_r_of(0, j)[goal] > problem.epsilon);
                let due = target_time_to(&problem.tracks[0], grid.shape.centre_of(goal), now);
                assert!(path.length / s.world.sensors[j].speed < due);
                assert!(*reward <= best, "sensor {j} beats the chosen one");
            }
            (Bid::NoFeasibleGoal, None) => {}
            (bid, brute) => panic!("sensor {j}: bid {bid:?} but brute force {brute:?}"),
        }
    }
    assert!(paths >= 2, "too few bids to compare");
    // The sensor in the cone bids at least the R of where it stands.
    let inside = 5;
    let rewards = ctx.reward_field(inside, Some(0), false);
    let here = grid.shape.cell_at(Vec2::new(44.0, 40.0)).unwrap();
    let stay = rewards.step_reward(here, here, 0.0);
    assert!(stay > 0.0);
    match &d.bids[inside] {
        Bid::Path { reward, .. } => assert!(*reward >= stay, "{reward} < {stay}"),
        other => panic!("the sensor in the cone did not bid: {other:?}"),
    }
    assert!(chosen >= 2);
}

#[test]
fn bids_do_not_depend_on_the_thread_count() {
    let s = scenario(&deployment_world(&sensor("uav", 44.0, 40.0, 8.0)));
    let (grid, problem, fields) = cpu_fields(&s);
    let ctx = PlanContext::for_scenario(&s, &grid, &problem, &fields);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| investigate(&ctx, 5, &[false; 6], 20.0).unwrap())
    };
    assert_eq!(run(1), run(3));
}

#[test]
fn sweep_legs_run_across_the_cone_orthogonal_to_its_bisector() {
    let text = deployment_world("").replace(
        "k = 3",
        "k = 3\nctarget_apex_half_width = 4.0\nctarget_half_angle_deg = 35.0",
    );
    let s = scenario(&text);
    let (grid, problem, _) = cpu_fields(&s);
    let cone = problem.tracks[0];
    let shape = problem.cone_shape(5.0);
    let spacing = 1.5;
    let legs = sweep_waypoints(&grid, SensorKind::Ugv, &cone, &shape, 2.0, spacing, 1.0e4);
    assert!(legs.len() >= 6, "{legs:?}");
    let tan = shape.half_angle.tan();
    let frame: Vec<Vec2> = legs.iter().map(|p| cone.to_frame(*p)).collect();
    let mut ys = Vec::new();
    for pair in frame.chunks_exact(2) {
        let (a, b) = (pair[0], pair[1]);
        let leg = b - a;
        // Orthogonal to the bisector (the frame's y axis) to 1°.
        assert!(
            leg.y.abs() <= leg.length() * 1f32.to_radians().sin(),
            "leg {a} → {b} is not across the cone"
        );
        // The disc reaches both edges, inside the cone (or the free cells).
        let half = shape.half_width + a.y * tan;
        for p in [a, b] {
            assert!(p.x.abs() <= half - shape.radius + grid.shape.cell, "{p}");
        }
        ys.push(a.y);
    }
    // Legs alternate direction and advance by spacing·r (more where a leg
    // was dropped off the free cells).
    for w in frame.chunks_exact(2).collect::<Vec<_>>().windows(2) {
        assert!((w[0][1].x - w[0][0].x).signum() != (w[1][1].x - w[1][0].x).signum());
    }
    for w in ys.windows(2) {
        let advance = w[1] - w[0];
        let step = spacing * shape.radius;
        assert!(advance > 0.0 && (advance / step - (advance / step).round()).abs() < 1e-3);
    }
}

#[test]
fn a_cone_narrower_than_the_disc_is_swept_in_one_pass_along_the_bisector() {
    let s = scenario(&deployment_world(""));
    let (grid, problem, _) = cpu_fields(&s);
    let cone = problem.tracks[0];
    // r = 8: the default cone (a = 1.6, β = 18°) is narrower than the disc
    // until y·tan β > r − a, about 19.7 m ahead.
    let shape = problem.cone_shape(8.0);
    let points = sweep_waypoints(&grid, SensorKind::Uav, &cone, &shape, 0.0, 1.0, 1.0e4);
    let narrow: Vec<Vec2> = points
        .iter()
        .map(|p| cone.to_frame(*p))
        .take_while(|f| shape.half_width + f.y * shape.half_angle.tan() <= shape.radius)
        .collect();
    assert!(narrow.len() >= 2, "{points:?}");
    for f in &narrow {
        assert!(f.x.abs() < 1e-3, "off the bisector: {f}");
    }
}

#[test]
fn the_sweep_stays_within_its_budget() {
    let s = scenario(&deployment_world(""));
    let (grid, problem, _) = cpu_fields(&s);
    let cone = problem.tracks[0];
    let shape = ConeShape {
        half_width: 6.0,
        ..problem.cone_shape(5.0)
    };
    let budget = 60.0;
    let points = sweep_waypoints(&grid, SensorKind::Ugv, &cone, &shape, 0.0, 1.0, budget);
    let length: f32 = points.windows(2).map(|w| w[0].distance(w[1])).sum();
    assert!(!points.is_empty() && length <= budget, "{length}");
}

#[test]
fn the_exit_point_is_where_the_lsq_line_leaves_the_area() {
    // Three exact detections on y = 15 + x/2, moving east: the line leaves
    // the 100 m square at (100, 65).
    let text = square(
        100.0,
        2.0,
        "k = 3",
        &(sensor("ugv", 10.0, 20.0, 5.0)
            + &sensor("ugv", 20.0, 25.0, 5.0)
            + &sensor("ugv", 30.0, 30.0, 5.0)
            + "[[tracks]]\ntarget = 1\ndetections = [{ t = 0.0, position = [10.0, 20.0], sensor = 0 }, \
               { t = 10.0, position = [20.0, 25.0], sensor = 1 }, \
               { t = 20.0, position = [30.0, 30.0], sensor = 2 }]\n"),
    );
    let s = scenario(&text);
    let (_, problem, _) = cpu_fields(&s);
    let exit = exit_point(&problem.tracks[0], &s.world.area);
    assert!(
        (exit - Vec2::new(100.0, 65.0)).length() < 1e-3,
        "exit {exit}"
    );
    // Reversed in time, the same line leaves through the west side at (0, 15).
    let reversed = text
        .replace("[10.0, 20.0], sensor = 0", "[30.0, 30.0], sensor = 2")
        .replace("[30.0, 30.0], sensor = 2 }]", "[10.0, 20.0], sensor = 0 }]");
    let s = scenario(&reversed);
    let (_, problem, _) = cpu_fields(&s);
    let exit = exit_point(&problem.tracks[0], &s.world.area);
    assert!((exit - Vec2::new(0.0, 15.0)).length() < 1e-3, "exit {exit}");
}

#[test]
fn area_coverage_of_one_disc_is_its_share_of_the_square() {
    // r = 10 in a 100 m square: π r² / s² = 0.0314159…; 0.25 m cells.
    let text = square(
        100.0,
        0.25,
        "k = 1\nn_theta = 16\nn_rho = 64",
        &sensor("ugv", 50.0, 50.0, 10.0),
    );
    let s = scenario(&text);
    let (_, _, fields) = cpu_fields(&s);
    let expected = std::f64::consts::PI * 100.0 / 10_000.0;
    let got = fields.area_coverage;
    assert!(
        (got - expected).abs() < 0.005 * expected,
        "{got} vs {expected}"
    );
}

#[test]
fn a_cone_near_90_degrees_is_swept_within_the_grid() {
    let s = scenario(&deployment_world(""));
    let (grid, problem, _) = cpu_fields(&s);
    let cone = problem.tracks[0];
    let shape = ConeShape {
        half_angle: 89.99f32.to_radians(),
        ..problem.cone_shape(5.0)
    };
    let points = sweep_waypoints(&grid, SensorKind::Ugv, &cone, &shape, 2.0, 1.0, 1.0e4);
    assert!(points.len() >= 4, "{points:?}");
    for p in &points {
        let cell = grid.shape.cell_at(*p).expect("inside the grid");
        assert!(grid.is_free(SensorKind::Ugv, cell), "{p}");
    }
}
