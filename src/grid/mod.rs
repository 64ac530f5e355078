//! The uniform cell decomposition of S (SPEC §3): cell geometry, a free mask
//! per sensor kind, the target mask, and the 8-connected connectivity graph.
//!
//! Cells are indexed row-major, `index = iy * nx + ix`; cell (iy, ix) has centre
//! (min_x + (ix + ½)h, min_y + (iy + ½)h) over the bounding box of S. The
//! graph is implicit (neighbours are computed, not stored) so it costs no
//! memory and changes for free when masks do. Fields over cells live in
//! `fields`; paths over the graph in `plan`.

use crate::world::{Scenario, SensorKind, World};
use glam::Vec2;
use rayon::prelude::*;

/// Size and placement of the grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridShape {
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Cell side h.
    pub cell: f32,
    /// Lower-left corner of the bounding box of S.
    pub origin: Vec2,
}

impl GridShape {
    /// The grid of side `cell` over the bounding box `(min, max)`.
    pub fn over(min: Vec2, max: Vec2, cell: f32) -> GridShape {
        let size = max - min;
        let nx = ((size.x / cell).ceil() as usize).max(1);
        let ny = ((size.y / cell).ceil() as usize).max(1);
        GridShape {
            nx,
            ny,
            cell,
            origin: min,
        }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Always false: a grid has at least one cell.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Centre of cell (iy, ix).
    pub fn centre(&self, ix: usize, iy: usize) -> Vec2 {
        self.origin + Vec2::new((ix as f32 + 0.5) * self.cell, (iy as f32 + 0.5) * self.cell)
    }

    /// Centre of the cell with this row-major index.
    pub fn centre_of(&self, index: usize) -> Vec2 {
        self.centre(index % self.nx, index / self.nx)
    }

    /// The cell containing `p`, if `p` is inside the bounding box.
    pub fn cell_at(&self, p: Vec2) -> Option<usize> {
        let q = (p - self.origin) / self.cell;
        if q.x < 0.0 || q.y < 0.0 {
            return None;
        }
        let (ix, iy) = (q.x as usize, q.y as usize);
        (ix < self.nx && iy < self.ny).then_some(iy * self.nx + ix)
    }
}

/// The grid with its masks: what every planner and field computation shares.
#[derive(Debug, Clone, PartialEq)]
pub struct CellGrid {
    /// Cell geometry: size, origin, counts.
    pub shape: GridShape,
    /// Per kind (in [`SensorKind::ALL`] order), 1 where a sensor of that kind may be.
    pub free: [Vec<u8>; SensorKind::COUNT],
    /// 1 where the cell centre lies in S.
    pub inside: Vec<u8>,
    /// 1 where a target may be: centre in S and outside every obstacle. Area
    /// coverage is measured over these cells.
    pub target_free: Vec<u8>,
}

/// The eight neighbour offsets (dx, dy) and their lengths in cells.
const NEIGHBOURS: [(i32, i32, f32); 8] = [
    (1, 0, 1.0),
    (-1, 0, 1.0),
    (0, 1, 1.0),
    (0, -1, 1.0),
    (1, 1, std::f32::consts::SQRT_2),
    (1, -1, std::f32::consts::SQRT_2),
    (-1, 1, std::f32::consts::SQRT_2),
    (-1, -1, std::f32::consts::SQRT_2),
];

impl CellGrid {
    /// Builds the grid and masks for a validated scenario.
    pub fn new(scenario: &Scenario) -> CellGrid {
        Self::for_world(&scenario.world, scenario.grid.cell, scenario.grid.inflation)
    }

    /// Builds the grid of side `cell` over `world`, inflating blockers by `inflation`.
    pub fn for_world(world: &World, cell: f32, inflation: f32) -> CellGrid {
        let (min, max) = world.area.bounds();
        let shape = GridShape::over(min, max, cell);
        let mask = |pred: &(dyn Fn(Vec2) -> bool + Sync)| -> Vec<u8> {
            (0..shape.len())
                .into_par_iter()
                .map(|i| pred(shape.centre_of(i)) as u8)
                .collect()
        };
        let free = SensorKind::ALL.map(|kind| mask(&|p| world.is_free(kind, p, inflation)));
        let inside = mask(&|p| world.area.contains(p));
        let target_free = mask(&|p| world.is_target_free(p));
        CellGrid {
            shape,
            free,
            inside,
            target_free,
        }
    }

    /// Free mask of one kind.
    pub fn free_mask(&self, kind: SensorKind) -> &[u8] {
        &self.free[kind.index()]
    }

    /// Whether `cell` is free for `kind`.
    pub fn is_free(&self, kind: SensorKind, cell: usize) -> bool {
        self.free[kind.index()].get(cell).is_some_and(|&f| f != 0)
    }

    /// Neighbours of a free cell in `kind`'s connectivity graph with the edge
    /// length (distance between centroids). A diagonal step is allowed only when
    /// both cells it passes between are free too, so paths never cut a corner
    /// of a blocked cell.
    pub fn neighbours(
        &self,
        kind: SensorKind,
        cell: usize,
    ) -> impl Iterator<Item = (usize, f32)> + '_ {
        let (nx, ny) = (self.shape.nx as i32, self.shape.ny as i32);
        let (x, y) = ((cell % self.shape.nx) as i32, (cell / self.shape.nx) as i32);
        let free = &self.free[kind.index()];
        let at = move |x: i32, y: i32| -> Option<usize> {
            (x >= 0 && y >= 0 && x < nx && y < ny).then(|| (y * nx + x) as usize)
        };
        let ok = move |x: i32, y: i32| at(x, y).is_some_and(|i| free[i] != 0);
        let h = self.shape.cell;
        let here_free = free.get(cell).is_some_and(|&f| f != 0);
        NEIGHBOURS.iter().filter_map(move |&(dx, dy, len)| {
            if !here_free || !ok(x + dx, y + dy) {
                return None;
            }
            if dx != 0 && dy != 0 && !(ok(x + dx, y) && ok(x, y + dy)) {
                return None;
            }
            Some((at(x + dx, y + dy)?, len * h))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Scenario;

    const WORLD: &str = r#"
        [area]
        polygon = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]
        [grid]
        cell = 1.0
        [coverage]
        k = 2
        [[obstacles]]
        polygon = [[4.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0]]
        [[comm_zones]]
        polygon = [[0.0, 8.0], [2.0, 8.0], [2.0, 10.0], [0.0, 10.0]]
        [[sensors]]
        kind = "ugv"
        position = [1.0, 1.0]
        radius = 2.0
        speed = 1.0
    "#;

    #[test]
    fn cell_centres_follow_the_spec() {
        let s = GridShape {
            nx: 4,
            ny: 3,
            cell: 2.0,
            origin: Vec2::new(-1.0, 5.0),
        };
        assert_eq!(s.centre(0, 0), Vec2::new(0.0, 6.0));
        assert_eq!(s.centre(3, 2), Vec2::new(6.0, 10.0));
        assert_eq!(s.cell_at(Vec2::new(6.0, 10.0)), Some(11));
        assert_eq!(s.cell_at(Vec2::new(-2.0, 6.0)), None);
    }

    #[test]
    fn masks_per_kind() {
        let sc = Scenario::from_toml_str(WORLD, "test").unwrap();
        let g = CellGrid::new(&sc);
        assert_eq!((g.shape.nx, g.shape.ny), (10, 10));
        let obstacle_cell = 4 * 10 + 4;
        let zone_cell = 9 * 10;
        assert!(!g.is_free(SensorKind::Ugv, obstacle_cell));
        assert!(g.is_free(SensorKind::Uav, obstacle_cell));
        assert!(!g.is_free(SensorKind::Ugv, zone_cell));
        assert!(!g.is_free(SensorKind::Uav, zone_cell));
        assert_eq!(g.target_free[obstacle_cell], 0);
        assert_eq!(g.target_free[zone_cell], 1);
    }

    #[test]
    fn neighbours_do_not_cut_blocked_corners() {
        let sc = Scenario::from_toml_str(WORLD, "test").unwrap();
        let g = CellGrid::new(&sc);
        // Cell (3,3) touches the obstacle's corner cell (4,4) diagonally.
        let c = 3 * 10 + 3;
        let ugv: Vec<usize> = g.neighbours(SensorKind::Ugv, c).map(|(n, _)| n).collect();
        assert!(!ugv.contains(&(4 * 10 + 4)));
        assert_eq!(ugv.len(), 7);
        let uav: Vec<(usize, f32)> = g.neighbours(SensorKind::Uav, c).collect();
        assert_eq!(uav.len(), 8);
        let diag = uav.iter().find(|(n, _)| *n == 4 * 10 + 4).unwrap();
        assert!((diag.1 - std::f32::consts::SQRT_2).abs() < 1e-6);
    }
}
