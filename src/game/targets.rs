//! Target agents in the game: how they are drawn (arrival times, entry
//! points on ∂S, inward headings) and how they move each step of Figure 3
//! (heading changes, obstacle avoidance, noise, entry and escape records).
//!
//! Their modes and guards are [`TargetAutomaton`]'s; nothing here senses them.

use super::run::{Game, GameError};
use super::target::{TargetAutomaton, TargetInput, TargetMode, TargetState};
use super::trace::Record;
use crate::hybrid::Execution;
use crate::world::heading::draw_heading;
use crate::world::{EntryStretches, Scenario, World};
use glam::Vec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Exp, Normal};

/// A target and its execution.
pub(super) struct TargetAgent {
    pub(super) id: u64,
    pub(super) run: Execution<TargetAutomaton>,
    pub(super) trail: Vec<Vec2>,
    pub(super) captured_by: Option<usize>,
}

impl Game<'_> {
    /// Heading changes, motion with obstacle avoidance and noise, then the
    /// mode records (entries, escapes) of every target.
    pub(super) fn step_targets(&mut self, dt: f64) -> Result<(), GameError> {
        let setup = self.scenario;
        let world = &self.scenario.world;
        let speed_range = setup.targets.speed;
        let pos_noise = Normal::new(0.0, setup.noise.position.max(0.0)).expect("σ ≥ 0");
        let vel_noise = Normal::new(0.0, setup.noise.velocity.max(0.0)).expect("σ ≥ 0");
        let mut events = Vec::new();
        for i in 0..self.targets.len() {
            let (mode, state) = (self.targets[i].run.mode, self.targets[i].run.state.clone());
            let mut input = TargetInput {
                t: self.t,
                speed_range: Some(speed_range),
                ..TargetInput::default()
            };
            let moving = matches!(mode, TargetMode::Active | TargetMode::AvoidingObstacles);
            let about_to_enter = mode == TargetMode::Entering && self.t >= state.entry_time;
            if moving || about_to_enter {
                let mut velocity = state.velocity;
                if moving && self.t >= state.next_turn {
                    let base = state.heading0.y.atan2(state.heading0.x) as f64;
                    let theta = draw_heading(base, &mut self.rng) as f32;
                    let speed = self.rng.random_range(speed_range[0]..=speed_range[1]);
                    let next = self.t
                        + self.rng.random_range(
                            setup.targets.heading_interval[0]..=setup.targets.heading_interval[1],
                        ) as f64;
                    velocity = Vec2::new(theta.cos(), theta.sin()) * speed;
                    input.turn = Some((velocity, next));
                }
                let ahead = state.position + velocity * dt as f32;
                input.blocked_ahead = moving && world.obstacles.iter().any(|o| o.contains(ahead));
                if input.blocked_ahead {
                    input.steer = free_heading(world, &state, velocity, dt);
                }
                let noise = (
                    Vec2::new(
                        pos_noise.sample(&mut self.rng),
                        pos_noise.sample(&mut self.rng),
                    ),
                    Vec2::new(
                        vel_noise.sample(&mut self.rng),
                        vel_noise.sample(&mut self.rng),
                    ),
                );
                let moved = state.position + input.steer.unwrap_or(velocity) * dt as f32 + noise.0;
                input.noise_blocked = world.obstacles.iter().any(|o| o.contains(moved));
                input.noise = noise;
                input.outside = moving && !world.area.contains(state.position);
                input.captured_by = self.targets[i].captured_by;
            }
            let target = &mut self.targets[i];
            let switched = target.run.step(&TargetAutomaton, &input, dt);
            if let Some((from, to)) = switched {
                events.push((target.id, from, to, target.run.state.position));
            }
            if matches!(
                target.run.mode,
                TargetMode::Active | TargetMode::AvoidingObstacles
            ) && (self.steps.is_multiple_of(4) || switched.is_some())
            {
                target.trail.push(target.run.state.position);
            }
        }
        for (id, from, to, position) in events {
            self.mode_record("target", id, from, to)?;
            match to {
                TargetMode::Active if from == TargetMode::Entering => {
                    self.summary.targets_entered += 1;
                    self.emit(&Record::Enter {
                        t: self.t,
                        target: id,
                        position: position.to_array(),
                    })?;
                }
                TargetMode::Escaped => {
                    self.summary.targets_escaped += 1;
                    self.emit(&Record::Escape {
                        t: self.t,
                        target: id,
                    })?;
                    self.release_tasks(id);
                }
                _ => {}
            }
        }
        Ok(())
    }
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
        let (position, heading0) = entry
            .point_at(rng.random_range(0.0..total))
            .expect("some stretch");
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
