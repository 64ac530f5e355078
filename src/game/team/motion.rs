//! The sensors' motion: where an idle walker heads, terminal homing, the
//! control along a route (at full speed, or idle at a fraction of it), and
//! the one-step collision look-ahead.

use super::Team;
use crate::game::sensor::{SensorInput, SensorMode, Task};
use crate::game::targets::TargetAgent;
use crate::grid::CellGrid;
use crate::world::{IdleMotion, World};
use glam::Vec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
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
    /// it. Without ids it cannot tell its target from another, so it heads
    /// for the nearest target it senses.
    pub(in crate::game) fn home_in(&mut self, j: usize, targets: &[TargetAgent]) {
        let knows_ids = self.sensing.knows_ids();
        let sensor = &mut self.agents[j];
        let Task::Pursue { target } = sensor.task else {
            return;
        };
        let here = sensor.run.state.position;
        let sensed = targets.iter().filter(|t| {
            t.is_moving()
                && (!knows_ids || t.id == target)
                && t.run.state.position.distance(here) <= sensor.radius
        });
        let nearest = sensed.min_by(|a, b| {
            let d = |t: &TargetAgent| t.run.state.position.distance(here);
            d(a).total_cmp(&d(b))
        });
        if let Some(t) = nearest {
            sensor.route = VecDeque::from([t.run.state.position]);
        }
    }

    /// The control u of sensor j: along its route at `fraction` of its
    /// speed, never into a point its kind may not occupy (then it holds, and
    /// replans next step).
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
        let Some(&waypoint) = sensor.route.front() else {
            return Vec2::ZERO;
        };
        let here = sensor.run.state.position;
        let reach = sensor.speed * fraction * dt as f32;
        let offset = waypoint - here;
        let step = if offset.length() <= reach {
            offset
        } else {
            offset.normalize() * reach
        };
        if !world.is_free(sensor.automaton.kind, here + step, 0.0) {
            sensor.route.clear();
            return Vec2::ZERO;
        }
        step / dt as f32
    }

    /// One-step collision look-ahead: of two sensors that would come closer
    /// than `min_separation` with one of them moving, the lower id yields.
    pub(in crate::game) fn conflicts(
        &self,
        controls: &[Vec2],
        dt: f64,
        min_separation: f32,
    ) -> Vec<bool> {
        let next: Vec<Vec2> = self
            .agents
            .iter()
            .zip(controls)
            .map(|(s, u)| s.run.state.position + *u * dt as f32)
            .collect();
        let mut conflict = vec![false; self.agents.len()];
        for i in 0..self.agents.len() {
            for j in (i + 1)..self.agents.len() {
                let moving = controls[i] != Vec2::ZERO || controls[j] != Vec2::ZERO;
                if moving && next[i].distance(next[j]) < min_separation {
                    conflict[i] = true;
                }
            }
        }
        conflict
    }

    /// Moves every sensor by its control (zero in conflict) and returns the
    /// mode switches (sensor, from, to).
    pub(in crate::game) fn advance(
        &mut self,
        controls: &[Vec2],
        conflict: &[bool],
        dt: f64,
    ) -> Vec<(usize, SensorMode, SensorMode)> {
        let mut switches = Vec::new();
        for (j, sensor) in self.agents.iter_mut().enumerate() {
            let u = if conflict[j] { Vec2::ZERO } else { controls[j] };
            let input = SensorInput {
                u,
                conflict: conflict[j],
                has_message: !sensor.outbox.is_empty(),
                task: sensor.task,
            };
            if let Some((from, to)) = sensor.run.step(&sensor.automaton, &input, dt) {
                switches.push((j, from, to));
            }
            if u != Vec2::ZERO {
                // Consume the part of the route this step covered.
                sensor.drop_reached();
            }
        }
        switches
    }
}
