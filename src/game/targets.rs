//! Target agents in the game: how they are drawn (arrival times, entry
//! points on ∂S, headings into S) and how they move each step of Figure 3
//! (heading changes, obstacle avoidance, noise), returning their mode
//! switches for the loop to record.
//!
//! Their modes and guards are [`TargetAutomaton`]'s; nothing here senses them.

use super::target::{TargetAutomaton, TargetInput, TargetMode, TargetState};
use crate::hybrid::Execution;
use crate::world::heading::draw_heading;
use crate::world::{EntryStretches, Scenario, World};
use glam::Vec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Exp, Normal};
use std::f32::consts::FRAC_PI_2;

/// A target and its execution.
pub(super) struct TargetAgent {
    pub(super) id: u64,
    pub(super) run: Execution<TargetAutomaton>,
    pub(super) trail: Vec<Vec2>,
    pub(super) captured_by: Option<usize>,
}

impl TargetAgent {
    /// Whether it moves in S (and can be sensed and captured).
    pub(super) fn is_moving(&self) -> bool {
        matches!(
            self.run.mode,
            TargetMode::Active | TargetMode::AvoidingObstacles
        )
    }

    /// Whether it has left the game (captured or escaped).
    pub(super) fn is_gone(&self) -> bool {
        matches!(self.run.mode, TargetMode::Captured | TargetMode::Escaped)
    }
}

/// A target's mode switch this step, where it happened.
pub(super) struct TargetSwitch {
    pub(super) id: u64,
    pub(super) from: TargetMode,
    pub(super) to: TargetMode,
    pub(super) position: Vec2,
}

/// Heading changes, motion with obstacle avoidance and noise of every
/// target at time `t` (step number `steps`); returns the mode switches
/// (entries, avoidance, escapes, captures) for the loop to record.
pub(super) fn step_targets(
    targets: &mut [TargetAgent],
    scenario: &Scenario,
    (t, steps, dt): (f64, u64, f64),
    rng: &mut ChaCha8Rng,
) -> Vec<TargetSwitch> {
    let mut switches = Vec::new();
    for target in targets.iter_mut() {
        let input = target_input(target, scenario, t, dt, rng);
        let switched = target.run.step(&TargetAutomaton, &input, dt);
        if let Some((from, to)) = switched {
            switches.push(TargetSwitch {
                id: target.id,
                from,
                to,
                position: target.run.state.position,
            });
        }
        // Trails are sampled every fourth step and at every switch.
        if target.is_moving() && (steps.is_multiple_of(4) || switched.is_some()) {
            target.trail.push(target.run.state.position);
        }
    }
    switches
}

/// What the automaton of `target` sees this step: a heading change when
/// one is due, the obstacle ahead and the way around it, the noise drawn,
/// whether it left S or was captured.
fn target_input(
    target: &TargetAgent,
    scenario: &Scenario,
    t: f64,
    dt: f64,
    rng: &mut ChaCha8Rng,
) -> TargetInput {
    let world = &scenario.world;
    let speed_range = scenario.targets.speed;
    let (mode, state) = (target.run.mode, &target.run.state);
    let mut input = TargetInput {
        t,
        speed_range: Some(speed_range),
        ..TargetInput::default()
    };
    let moving = target.is_moving();
    let about_to_enter = mode == TargetMode::Entering && t >= state.entry_time;
    if !moving && !about_to_enter {
        return input;
    }
    let mut velocity = state.velocity;
    if moving && t >= state.next_turn {
        let base = state.heading0.y.atan2(state.heading0.x) as f64;
        let theta = draw_heading(base, rng) as f32;
        let speed = rng.random_range(speed_range[0]..=speed_range[1]);
        let interval = scenario.targets.heading_interval;
        let next = t + rng.random_range(interval[0]..=interval[1]) as f64;
        velocity = Vec2::new(theta.cos(), theta.sin()) * speed;
        input.turn = Some((velocity, next));
    }
    let ahead = state.position + velocity * dt as f32;
    input.blocked_ahead = moving && world.obstacles.iter().any(|o| o.contains(ahead));
    if input.blocked_ahead {
        input.steer = free_heading(world, state, velocity, dt);
    }
    let pos_noise = Normal::new(0.0, scenario.noise.position.max(0.0)).expect("σ ≥ 0");
    let vel_noise = Normal::new(0.0, scenario.noise.velocity.max(0.0)).expect("σ ≥ 0");
    let noise = (
        Vec2::new(pos_noise.sample(rng), pos_noise.sample(rng)),
        Vec2::new(vel_noise.sample(rng), vel_noise.sample(rng)),
    );
    let moved = state.position + input.steer.unwrap_or(velocity) * dt as f32 + noise.0;
    input.noise_blocked = world.obstacles.iter().any(|o| o.contains(moved));
    input.noise = noise;
    input.outside = moving && !world.area.contains(state.position);
    input.captured_by = target.captured_by;
    input
}

/// The free heading closest to `velocity` within the open half-plane of the
/// entry heading; `None` when every one is blocked. The candidates include
/// headings a hair inside ±90° of v₀, so a target pressed against a flat
/// obstacle face slides along it instead of stopping.
fn free_heading(world: &World, state: &TargetState, velocity: Vec2, dt: f64) -> Option<Vec2> {
    use std::f32::consts::{FRAC_PI_2, PI, TAU};
    let speed = velocity.length().max(1e-3);
    let base = state.heading0.y.atan2(state.heading0.x);
    let current = velocity.y.atan2(velocity.x);
    let edge = FRAC_PI_2 - 1e-3;
    let mut candidates: Vec<f32> = (1..64)
        .map(|i| base - FRAC_PI_2 + i as f32 * PI / 64.0)
        .collect();
    candidates.extend([base - edge, base + edge]);
    let gap = |a: f32| {
        let d = (a - current).rem_euclid(TAU);
        d.min(TAU - d)
    };
    candidates.sort_by(|a, b| gap(*a).total_cmp(&gap(*b)));
    candidates
        .into_iter()
        .map(|a| Vec2::new(a.cos(), a.sin()) * speed)
        .find(|v| {
            let ahead = state.position + *v * dt as f32;
            v.dot(state.heading0) > 0.0 && !world.obstacles.iter().any(|o| o.contains(ahead))
        })
}

/// Arrival times (exponential gaps), entry points on ∂S and inward headings.
///
/// Entry points are uniform by length over the stretches of ∂S where a
/// target may enter (`[targets]`'s `entry`, computed at validation; see
/// `world::EntryStretches`): one random number each, no rejection. A
/// scenario built by hand without them gets them computed here; if there is
/// still none (validation refuses that when targets are due), no target is
/// drawn.
pub(super) fn draw_targets(scenario: &Scenario, rng: &mut ChaCha8Rng) -> Vec<TargetAgent> {
    let params = &scenario.targets;
    if params.count == 0 {
        return Vec::new();
    }
    let computed;
    let entry = if params.entry.is_empty() {
        let world = &scenario.world;
        computed = EntryStretches::compute(&world.area, &world.obstacles);
        &computed
    } else {
        &params.entry
    };
    if entry.is_empty() {
        tracing::warn!("no point of the area's boundary lets a target enter: no targets");
        return Vec::new();
    }
    let total = entry.total_length();
    let gaps = Exp::new(1.0 / params.mean_interarrival).expect("positive rate");
    let mut t = 0.0;
    let mut out = Vec::new();
    for id in 0..params.count as u64 {
        t += gaps.sample(rng);
        let (position, inward) = entry
            .point_at(rng.random_range(0.0..total))
            .expect("some stretch");
        // SPEC §2: θ_0 uniform on the directions into S at the entry point
        // (the open half-plane about the inward normal).
        let spread = rng.random_range(-FRAC_PI_2..FRAC_PI_2);
        let heading0 = Vec2::from_angle(spread).rotate(inward);
        let speed = rng.random_range(params.speed[0]..=params.speed[1]);
        let next_turn =
            t + rng.random_range(params.heading_interval[0]..=params.heading_interval[1]) as f64;
        let state = TargetState {
            position,
            velocity: heading0 * speed,
            heading0,
            entry_time: t,
            next_turn,
        };
        out.push(TargetAgent {
            id,
            run: Execution::new(TargetMode::Entering, state, 0.0),
            trail: Vec::new(),
            captured_by: None,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use std::f32::consts::PI;

    /// θ_0 against the inward normal of the square's nearest edge, over many
    /// entries: uniform on (−π/2, π/2) by Kolmogorov–Smirnov at α = 0.01
    /// (critical D = 1.63/√n).
    #[test]
    fn entry_headings_are_uniform_on_the_directions_into_s() {
        // open_field is the square [0, 100]²: each point's inward normal is
        // its nearest edge's.
        let text = include_str!("../../scenarios/open_field.toml");
        let mut scenario = Scenario::from_toml_str(text, "open_field").unwrap();
        scenario.targets.count = 4000;
        let targets = draw_targets(&scenario, &mut ChaCha8Rng::seed_from_u64(7));
        let mut spread: Vec<f32> = targets
            .iter()
            .map(|t| {
                let p = t.run.state.position;
                let edges = [
                    (p.y, Vec2::Y),
                    (100.0 - p.x, -Vec2::X),
                    (100.0 - p.y, -Vec2::Y),
                    (p.x, Vec2::X),
                ];
                let inward = edges.iter().min_by(|a, b| a.0.total_cmp(&b.0)).unwrap().1;
                inward.angle_to(t.run.state.heading0)
            })
            .collect();
        assert_eq!(spread.len(), 4000);
        spread.sort_by(f32::total_cmp);
        let n = spread.len() as f32;
        let d = spread
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                let cdf = (x + PI / 2.0) / PI;
                (cdf - i as f32 / n)
                    .abs()
                    .max(((i + 1) as f32 / n - cdf).abs())
            })
            .fold(0.0, f32::max);
        assert!(
            spread[0] > -PI / 2.0 && spread[spread.len() - 1] < PI / 2.0,
            "every heading points into S"
        );
        assert!(d < 1.63 / n.sqrt(), "KS distance {d}");
    }
}

#[cfg(test)]
mod map_tests {
    //! The map of undetected targets against the targets themselves: with
    //! no sensors, its density is where simulated targets are (measured on
    //! the bundled scene: total variation 0.056 at 300 s and 0.060 at 600 s,
    //! totals within 0.1% and 1.0%).
    use super::*;
    use crate::fields::undetected::{cpu, UndetectedMap, UndetectedProblem};
    use crate::grid::CellGrid;
    use rand::SeedableRng;

    /// Runs: with ~3 targets in S each, sampling alone puts the total
    /// variation near 0.04 over the scene's 10 m bins (0.09 at 2000 runs).
    const RUNS: u64 = 10000;
    const BIN: f32 = 10.0;

    #[test]
    fn with_no_sensors_the_map_is_where_simulated_targets_are() {
        let text = include_str!("../../scenarios/figure2.toml");
        let scenario = Scenario::from_toml_str(text, "figure2").unwrap();
        let grid = CellGrid::new(&scenario);
        let (lo, _) = scenario.world.area.bounds();
        let bins_x = (grid.shape.nx as f32 * grid.shape.cell / BIN).ceil() as usize;
        let bins_y = (grid.shape.ny as f32 * grid.shape.cell / BIN).ceil() as usize;
        let bin_of = |p: Vec2| {
            let q = ((p - lo) / BIN).floor();
            (q.y.max(0.0) as usize).min(bins_y - 1) * bins_x
                + (q.x.max(0.0) as usize).min(bins_x - 1)
        };
        let checks = [300.0, 600.0];
        let dt = scenario.game.dt;
        let mut simulated = vec![vec![0.0f64; bins_x * bins_y]; checks.len()];
        for seed in 0..RUNS {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut targets = draw_targets(&scenario, &mut rng);
            let (mut t, mut steps, mut next) = (0.0, 0u64, 0);
            while next < checks.len() {
                step_targets(&mut targets, &scenario, (t, steps, dt), &mut rng);
                t += dt;
                steps += 1;
                if t + 1e-9 >= checks[next] {
                    for target in targets.iter().filter(|t| t.is_moving()) {
                        simulated[next][bin_of(target.run.state.position)] += 1.0 / RUNS as f64;
                    }
                    next += 1;
                }
            }
        }
        let problem = UndetectedProblem::new(&scenario, &grid, 2.0);
        let mut map = UndetectedMap::empty(&problem);
        for (i, &at) in checks.iter().enumerate() {
            while map.t + 1e-9 < at {
                map = cpu::step(&problem, &map, &[]);
            }
            let mut mapped = vec![0.0f64; bins_x * bins_y];
            for (c, v) in map.density().into_iter().enumerate() {
                mapped[bin_of(grid.shape.centre_of(c))] += v;
            }
            let (sim_total, map_total): (f64, f64) =
                (simulated[i].iter().sum(), mapped.iter().sum());
            assert!(
                (map_total - sim_total).abs() <= 0.02 * sim_total,
                "t = {at}: {map_total:.3} expected in S against {sim_total:.3} simulated"
            );
            let tv = 0.5
                * simulated[i]
                    .iter()
                    .zip(&mapped)
                    .map(|(s, m)| (s / sim_total - m / map_total).abs())
                    .sum::<f64>();
            assert!(tv <= 0.1, "t = {at}: total variation {tv:.3}");
            eprintln!("t = {at}: TV {tv:.3}, map {map_total:.3}, simulated {sim_total:.3}");
        }
    }
}
