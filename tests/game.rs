//! The game: determinism, hybrid time sets and edges, the physical rules over
//! many runs, and the planner against the baselines.

use marcopolo::fields::cpu::CpuBackend;
use marcopolo::game::sensor::SensorAutomaton;
use marcopolo::game::target::{TargetAutomaton, TargetMode};
use marcopolo::game::{Game, Summary};
use marcopolo::hybrid::{is_valid_time_set, HybridAutomaton};
use marcopolo::world::{Scenario, SensorKind, SensorStrategy};
use std::collections::{BTreeMap, BTreeSet};

fn figure2() -> Scenario {
    Scenario::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/figure2.toml"
    )))
    .unwrap()
}

fn run(s: &Scenario, seed: u64) -> (Summary, Vec<u8>) {
    let mut trace = Vec::new();
    let mut backend = CpuBackend::new();
    let game = Game::new(s, &mut backend, seed, Some(&mut trace)).unwrap();
    let (summary, _) = game.run().unwrap();
    (summary, trace)
}

fn records(trace: &[u8]) -> Vec<serde_json::Value> {
    std::str::from_utf8(trace)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn same_scenario_and_seed_give_identical_summaries_and_traces() {
    let s = figure2();
    let (a, ta) = run(&s, 3);
    let (b, tb) = run(&s, 3);
    assert_eq!(a, b);
    assert!(ta == tb, "traces differ");
    let (c, _) = run(&s, 4);
    assert_ne!(a, c, "another seed should give another run");
}

#[test]
fn trace_has_a_header_events_states_and_a_summary() {
    let (summary, trace) = run(&figure2(), 2);
    let recs = records(&trace);
    assert_eq!(recs[0]["type"], "header");
    assert_eq!(recs[0]["sensors"].as_array().unwrap().len(), 10);
    assert_eq!(recs.last().unwrap()["type"], "summary");
    let count = |ty: &str| recs.iter().filter(|r| r["type"] == ty).count();
    assert_eq!(count("detection") as u32, summary.detections);
    assert_eq!(count("capture") as u32, summary.targets_captured);
    assert_eq!(count("escape") as u32, summary.targets_escaped);
    assert_eq!(count("enter") as u32, summary.targets_entered);
    assert!(count("state") > 100 && count("mode") > 0 && count("coverage") > 10);
    let times: Vec<f64> = recs[1..recs.len() - 1]
        .iter()
        .map(|r| r["t"].as_f64().unwrap())
        .collect();
    assert!(
        times.windows(2).all(|w| w[0] <= w[1]),
        "records out of time order"
    );
}

#[test]
fn hybrid_time_sets_are_valid_and_every_switch_is_a_guarded_edge() {
    let s = figure2();
    let mut backend = CpuBackend::new();
    let mut trace = Vec::new();
    let mut game = Game::new(&s, &mut backend, 5, Some(&mut trace)).unwrap();
    while game.time() < 600.0 {
        game.step().unwrap();
    }
    let (sensors, targets) = game.executions();
    let mut switches = 0;
    for (j, run) in sensors.iter().enumerate() {
        assert!(is_valid_time_set(&run.time_set), "sensor {j}");
        assert_eq!(run.time_set.len(), run.transitions.len() + 1);
        let automaton = SensorAutomaton {
            kind: s.world.sensors[j].kind,
        };
        for tr in &run.transitions {
            assert!(
                automaton.edges().contains(&(tr.from, tr.to)) && tr.guard,
                "sensor {j}: {tr:?}"
            );
            switches += 1;
        }
        assert_eq!(run.domain_violations, 0);
    }
    for (i, run) in targets.iter().enumerate() {
        assert!(is_valid_time_set(&run.time_set), "target {i}");
        for tr in &run.transitions {
            assert!(
                TargetAutomaton.edges().contains(&(tr.from, tr.to)) && tr.guard,
                "target {i}: {tr:?}"
            );
            switches += 1;
        }
        assert_eq!(
            run.domain_violations, 0,
            "target {i} left its domain (v·v0 <= 0)"
        );
    }
    assert!(switches > 10);
    drop(game);
    // The trace's mode records are the same transitions.
    let modes = records(&trace)
        .into_iter()
        .filter(|r| r["type"] == "mode")
        .count();
    assert_eq!(modes, switches);
}

#[test]
fn physical_rules_hold_over_many_runs() {
    let s = figure2();
    let mut uav_over_obstacle = false;
    for seed in 0..6 {
        let mut backend = CpuBackend::new();
        let mut trace = Vec::new();
        let mut game = Game::new(&s, &mut backend, seed, Some(&mut trace)).unwrap();
        while game.time() < s.game.duration {
            game.step().unwrap();
            for t in game.targets() {
                if matches!(t.mode, TargetMode::Active | TargetMode::AvoidingObstacles) {
                    assert!(
                        t.state.velocity.dot(t.state.heading0) > 0.0,
                        "seed {seed}: target {} turned back",
                        t.id
                    );
                }
            }
            for (j, sensor) in game.sensors().iter().enumerate() {
                let p = sensor.position;
                assert!(
                    s.world.area.contains(p),
                    "seed {seed}: sensor {j} left S at {p}"
                );
                assert!(
                    !s.world.zones.iter().any(|z| z.contains(p)),
                    "seed {seed}: sensor {j} in a zone at {p}"
                );
                let in_obstacle = s.world.obstacles.iter().any(|o| o.contains(p));
                match sensor.kind {
                    SensorKind::Ugv => {
                        assert!(!in_obstacle, "seed {seed}: UGV {j} in an obstacle at {p}")
                    }
                    SensorKind::Uav => uav_over_obstacle |= in_obstacle,
                }
            }
        }
        drop(game);
        // Deployments respect detections: replay the trace.
        let mut detectors: BTreeMap<u64, BTreeSet<u64>> = BTreeMap::new();
        for r in records(&trace) {
            match r["type"].as_str().unwrap() {
                "detection" => {
                    detectors
                        .entry(r["target"].as_u64().unwrap())
                        .or_default()
                        .insert(r["sensor"].as_u64().unwrap());
                }
                "deploy" => {
                    let (target, sensor) =
                        (r["target"].as_u64().unwrap(), r["sensor"].as_u64().unwrap());
                    let seen = detectors.get(&target).cloned().unwrap_or_default();
                    if r["task"] == "pursue" {
                        assert!(
                            seen.len() >= s.coverage.k as usize,
                            "seed {seed}: pursuit of {target} after {seen:?}"
                        );
                        assert_eq!(s.world.sensors[sensor as usize].kind, SensorKind::Ugv);
                    } else {
                        assert!(
                            !seen.contains(&sensor),
                            "seed {seed}: sensor {sensor} investigates {target}, which it detected"
                        );
                    }
                }
                "capture" => {
                    let sensor = r["sensor"].as_u64().unwrap() as usize;
                    assert_eq!(
                        s.world.sensors[sensor].kind,
                        SensorKind::Ugv,
                        "seed {seed}: a UAV captured"
                    );
                }
                _ => {}
            }
        }
    }
    assert!(
        uav_over_obstacle,
        "no UAV ever flew over an obstacle in six runs"
    );
}

fn total_captures(
    s: &Scenario,
    strategy: SensorStrategy,
    seeds: std::ops::Range<u64>,
) -> (u32, u32) {
    let mut s = s.clone();
    s.game.set_strategy(strategy);
    seeds.map(|seed| run(&s, seed).0).fold((0, 0), |(c, e), r| {
        (c + r.targets_captured, e + r.targets_entered)
    })
}

#[test]
fn the_planner_captures_more_than_sensors_standing_still() {
    let s = figure2();
    let (planned, entered) = total_captures(&s, SensorStrategy::Reward, 0..20);
    let (still, entered_still) = total_captures(&s, SensorStrategy::Static, 0..20);
    assert_eq!(
        entered, entered_still,
        "the same seeds should bring the same targets"
    );
    assert!(planned > 0);
    assert!(
        planned > still,
        "reward {planned} vs static {still} captures of {entered}"
    );
}

/// Against the paper: on the bundled scenario a random walk captures more
/// targets than the paper's strategy (docs/results/strategies.md). The paper's idle sensors stand still until deployed, while
/// random walkers, several times faster than the targets, sweep the area and
/// bump into targets (every one of their captures is by chance, without
/// pursuit). This pins the finding; if the planner ever overtakes the walk,
/// update that page with it.
#[test]
fn a_random_walk_captures_more_but_only_by_chance() {
    let s = figure2();
    let seeds = 100..120;
    let mut walk_scenario = s.clone();
    walk_scenario.game.set_strategy(SensorStrategy::RandomWalk);
    let planned: Vec<Summary> = seeds.clone().map(|seed| run(&s, seed).0).collect();
    let walked: Vec<Summary> = seeds.map(|seed| run(&walk_scenario, seed).0).collect();
    let total = |runs: &[Summary], f: fn(&Summary) -> u32| runs.iter().map(f).sum::<u32>();
    let entered = total(&planned, |r| r.targets_entered);
    assert_eq!(entered, total(&walked, |r| r.targets_entered));
    let (planned_captures, walk_captures) = (
        total(&planned, |r| r.targets_captured),
        total(&walked, |r| r.targets_captured),
    );
    assert!(
        walk_captures > planned_captures,
        "reward {planned_captures} vs random walk {walk_captures} captures of {entered}"
    );
    assert_eq!(total(&walked, |r| r.captures_by_pursuer), 0);
    assert!(total(&planned, |r| r.captures_by_pursuer) > 0);
    let distance =
        |runs: &[Summary]| -> f64 { runs.iter().flat_map(|r| r.distance_per_sensor.iter()).sum() };
    assert!(distance(&walked) > 10.0 * distance(&planned));
}

#[test]
fn successes_and_pursuer_captures_are_counted_as_they_happen() {
    let s = figure2();
    let k = s.coverage.k as u64;
    let (mut successes, mut by_pursuer) = (0, 0);
    for seed in 1..7 {
        let (summary, trace) = run(&s, seed);
        let recs = records(&trace);
        // An investigation succeeds when its own sensor makes the k-th
        // distinct detection before the task's timeout.
        let mut expected = 0;
        for (i, d) in recs.iter().enumerate() {
            if d["type"] != "deploy" || d["task"] != "investigate" {
                continue;
            }
            let (sensor, target) = (&d["sensor"], &d["target"]);
            let until = d["until"].as_f64().unwrap();
            let next_deploy = recs[i + 1..]
                .iter()
                .position(|r| {
                    r["type"] == "deploy" && r["target"] == *target && r["task"] == "investigate"
                })
                .map_or(recs.len(), |p| i + 1 + p);
            expected += recs[i + 1..next_deploy]
                .iter()
                .filter(|r| {
                    r["type"] == "detection"
                        && r["sensor"] == *sensor
                        && r["target"] == *target
                        && r["distinct"].as_u64() == Some(k)
                        && r["t"].as_f64().unwrap() <= until
                })
                .count() as u32;
        }
        assert_eq!(summary.investigations_succeeded, expected, "seed {seed}");
        assert!(summary.investigations_succeeded <= summary.investigations);
        // A capture is the pursuer's when the capturing UGV pursues that target.
        let mut pursuer = BTreeMap::new();
        let mut expected = 0;
        for r in &recs {
            if r["type"] == "deploy" && r["task"] == "pursue" {
                pursuer.insert(r["target"].as_u64().unwrap(), r["sensor"].as_u64().unwrap());
            }
            if r["type"] == "capture" {
                let mine =
                    pursuer.get(&r["target"].as_u64().unwrap()) == r["sensor"].as_u64().as_ref();
                assert_eq!(r["by_pursuer"].as_bool(), Some(mine), "seed {seed}: {r}");
                expected += mine as u32;
            }
        }
        assert_eq!(summary.captures_by_pursuer, expected, "seed {seed}");
        assert!(summary.captures_by_pursuer <= summary.targets_captured);
        successes += summary.investigations_succeeded;
        by_pursuer += summary.captures_by_pursuer;
    }
    assert!(
        successes > 0 && by_pursuer > 0,
        "nothing to check in six runs"
    );
}

#[test]
fn the_observed_capture_rule_spares_targets_seen_fewer_than_k_times() {
    let mut s = figure2();
    s.plan.pursuit.capture = marcopolo::world::CaptureRule::Observed;
    let k = s.coverage.k as usize;
    let mut captures = 0;
    for seed in 1..7 {
        let (summary, trace) = run(&s, seed);
        let mut seen: BTreeMap<u64, BTreeSet<u64>> = BTreeMap::new();
        for r in records(&trace) {
            if r["type"] == "detection" {
                seen.entry(r["target"].as_u64().unwrap())
                    .or_default()
                    .insert(r["sensor"].as_u64().unwrap());
            }
            if r["type"] == "capture" {
                let target = r["target"].as_u64().unwrap();
                let n = seen.get(&target).map_or(0, |s| s.len());
                assert!(
                    n >= k,
                    "seed {seed}: target {target} captured after {n} detections"
                );
            }
        }
        captures += summary.targets_captured;
    }
    // Standing still, "any" captures whatever walks into a UGV; "observed" nothing
    // that nobody saw k times.
    let mut still = figure2();
    still.game.set_strategy(SensorStrategy::Static);
    let (any, _) = total_captures(&still, SensorStrategy::Static, 0..20);
    still.plan.pursuit.capture = marcopolo::world::CaptureRule::Observed;
    let (observed, _) = total_captures(&still, SensorStrategy::Static, 0..20);
    assert!(observed < any, "observed {observed} vs any {any}");
    assert!(captures > 0);
}

#[test]
fn deployed_sensors_move_even_from_a_cell_centre() {
    // Placement leaves every sensor exactly on a cell centre, the first
    // point of any route it is given: that point must not hold it forever.
    let mut s = figure2();
    s.game.initial_placement = true;
    let mut deployed = 0;
    for seed in 1..4 {
        let (summary, trace) = run(&s, seed);
        for r in records(&trace) {
            if r["type"] == "deploy" {
                let j = r["sensor"].as_u64().unwrap() as usize;
                deployed += 1;
                assert!(
                    summary.distance_per_sensor[j] > 0.0,
                    "seed {seed}: sensor {j} was deployed at t = {} and never moved",
                    r["t"]
                );
            }
        }
    }
    assert!(deployed > 0, "no deployment in three runs");
}

#[test]
fn a_random_walker_without_a_free_cell_stays_put() {
    // A strip thinner than half a cell: no cell centre lies in S, so the
    // UGV has no free cell to walk to (this used to panic on an empty range).
    let text = "[area]\npolygon = [[0.0, 0.0], [10.0, 0.0], [10.0, 0.5], [0.0, 0.5]]\n\
                [grid]\ncell = 2.0\n[coverage]\nk = 2\nn_theta = 16\nn_rho = 32\n\
                [[sensors]]\nkind = \"ugv\"\nposition = [5.0, 0.25]\nradius = 1.0\nspeed = 2.0\n\
                [targets]\ncount = 2\nmean_interarrival = 5.0\n\
                [game]\nstrategy = \"random_walk\"\nduration = 30.0\n";
    let s = Scenario::from_toml_str(text, "strip").unwrap();
    let (summary, _) = run(&s, 1);
    assert_eq!(summary.distance_per_sensor, vec![0.0]);
    assert!(summary.mean_p_track_k.is_sign_positive());
}
