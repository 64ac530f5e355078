//! The one-step collision look-ahead between sensors (SPEC §6): sensors
//! conflict only within their own kind of space (UGVs on the ground, UAVs in
//! the air); of a conflicting pair the one whose step moves into the other
//! yields (head-on, the lower id), by side-stepping to the nearest heading
//! that clears, or by holding when none does; a sensor that has yielded to
//! the same one [`HELD_STEPS_BEFORE_DETOUR`] steps in a row (it stands on
//! the route, say) detours round it.
//!
//! This is not path planning: the detour is a local way round one sensor,
//! and the route beyond it is the planner's.

use super::Team;
use crate::grid::CellGrid;
use crate::world::World;
use glam::Vec2;
use std::f32::consts::FRAC_PI_4;

/// Steps a sensor yields in a row to the same one before it detours round it.
pub(in crate::game) const HELD_STEPS_BEFORE_DETOUR: u32 = 4;

/// What the look-ahead does to one sensor's control this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(in crate::game) enum Avoidance {
    /// No conflict: the control as planned.
    Clear,
    /// Yields by this control instead (same length, another heading), for
    /// the sensor with this index.
    SideStep(Vec2, usize),
    /// Yields by standing still, for the sensor with this index.
    Hold(usize),
}

/// Side-step headings, nearest the planned one first, right before left
/// (two sensors head-on both turn right and pass).
const TURNS: [f32; 6] = [
    -FRAC_PI_4,
    FRAC_PI_4,
    -2.0 * FRAC_PI_4,
    2.0 * FRAC_PI_4,
    -3.0 * FRAC_PI_4,
    3.0 * FRAC_PI_4,
];

impl Team {
    /// The look-ahead over every sensor's planned control.
    pub(in crate::game) fn look_ahead(
        &self,
        controls: &[Vec2],
        dt: f64,
        min_separation: f32,
        world: &World,
    ) -> Vec<Avoidance> {
        let dt = dt as f32;
        let here: Vec<Vec2> = self.agents.iter().map(|s| s.position()).collect();
        let mut next: Vec<Vec2> = here
            .iter()
            .zip(controls)
            .map(|(p, u)| *p + *u * dt)
            .collect();
        let mut avoid = vec![Avoidance::Clear; self.agents.len()];
        let conflict = |next: &[Vec2], a: usize, b: usize| {
            let moving = next[a] != here[a] || next[b] != here[b];
            moving && closes_in(next[a], next[b], here[a].distance(here[b]), min_separation)
        };
        // Every change moves a sensor from clear to side-step to hold, so
        // this ends after at most two passes per sensor.
        loop {
            let mut changed = false;
            for a in 0..self.agents.len() {
                for b in (a + 1)..self.agents.len() {
                    if self.agents[a].kind() != self.agents[b].kind() || !conflict(&next, a, b) {
                        continue;
                    }
                    let (y, other) = yielder(&here, &next, a, b);
                    avoid[y] = match avoid[y] {
                        Avoidance::Clear => self
                            .side_step(y, controls[y] * dt, &next, min_separation, world, &here)
                            .map_or(Avoidance::Hold(other), |v| {
                                Avoidance::SideStep(v / dt, other)
                            }),
                        _ => Avoidance::Hold(other),
                    };
                    next[y] = match avoid[y] {
                        Avoidance::SideStep(u, _) => here[y] + u * dt,
                        _ => here[y],
                    };
                    changed = true;
                }
            }
            if !changed {
                return avoid;
            }
        }
    }

    /// The step of sensor `y` turned to the nearest heading whose end is
    /// free for its kind and conflicts with no sensor of its kind.
    fn side_step(
        &self,
        y: usize,
        step: Vec2,
        next: &[Vec2],
        min_separation: f32,
        world: &World,
        here: &[Vec2],
    ) -> Option<Vec2> {
        let kind = self.agents[y].kind();
        TURNS
            .iter()
            .map(|&turn| Vec2::from_angle(turn).rotate(step))
            .find(|&v| {
                let end = here[y] + v;
                world.is_free(kind, end, 0.0)
                    && (0..self.agents.len()).all(|m| {
                        m == y
                            || self.agents[m].kind() != kind
                            || !closes_in(end, next[m], here[y].distance(here[m]), min_separation)
                    })
            })
    }

    /// A sensor that yielded [`HELD_STEPS_BEFORE_DETOUR`] steps in a row to
    /// the same one goes round it: to the free cell near it, clear of the other,
    /// that is on the shortest way to where its route leaves the other
    /// behind. Nothing changes when no such cell exists (it keeps holding).
    pub(in crate::game) fn detour_if_held(
        &mut self,
        j: usize,
        grid: &CellGrid,
        min_separation: f32,
    ) {
        let (steps, Some(by)) = self.agents[j].held else {
            return;
        };
        if steps < HELD_STEPS_BEFORE_DETOUR {
            return;
        }
        let blocker = self.agents[by].position();
        let sensor = &mut self.agents[j];
        let here = sensor.position();
        let h = grid.shape.cell;
        let clear = min_separation + h;
        // Where the route leaves the other behind: the first point past its
        // nearest approach that is clear of it (else the route's end).
        let nearest = (0..sensor.route.len()).min_by(|&a, &b| {
            let d = |i: usize| sensor.route[i].distance(blocker);
            d(a).total_cmp(&d(b))
        });
        let Some(nearest) = nearest else {
            return;
        };
        let rejoin = (nearest..sensor.route.len())
            .find(|&i| sensor.route[i].distance(blocker) >= clear)
            .unwrap_or(sensor.route.len() - 1);
        let goal = sensor.route[rejoin];
        let Some(cell) = grid.shape.cell_at(here) else {
            return;
        };
        let (cx, cy) = ((cell % grid.shape.nx) as i64, (cell / grid.shape.nx) as i64);
        // Cells up to two away, or as far as the clearance needs.
        let ring = ((clear / h).ceil() as i64).max(2);
        let mut best: Option<(f32, Vec2)> = None;
        for dy in -ring..=ring {
            for dx in -ring..=ring {
                let (x, y) = (cx + dx, cy + dy);
                if (dx, dy) == (0, 0)
                    || !(0..grid.shape.nx as i64).contains(&x)
                    || !(0..grid.shape.ny as i64).contains(&y)
                {
                    continue;
                }
                let c = y as usize * grid.shape.nx + x as usize;
                let centre = grid.shape.centre_of(c);
                if !grid.is_free(sensor.kind(), c) || centre.distance(blocker) < clear {
                    continue;
                }
                // Ways that pass the other closer than the separation come
                // after every way that does not.
                let passes = |a: Vec2, b: Vec2| segment_distance(blocker, a, b) < min_separation;
                let close = passes(here, centre) || passes(centre, goal);
                let way =
                    here.distance(centre) + centre.distance(goal) + if close { 1e6 } else { 0.0 };
                if best.is_none_or(|(w, _)| way < w) {
                    best = Some((way, centre));
                }
            }
        }
        if let Some((_, via)) = best {
            sensor.route.drain(..rejoin);
            sensor.route.push_front(via);
            sensor.held = (0, None);
        }
    }
}

/// The conflict rule: two next places closer than the separation and
/// closer than the pair is now (so a pair already close may part).
fn closes_in(a: Vec2, b: Vec2, apart_now: f32, min_separation: f32) -> bool {
    let apart = a.distance(b);
    apart < min_separation && apart < apart_now
}

/// Of a conflicting pair, (the one that yields, the other): the only one
/// moving, else the only one whose step closes on the other's place, else
/// (head-on, or both closing) the lower id.
fn yielder(here: &[Vec2], next: &[Vec2], a: usize, b: usize) -> (usize, usize) {
    let moves = |i: usize| next[i] != here[i];
    let closes = |i: usize, o: usize| next[i].distance(here[o]) < here[i].distance(here[o]);
    match (moves(a), moves(b)) {
        (true, false) => (a, b),
        (false, true) => (b, a),
        _ => match (closes(a, b), closes(b, a)) {
            (false, true) => (b, a),
            _ => (a, b),
        },
    }
}

/// The distance from `p` to the segment a–b.
fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let t = if ab == Vec2::ZERO {
        0.0
    } else {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    };
    p.distance(a + ab * t)
}
