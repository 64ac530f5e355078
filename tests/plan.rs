//! Planning: A* optimality and admissibility, obstacle and zone rules,
//! deployment choices and placement quality.

mod common;
use common::*;
use glam::Vec2;
use marcopolo::fields::cpu::CpuBackend;
use marcopolo::fields::FieldBackend;
use marcopolo::grid::{CellGrid, GridShape};
use marcopolo::plan::astar::{CostModel, DistanceCost};
use marcopolo::plan::deploy::{investigate, Bid, PlanContext};
use marcopolo::plan::placement::place;
use marcopolo::plan::pursuit::pursue;
use marcopolo::plan::reward::RewardField;
use marcopolo::plan::{Goal, GridSearch, LocalPlanner, PlanError, SearchOutcome};
use marcopolo::world::{RewardWeights, SensorKind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A random grid: ~20% of cells blocked for UGVs (UAVs see all free).
fn random_grid(rng: &mut ChaCha8Rng, nx: usize, ny: usize) -> CellGrid {
    let shape = GridShape {
        nx,
        ny,
        cell: 1.0,
        origin: Vec2::ZERO,
    };
    let ugv: Vec<u8> = (0..nx * ny)
        .map(|_| (rng.random::<f32>() > 0.2) as u8)
        .collect();
    CellGrid {
        shape,
        free: [ugv, vec![1; nx * ny]],
        inside: vec![1; nx * ny],
        target_free: vec![1; nx * ny],
    }
}

fn random_costs(rng: &mut ChaCha8Rng, cells: usize) -> RewardField {
    RewardField {
        p_r: (0..cells).map(|_| rng.random()).collect(),
        gain: (0..cells).map(|_| rng.random_range(-0.1..0.1)).collect(),
        g_hat: (0..cells).map(|_| rng.random()).collect(),
        weights: RewardWeights {
            w_r: 2.0,
            w_s: 1.5,
            w_d: 0.3,
            w_d_pursuit: 1.0,
        },
        w_d: 0.3,
    }
}

/// Plain Dijkstra over the same graph and costs: the reference.
fn dijkstra(
    grid: &CellGrid,
    kind: SensorKind,
    start: usize,
    goal: usize,
    costs: &dyn CostModel,
) -> Option<f32> {
    let mut dist = vec![f64::INFINITY; grid.shape.len()];
    let mut heap = BinaryHeap::new();
    dist[start] = 0.0;
    heap.push(Reverse((0u64, start)));
    while let Some(Reverse((d_bits, cell))) = heap.pop() {
        let d = f64::from_bits(d_bits);
        if d > dist[cell] {
            continue;
        }
        if cell == goal {
            return Some(d as f32);
        }
        for (next, len) in grid.neighbours(kind, cell) {
            let nd = d + costs.edge(cell, next, len) as f64;
            if nd < dist[next] {
                dist[next] = nd;
                heap.push(Reverse((nd.to_bits(), next)));
            }
        }
    }
    None
}

#[test]
fn astar_costs_equal_dijkstra_on_random_grids() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut search = GridSearch::new(0);
    let (mut found, mut none) = (0, 0);
    for round in 0..60 {
        let (nx, ny) = (rng.random_range(5..40), rng.random_range(5..40));
        let grid = random_grid(&mut rng, nx, ny);
        let costs = random_costs(&mut rng, nx * ny);
        let kind = if round % 3 == 0 {
            SensorKind::Uav
        } else {
            SensorKind::Ugv
        };
        let free: Vec<usize> = (0..nx * ny).filter(|&c| grid.is_free(kind, c)).collect();
        let (start, goal) = (
            free[rng.random_range(0..free.len())],
            free[rng.random_range(0..free.len())],
        );
        let reference = dijkstra(&grid, kind, start, goal, &costs);
        match search
            .search(&grid, kind, start, &Goal::Cell(goal), &costs)
            .unwrap()
        {
            SearchOutcome::Found(path) => {
                let r = reference.expect("A* found a path Dijkstra did not");
                assert!(
                    (path.cost - r).abs() <= 1e-3 * r.max(1.0),
                    "round {round}: {} vs {r}",
                    path.cost
                );
                assert_eq!((path.cells[0], *path.cells.last().unwrap()), (start, goal));
                for w in path.cells.windows(2) {
                    assert!(
                        grid.neighbours(kind, w[0]).any(|(n, _)| n == w[1]),
                        "non-adjacent step"
                    );
                }
                assert!(
                    path.cells.iter().all(|&c| grid.is_free(kind, c)),
                    "path through a blocked cell"
                );
                found += 1;
            }
            SearchOutcome::NoPath { .. } => {
                assert!(
                    reference.is_none(),
                    "round {round}: Dijkstra found a path A* missed"
                );
                none += 1;
            }
        }
    }
    assert!(
        found > 30,
        "too few solvable cases ({found} found, {none} none)"
    );
}

#[test]
fn heuristic_is_consistent_on_every_edge() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let grid = random_grid(&mut rng, 30, 30);
    let costs = random_costs(&mut rng, 900);
    let goal = grid.shape.centre_of(17 * 30 + 11);
    let h = |c: usize| costs.min_cost_per_length() * grid.shape.centre_of(c).distance(goal);
    for cell in 0..900 {
        for kind in SensorKind::ALL {
            for (next, len) in grid.neighbours(kind, cell) {
                let edge = costs.edge(cell, next, len);
                assert!(edge >= 0.0);
                assert!(
                    h(cell) <= edge + h(next) + 1e-5,
                    "inconsistent at {cell} → {next}"
                );
            }
        }
    }
}

#[test]
fn a_walled_off_goal_gives_no_path_not_a_panic() {
    let shape = GridShape {
        nx: 10,
        ny: 10,
        cell: 1.0,
        origin: Vec2::ZERO,
    };
    let mut ugv = vec![1u8; 100];
    for i in 0..10 {
        ugv[i * 10 + 5] = 0; // a full-height wall at ix = 5
    }
    let grid = CellGrid {
        shape,
        free: [ugv, vec![1; 100]],
        inside: vec![1; 100],
        target_free: vec![1; 100],
    };
    let mut search = GridSearch::new(100);
    let cost = DistanceCost { per_length: 1.0 };
    let out = search
        .search(&grid, SensorKind::Ugv, 0, &Goal::Cell(9), &cost)
        .unwrap();
    assert!(matches!(out, SearchOutcome::NoPath { expansions } if expansions == 50));
    // The UAV flies over the wall.
    assert!(matches!(
        search
            .search(&grid, SensorKind::Uav, 0, &Goal::Cell(9), &cost)
            .unwrap(),
        SearchOutcome::Found(_)
    ));
    // Start or goal on a blocked cell is an error.
    assert!(matches!(
        search.search(&grid, SensorKind::Ugv, 5, &Goal::Cell(9), &cost),
        Err(PlanError::StartNotFree { .. })
    ));
    assert!(matches!(
        search.search(&grid, SensorKind::Ugv, 0, &Goal::Cell(15), &cost),
        Err(PlanError::GoalNotFree { .. })
    ));
}

/// A wall obstacle between x = 45 and 55, open at the top, and a zone in the
/// lower gap; sensors start at the left.
fn walled_world() -> String {
    let rest = "[[obstacles]]\npolygon = [[45.0, 20.0], [55.0, 20.0], [55.0, 90.0], [45.0, 90.0]]\n\
                [[comm_zones]]\npolygon = [[40.0, 0.0], [60.0, 0.0], [60.0, 18.0], [40.0, 18.0]]\n"
        .to_string()
        + &sensor("ugv", 20.0, 50.0, 5.0) + &sensor("uav", 20.0, 52.0, 10.0);
    square(100.0, 2.0, "k = 2\nn_theta = 60\nn_rho = 128", &rest)
}

#[test]
fn uav_paths_cross_obstacles_ugv_paths_do_not_and_nobody_enters_zones() {
    let s = scenario(&walled_world());
    let (grid, _, _) = cpu_fields(&s);
    let mut search = GridSearch::new(grid.shape.len());
    let cost = DistanceCost { per_length: 1.0 };
    let goal = grid.shape.cell_at(Vec2::new(80.0, 50.0)).unwrap();
    let mut paths = Vec::new();
    for (j, sensor) in s.world.sensors.iter().enumerate() {
        let start = grid.shape.cell_at(sensor.position).unwrap();
        let SearchOutcome::Found(path) = search
            .search(&grid, sensor.kind, start, &Goal::Cell(goal), &cost)
            .unwrap()
        else {
            panic!("sensor {j} found no path");
        };
        for p in &path.points {
            assert!(
                !s.world.zones.iter().any(|z| z.contains(*p)),
                "sensor {j} entered a zone at {p}"
            );
        }
        paths.push(path);
    }
    let in_obstacle = |p: &Vec2| s.world.obstacles.iter().any(|o| o.contains(*p));
    assert!(
        !paths[0].points.iter().any(in_obstacle),
        "the UGV crossed the obstacle"
    );
    assert!(
        paths[1].points.iter().any(in_obstacle),
        "the UAV went around the obstacle"
    );
    assert!(paths[1].length < paths[0].length);
}

/// Three UGVs and two UAVs; target 5 was seen by sensors 0 and 1 (k = 3).
fn deployment_world(extra: &str) -> String {
    let sensors = sensor("ugv", 30.0, 15.0, 5.0)
        + &sensor("ugv", 38.0, 30.0, 5.0)
        + &sensor("ugv", 10.0, 40.0, 5.0)
        + &sensor("uav", 70.0, 20.0, 8.0)
        + &sensor("uav", 15.0, 70.0, 8.0)
        + "[[tracks]]\ntarget = 5\ndetections = [{ t = 0.0, position = [31.0, 11.0], sensor = 0 }, \
           { t = 20.0, position = [37.0, 31.0], sensor = 1 }]\n" + extra;
    square(80.0, 2.0, "k = 3\nn_theta = 90\nn_rho = 256", &sensors)
}

#[test]
fn investigation_picks_the_greatest_bid_and_never_a_detector() {
    // The best goal of each bid is checked by brute force in tests/decisions.rs.
    let s = scenario(&deployment_world(""));
    let (grid, problem, fields) = cpu_fields(&s);
    let ctx = PlanContext::for_scenario(&s, &grid, &problem, &fields);
    let d = investigate(&ctx, 5, &[false; 5], 20.0).unwrap();
    let chosen = d.chosen.expect("someone can investigate");
    assert!(chosen >= 2, "a detector ({chosen}) was chosen");
    assert!(matches!(d.bids[0], Bid::Ineligible(_)) && matches!(d.bids[1], Bid::Ineligible(_)));
    let (_, _, best) = d.chosen_path().unwrap();
    for (j, bid) in d.bids.iter().enumerate() {
        if let Bid::Path { reward, .. } = bid {
            assert!(*reward <= best, "sensor {j} bid more than the chosen one");
            if *reward == best {
                assert!(j >= chosen, "ties go to the lowest id");
            }
        }
    }
}

#[test]
fn a_deployment_that_would_break_a_min_is_refused_where_another_keeps_it() {
    // A second UAV near the first, so two sensors can investigate.
    let s = scenario(&deployment_world(&sensor("uav", 22.0, 64.0, 8.0)));
    let idle = [false; 6];
    let (grid, problem, fields) = cpu_fields(&s);
    let mut ctx = PlanContext::for_scenario(&s, &grid, &problem, &fields);
    ctx.min_area_coverage = 0.0;
    let free = investigate(&ctx, 5, &idle, 20.0).unwrap();
    let first = free.chosen.expect("someone can investigate");
    let paths: Vec<_> = (0..6)
        .filter_map(|j| match &free.bids[j] {
            Bid::Path { path, reward } => Some((j, path.clone(), *reward)),
            _ => None,
        })
        .collect();
    assert!(
        paths.len() >= 2,
        "two candidates at least: {:?}",
        free.bids
            .iter()
            .map(|b| match b {
                Bid::Path { reward, .. } => format!("{reward}"),
                other => format!("{other:?}"),
            })
            .collect::<Vec<_>>()
    );
    // An A_min the first choice would break and another bid keeps.
    let a_min = (1..1000).map(|i| i as f32 / 1000.0).find(|&a| {
        ctx.min_area_coverage = a;
        let keeps = |j: usize, p| ctx.keeps_area_coverage(j, p);
        paths.iter().any(|(j, p, _)| *j == first && !keeps(*j, p))
            && paths.iter().any(|(j, p, _)| *j != first && keeps(*j, p))
    });
    let a_min = a_min.expect("an A_min that separates the candidates");
    ctx.min_area_coverage = a_min;
    let kept = investigate(&ctx, 5, &idle, 20.0).unwrap();
    let chosen = kept.chosen.unwrap();
    assert_ne!(chosen, first, "the first choice would break A_min {a_min}");
    let best_keeping = paths
        .iter()
        .filter(|(j, p, _)| ctx.keeps_area_coverage(*j, p))
        .map(|(_, _, r)| *r)
        .fold(f32::NEG_INFINITY, f32::max);
    assert_eq!(kept.chosen_path().unwrap().2, best_keeping);
    // Where no candidate keeps it, the greatest bid still goes.
    ctx.min_area_coverage = 1.0;
    if paths
        .iter()
        .all(|(j, p, _)| !ctx.keeps_area_coverage(*j, p))
    {
        assert_eq!(
            investigate(&ctx, 5, &idle, 20.0).unwrap().chosen,
            Some(first)
        );
    }
}

#[test]
fn busy_sensors_do_not_bid() {
    let s = scenario(&deployment_world(""));
    let (grid, problem, fields) = cpu_fields(&s);
    let ctx = PlanContext::for_scenario(&s, &grid, &problem, &fields);
    let busy = [false, false, true, true, true];
    let d = investigate(&ctx, 5, &busy, 20.0).unwrap();
    assert_eq!(d.chosen, None);
    assert!(d.bids.iter().all(|b| matches!(b, Bid::Ineligible(_))));
}

#[test]
fn only_ugvs_pursue() {
    // Sensor 2 adds the third detection: the track is fully observed.
    let text = deployment_world("").replace(
        "sensor = 1 }]",
        "sensor = 1 }, { t = 30.0, position = [40.0, 42.0], sensor = 3 }]",
    );
    let s = scenario(&text);
    let (grid, problem, fields) = cpu_fields(&s);
    assert!(!problem.tracks[0].partial);
    let ctx = PlanContext::for_scenario(&s, &grid, &problem, &fields);
    let mut search = GridSearch::new(grid.shape.len());
    let plan = pursue(&ctx, &mut search, 5, &[false; 5], 30.0).unwrap();
    let chosen = plan.deployment.chosen.expect("a UGV pursues");
    assert_eq!(s.world.sensors[chosen].kind, SensorKind::Ugv);
    for j in [3, 4] {
        assert!(matches!(
            plan.deployment.bids[j],
            Bid::Ineligible("its kind does not capture")
        ));
    }
    // The paper's policy: the last detection first, then the exit of the line.
    assert_eq!(plan.waypoints.len(), 2);
    assert!((plan.waypoints[0] - Vec2::new(40.0, 42.0)).length() < 1e-4);
    let exit = plan.waypoints[1];
    assert!(
        exit.y > 79.0 || exit.x < 1.0 || exit.x > 79.0,
        "exit {exit} is not on the boundary"
    );
    // Nobody else left to pursue: everyone busy.
    let plan = pursue(
        &ctx,
        &mut search,
        5,
        &[true, true, true, false, false],
        30.0,
    )
    .unwrap();
    assert_eq!(plan.deployment.chosen, None);
}

#[test]
fn intercept_strategy_meets_the_predicted_track() {
    // Pursuers three times faster than the ~1 m/s target, so interception exists.
    let text = deployment_world("[pursuit]\nstrategy = \"intercept\"\n")
        .replace(
            "sensor = 1 }]",
            "sensor = 1 }, { t = 30.0, position = [40.0, 42.0], sensor = 3 }]",
        )
        .replace("speed = 1.0", "speed = 3.0");
    let s = scenario(&text);
    let (grid, problem, fields) = cpu_fields(&s);
    let ctx = PlanContext::for_scenario(&s, &grid, &problem, &fields);
    let mut search = GridSearch::new(grid.shape.len());
    let plan = pursue(&ctx, &mut search, 5, &[false; 5], 30.0).unwrap();
    let j = plan.deployment.chosen.unwrap();
    let cone = problem.tracks[0];
    assert_eq!(plan.waypoints.len(), 2, "intercept, then the exit");
    let meet = plan.waypoints[0];
    // The meeting point is on the line ahead of the apex, and the pursuer gets
    // there no later than the target.
    let f = cone.to_frame(meet);
    assert!(f.x.abs() < 1e-2 && f.y >= 0.0, "{f}");
    let pursuer_time = meet.distance(s.world.sensors[j].position) / s.world.sensors[j].speed;
    let target_time = f.y / cone.speed - (30.0 - cone.last_time) as f32;
    assert!(
        pursuer_time <= target_time + 1e-3,
        "{pursuer_time} > {target_time}"
    );
}

fn small_placement_world(seed: u64) -> String {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut sensors = String::new();
    for i in 0..4 {
        let kind = if i % 2 == 0 { "ugv" } else { "uav" };
        sensors += &sensor(
            kind,
            rng.random_range(2.0..10.0),
            rng.random_range(2.0..10.0),
            if i % 2 == 0 { 4.0 } else { 6.0 },
        );
    }
    sensors +=
        "[[obstacles]]\npolygon = [[14.0, 14.0], [20.0, 14.0], [20.0, 20.0], [14.0, 20.0]]\n";
    square(
        40.0,
        2.0,
        "k = 2\nn_theta = 60\nn_rho = 128\nmin_area_coverage = 0.15",
        &sensors,
    )
}

#[test]
fn placement_keeps_the_constraint_and_never_loses_coverage_of_tracks() {
    for seed in 0..4 {
        let s = scenario(&small_placement_world(seed));
        let report = place(&s, &mut LocalPlanner::new(CpuBackend::new()), 20).unwrap();
        assert!(report.feasible, "seed {seed}: {report:?}");
        assert!(report.after.area_coverage >= 0.15);
        if report.before.area_coverage >= 0.15 {
            assert!(
                report.after.p_track_k >= report.before.p_track_k,
                "seed {seed}"
            );
        }
        // The reported scores are those of the reported positions.
        let mut world = s.world.clone();
        for (sensor, p) in world.sensors.iter_mut().zip(&report.positions) {
            sensor.position = *p;
        }
        let grid = CellGrid::new(&s);
        let problem = marcopolo::fields::FieldProblem::for_world(&world, &grid, &s.coverage);
        let fields = CpuBackend::new().compute(&problem).unwrap();
        assert!((fields.p_track_k - report.after.p_track_k).abs() < 1e-12);
    }
}

#[test]
fn placement_beats_200_random_feasible_placements_or_comes_within_two_percent() {
    for seed in 0..3 {
        let s = scenario(&small_placement_world(seed));
        let report = place(&s, &mut LocalPlanner::new(CpuBackend::new()), 30).unwrap();
        let grid = CellGrid::new(&s);
        let mut rng = ChaCha8Rng::seed_from_u64(100 + seed);
        let mut best_random: f64 = 0.0;
        let mut feasible = 0;
        while feasible < 200 {
            let mut world = s.world.clone();
            for sensor in &mut world.sensors {
                let free: Vec<usize> = (0..grid.shape.len())
                    .filter(|&c| grid.is_free(sensor.kind, c))
                    .collect();
                sensor.position = grid.shape.centre_of(free[rng.random_range(0..free.len())]);
            }
            let problem = marcopolo::fields::FieldProblem::for_world(&world, &grid, &s.coverage);
            let f = CpuBackend::new().compute(&problem).unwrap();
            if f.area_coverage >= s.coverage.min_area_coverage as f64 {
                feasible += 1;
                best_random = best_random.max(f.p_track_k);
            }
        }
        assert!(
            report.after.p_track_k >= 0.98 * best_random,
            "seed {seed}: placement {} vs best random {best_random}",
            report.after.p_track_k
        );
    }
}

/// `climb` on the deployment world (a partial track, so P_R and ΔP_S^k
/// both pull) with every sensor idle and `reach` metres to go.
fn climb_moves(
    s: &marcopolo::world::Scenario,
    a_min: f32,
    reach: f32,
) -> Vec<marcopolo::plan::climb::IdleMove> {
    let (grid, problem, fields) = cpu_fields(s);
    let mut ctx = PlanContext::for_scenario(s, &grid, &problem, &fields);
    ctx.min_area_coverage = a_min;
    let idle: Vec<usize> = (0..s.world.sensors.len()).collect();
    let mut search = GridSearch::new(grid.shape.len());
    marcopolo::plan::climb::climb(&ctx, &mut search, &idle, &vec![reach; idle.len()]).unwrap()
}

#[test]
fn climb_moves_only_where_a_cell_beats_staying() {
    let s = scenario(&deployment_world(""));
    let reach = 30.0;
    let moves = climb_moves(&s, 0.0, reach);
    assert!(!moves.is_empty(), "someone climbs");
    let (grid, problem, fields) = cpu_fields(&s);
    let ctx = PlanContext::for_scenario(&s, &grid, &problem, &fields);
    let mut taken: Vec<usize> = s
        .world
        .sensors
        .iter()
        .filter_map(|x| grid.shape.cell_at(x.position))
        .collect();
    taken.extend(moves.iter().map(|m| *m.path.cells.last().unwrap()));
    let mut search = GridSearch::new(grid.shape.len());
    for (j, sensor) in s.world.sensors.iter().enumerate() {
        let rewards = ctx.reward_field(j, None, false);
        let start = grid.shape.cell_at(sensor.position).unwrap();
        let stay = rewards.step_reward(start, start, 0.0);
        let moved = moves.iter().find(|m| m.sensor == j);
        if let Some(m) = moved {
            assert!(
                m.reward > m.stay && m.stay == stay,
                "sensor {j} moved for nothing"
            );
            assert!(m.path.length <= reach + 1e-3);
            assert_eq!(rewards.path_reward(&m.path), m.reward);
            continue;
        }
        // A sensor that stays: by brute force, no free cell it reaches in
        // time and nobody has taken earns more than staying.
        for cell in (0..grid.shape.len()).filter(|c| grid.is_free(sensor.kind, *c)) {
            if taken.contains(&cell) {
                continue;
            }
            if let SearchOutcome::Found(path) = search
                .search(&grid, sensor.kind, start, &Goal::Cell(cell), &rewards)
                .unwrap()
            {
                if path.length <= reach - 1e-3 {
                    let r = rewards.path_reward(&path);
                    assert!(
                        r <= stay + 1e-4,
                        "sensor {j} stayed though cell {cell} earns {r} > {stay}"
                    );
                }
            }
        }
    }
}

#[test]
fn climb_keeps_area_coverage_at_a_min() {
    let s = scenario(&deployment_world(""));
    let (_, _, before) = cpu_fields(&s);
    let free = climb_moves(&s, 0.0, 30.0);
    // An A_min at today's coverage: no set of moves may take it lower.
    let a_min = before.area_coverage as f32;
    let kept = climb_moves(&s, a_min, 30.0);
    let mut moved = s.clone();
    for m in &kept {
        moved.world.sensors[m.sensor].position = *m.path.points.last().unwrap();
    }
    let (_, _, after) = cpu_fields(&moved);
    assert!(
        after.area_coverage >= a_min as f64 - 1e-9,
        "coverage {} below A_min {a_min}",
        after.area_coverage
    );
    // The unconstrained moves lose coverage, so A_min did refuse some.
    let mut loose = s.clone();
    for m in &free {
        loose.world.sensors[m.sensor].position = *m.path.points.last().unwrap();
    }
    let (_, _, unconstrained) = cpu_fields(&loose);
    assert!(
        unconstrained.area_coverage < a_min as f64,
        "the test needs a binding A_min"
    );
    assert_ne!(free, kept);
}
