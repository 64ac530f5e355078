//! The sensors' motion: where an idle walker heads, terminal homing, the
//! control along a route (at full speed, or idle at a fraction of it), and
//! the move itself; the collision look-ahead is in `lookahead.rs`.

use super::lookahead::Avoidance;
use super::{Stride, Team};
use crate::game::sensor::{SensorInput, SensorMode, Task};
use crate::game::targets::TargetAgent;
use crate::grid::CellGrid;
use crate::world::{IdleMotion, World};
use glam::Vec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::collections::VecDeque;

impl Team {
    /// Where sensor j heads next once its route is done: its next waypoint,
    /// or, walking to waypoints while idle, a random free cell of its kind.
    pub(in crate::game) fn next_goal(
        &mut self,
        j: usize,
        idle: IdleMotion,
        grid: &CellGrid,
        rng: &mut ChaCha8Rng,
    ) -> Option<Vec2> {
        let sensor = &mut self.agents[j];
        if let Some(goal) = sensor.goals.pop_front() {
            return Some(goal);
        }
        if idle != IdleMotion::Waypoint || sensor.task != Task::Idle {
            return None;
        }
        let kind = sensor.automaton.kind;
        let free: Vec<usize> = (0..grid.shape.len())
            .filter(|&c| grid.is_free(kind, c))
            .collect();
        // A kind without free cells has nowhere to walk: it stays.
        (!free.is_empty()).then(|| grid.shape.centre_of(free[rng.random_range(0..free.len())]))
    }

    /// Terminal homing: a pursuer that senses its target heads straight for
    /// its measured position (the truth plus noise σ_z, drawn anew each
    /// step; SPEC §6), never the true one. Without ids it cannot tell its
    /// target from another, so it heads for the nearest target it senses.
    pub(in crate::game) fn home_in(
        &mut self,
        j: usize,
        targets: &[TargetAgent],
        sigma_z: f32,
        rng: &mut ChaCha8Rng,
    ) {
        let knows_ids = self.sensing.knows_ids();
        let sensor = &mut self.agents[j];
        let Task::Pursue { target } = sensor.task else {
            return;
        };
        let here = sensor.run.state.position;
        // The disc decides what is sensed; each sensed target is measured
        // and the nearest measurement is the one homed on.
        let measured = targets
            .iter()
            .filter(|t| {
                t.is_moving()
                    && (!knows_ids || t.id == target)
                    && t.run.state.position.distance(here) <= sensor.radius
            })
            .map(|t| measure(t.run.state.position, sigma_z, rng))
            .min_by(|a, b| a.distance(here).total_cmp(&b.distance(here)));
        if let Some(measured) = measured {
            sensor.route = VecDeque::from([measured]);
        }
    }

    /// The control u of sensor j: along its route at `fraction` of its
    /// speed, a step that reaches a route point carrying its remaining
    /// length on to the next (SPEC §6), never into a point its kind may not
    /// occupy (then it holds, and replans next step).
    pub(in crate::game) fn velocity(
        &mut self,
        j: usize,
        fraction: f32,
        dt: f64,
        world: &World,
    ) -> Vec2 {
        // A route starts at the cell the sensor stands in; when it stands
        // exactly on that cell's centre (after placement, say) the first
        // point is already reached, and a zero step would never consume it.
        self.agents[j].drop_reached();
        let sensor = &mut self.agents[j];
        sensor.stride = Stride::default();
        let here = sensor.run.state.position;
        let mut left = sensor.speed * fraction * dt as f32;
        let (mut at, mut stride) = (here, Stride::default());
        for &point in &sensor.route {
            let gap = at.distance(point);
            if gap > left {
                at += (point - at) * (left / gap);
                stride.length += left;
                break;
            }
            at = point;
            left -= gap;
            stride.length += gap;
            stride.passed += 1;
            if left <= 0.0 {
                break;
            }
        }
        if at == here {
            return Vec2::ZERO;
        }
        if !world.is_free(sensor.automaton.kind, at, 0.0) {
            sensor.route.clear();
            return Vec2::ZERO;
        }
        sensor.stride = stride;
        (at - here) / dt as f32
    }

    /// Moves every sensor by its control as the look-ahead resolved it
    /// (a side-step, or a hold) and returns the mode switches (sensor, from,
    /// to).
    pub(in crate::game) fn advance(
        &mut self,
        controls: &[Vec2],
        avoid: &[Avoidance],
        dt: f64,
    ) -> Vec<(usize, SensorMode, SensorMode)> {
        let mut switches = Vec::new();
        for (j, sensor) in self.agents.iter_mut().enumerate() {
            let (u, length) = match avoid[j] {
                Avoidance::Clear => (controls[j], sensor.stride.length),
                Avoidance::SideStep(u, _) => (u, u.length() * dt as f32),
                Avoidance::Hold(_) => (Vec2::ZERO, 0.0),
            };
            sensor.held = match avoid[j] {
                Avoidance::Hold(by) | Avoidance::SideStep(_, by) if sensor.held.1 == Some(by) => {
                    (sensor.held.0 + 1, Some(by))
                }
                Avoidance::Hold(by) | Avoidance::SideStep(_, by) => (1, Some(by)),
                Avoidance::Clear => (0, None),
            };
            let input = SensorInput {
                u,
                length,
                conflict: avoid[j] != Avoidance::Clear,
                has_message: !sensor.outbox.is_empty(),
                task: sensor.task,
            };
            let before = sensor.run.state.position;
            if let Some((from, to)) = sensor.run.step(&sensor.automaton, &input, dt) {
                switches.push((j, from, to));
            }
            if sensor.run.state.position != before {
                // Consume the part of the route this step covered.
                if avoid[j] == Avoidance::Clear {
                    let passed = sensor.stride.passed.min(sensor.route.len());
                    sensor.route.drain(..passed);
                }
                sensor.drop_reached();
            }
            sensor.stride = Stride::default();
        }
        switches
    }
}

/// A measurement of a true position: the truth plus Gaussian noise σ_z on
/// each axis (none when σ_z is 0).
pub(in crate::game) fn measure(truth: Vec2, sigma_z: f32, rng: &mut ChaCha8Rng) -> Vec2 {
    let noise = Normal::new(0.0, sigma_z.max(0.0)).expect("σ ≥ 0");
    truth + Vec2::new(noise.sample(rng), noise.sample(rng))
}
