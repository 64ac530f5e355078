//! Area coverage with one sensor moved: the team's share of the target-free
//! cells whose centre lies in some sensor's disc, recomputed for one sensor
//! at another place at the cost of its disc alone. Placement, deployments
//! and idle moves read it to keep coverage ≥ A_min (SPEC §4, §6).
//!
//! It is not the coverage field: only the share, never P_S^k.

use crate::grid::CellGrid;
use crate::world::World;
use glam::Vec2;

/// Counts, per target-free cell, the sensors other than one that cover it, so
/// the area coverage with that one moved costs only its disc's cells.
pub(crate) struct CoverCounter {
    covered_by_others: Vec<u16>,
    covered: usize,
    total: usize,
}

impl CoverCounter {
    pub(crate) fn new(grid: &CellGrid, world: &World, except: usize) -> CoverCounter {
        let mut covered_by_others = vec![0u16; grid.shape.len()];
        for (_, s) in world
            .sensors
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != except)
        {
            for cell in disc_cells(grid, s.position, s.radius) {
                covered_by_others[cell] = covered_by_others[cell].saturating_add(1);
            }
        }
        let total = grid.target_free.iter().filter(|&&t| t != 0).count();
        let covered = (0..grid.shape.len())
            .filter(|&c| grid.target_free[c] != 0 && covered_by_others[c] > 0)
            .count();
        CoverCounter {
            covered_by_others,
            covered,
            total,
        }
    }

    pub(crate) fn coverage_with(&self, grid: &CellGrid, at: Vec2, radius: f32) -> f64 {
        if self.total == 0 {
            return 0.0;
        }
        let extra = disc_cells(grid, at, radius)
            .filter(|&c| grid.target_free[c] != 0 && self.covered_by_others[c] == 0)
            .count();
        (self.covered + extra) as f64 / self.total as f64
    }
}

/// Cells whose centre lies within `radius` of `p` (the area-coverage rule).
fn disc_cells(grid: &CellGrid, p: Vec2, radius: f32) -> impl Iterator<Item = usize> + '_ {
    let s = grid.shape;
    let lo = ((p - Vec2::splat(radius) - s.origin) / s.cell)
        .floor()
        .max(Vec2::ZERO);
    let hi = ((p + Vec2::splat(radius) - s.origin) / s.cell).ceil();
    let (x0, y0) = (lo.x as usize, lo.y as usize);
    let (x1, y1) = ((hi.x as usize).min(s.nx), (hi.y as usize).min(s.ny));
    (y0..y1)
        .flat_map(move |iy| (x0..x1).map(move |ix| iy * s.nx + ix))
        .filter(move |&c| (s.centre_of(c) - p).length_squared() <= radius * radius)
}

/// The A_min rule for moving one sensor (SPEC §6): a move keeps the team's
/// area coverage at A_min or above, or, below it already, no lower. The
/// other sensors' cover is counted once, for every place tried.
pub(crate) struct AreaGuard {
    cover: Option<CoverCounter>,
    radius: f32,
    a_min: f64,
    now: f64,
}

impl AreaGuard {
    /// Sensor j of `world` under `a_min` (nothing to count when it is 0).
    pub(crate) fn new(grid: &CellGrid, world: &World, j: usize, a_min: f32) -> AreaGuard {
        let sensor = &world.sensors[j];
        let cover = (a_min > 0.0).then(|| CoverCounter::new(grid, world, j));
        let now = cover.as_ref().map_or(0.0, |c| {
            c.coverage_with(grid, sensor.position, sensor.radius)
        });
        AreaGuard {
            cover,
            radius: sensor.radius,
            a_min: a_min as f64,
            now,
        }
    }

    /// Whether the sensor at `at` keeps the rule.
    pub(crate) fn keeps(&self, grid: &CellGrid, at: Vec2) -> bool {
        let Some(cover) = &self.cover else {
            return true;
        };
        let after = cover.coverage_with(grid, at, self.radius);
        after >= self.a_min || after >= self.now
    }
}
