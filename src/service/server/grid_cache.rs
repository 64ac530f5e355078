//! The server's cache of cell grids: the last few maps' [`CellGrid`]s, so
//! that a client asking again about the same map (a game refreshing its
//! fields, a load test) does not pay for rasterising it again.
//!
//! A grid depends on the map alone: the area, the obstacles, the comm-poor
//! zones, the cell side and the inflation (`CellGrid::for_world`), not on
//! the sensors or the tracks. The key is exactly those numbers, bit for bit,
//! as validated, so a hit is the grid a fresh build would give and a
//! request's answer does not depend on what came before it. Building one
//! costs about a sixth of a 256² field evaluation (docs/benchmarks/service.md).
//!
//! This is not a field cache: every request still evaluates its fields.
//! The cache is bounded by entries ([`GRID_CACHE_ENTRIES`]), each at most
//! four bytes per cell of the cell cap (`Limits::max_cells`).

use crate::grid::CellGrid;
use crate::world::{Polygon, Scenario};
use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

/// Maps kept: as many as requests compute at once by default, so that
/// clients on different maps do not evict each other.
pub const GRID_CACHE_ENTRIES: usize = 4;

/// What a grid is built from, as bits: cell, inflation, then each polygon
/// (area, obstacles, zones, in that order) as its vertex count and its
/// coordinates. The counts keep different splits of one list of vertices
/// apart.
#[derive(Debug, PartialEq, Eq)]
struct MapKey(Vec<u32>);

impl MapKey {
    fn of(scenario: &Scenario) -> MapKey {
        let world = &scenario.world;
        let mut bits = vec![
            scenario.grid.cell.to_bits(),
            scenario.grid.inflation.to_bits(),
            world.obstacles.len() as u32,
            world.zones.len() as u32,
        ];
        let polygons = std::iter::once(&world.area)
            .chain(&world.obstacles)
            .chain(&world.zones);
        for polygon in polygons {
            push_polygon(&mut bits, polygon);
        }
        MapKey(bits)
    }
}

fn push_polygon(bits: &mut Vec<u32>, polygon: &Polygon) {
    bits.push(polygon.vertices().len() as u32);
    for v in polygon.vertices() {
        bits.extend([v.x.to_bits(), v.y.to_bits()]);
    }
}

/// The most recently used grids, newest first.
#[derive(Debug)]
pub struct GridCache {
    entries: Mutex<VecDeque<(MapKey, Arc<CellGrid>)>>,
    capacity: usize,
}

impl GridCache {
    /// A cache of at most `capacity` grids (0: none kept).
    pub fn new(capacity: usize) -> GridCache {
        GridCache {
            entries: Mutex::new(VecDeque::with_capacity(capacity)),
            capacity,
        }
    }

    /// The grid of `scenario`'s map: the cached one, or a new one, built
    /// outside the lock (so that requests on other maps do not wait for it)
    /// and kept.
    pub fn grid_for(&self, scenario: &Scenario) -> Arc<CellGrid> {
        let key = MapKey::of(scenario);
        if let Some(hit) = self.take(&key) {
            return hit;
        }
        let grid = Arc::new(CellGrid::new(scenario));
        self.keep(key, grid.clone());
        grid
    }

    /// The cached grid for `key`, moved to the front, if any.
    fn take(&self, key: &MapKey) -> Option<Arc<CellGrid>> {
        let mut entries = self.entries.lock().unwrap_or_else(|p| p.into_inner());
        let at = entries.iter().position(|(k, _)| k == key)?;
        let entry = entries.remove(at)?;
        let grid = entry.1.clone();
        entries.push_front(entry);
        Some(grid)
    }

    fn keep(&self, key: MapKey, grid: Arc<CellGrid>) {
        if self.capacity == 0 {
            return;
        }
        let mut entries = self.entries.lock().unwrap_or_else(|p| p.into_inner());
        // Another request may have built the same map meanwhile.
        if entries.iter().any(|(k, _)| *k == key) {
            return;
        }
        entries.push_front((key, grid));
        entries.truncate(self.capacity);
    }

    /// Grids held now.
    #[cfg(test)]
    fn len(&self) -> usize {
        self.entries.lock().map_or(0, |e| e.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::synthetic::square_world;

    fn with_obstacle_moved(scenario: &Scenario, by: f32) -> Scenario {
        let mut moved = scenario.clone();
        let obstacle = &moved.world.obstacles[0];
        let shifted: Vec<glam::Vec2> = obstacle
            .vertices()
            .iter()
            .map(|&v| v + glam::Vec2::new(by, 0.0))
            .collect();
        moved.world.obstacles[0] = Polygon::new(shifted).expect("a shifted convex polygon");
        moved
    }

    #[test]
    fn the_same_map_is_built_once_and_a_different_one_again() {
        let a = square_world(32, 3, 8, 32, 1);
        assert!(!a.world.obstacles.is_empty(), "the test needs an obstacle");
        let b = with_obstacle_moved(&a, 1.5);
        let cache = GridCache::new(4);
        let first = cache.grid_for(&a);
        let again = cache.grid_for(&a);
        assert!(Arc::ptr_eq(&first, &again));
        assert_eq!(*first, CellGrid::new(&a));
        let other = cache.grid_for(&b);
        assert!(!Arc::ptr_eq(&first, &other));
        assert_eq!(*other, CellGrid::new(&b));
        assert_ne!(*other, *first, "moving the obstacle changes the grid");
        assert_eq!(cache.len(), 2);
    }

    #[test]
    fn sensors_and_tracks_do_not_change_the_key() {
        let a = square_world(32, 3, 8, 32, 1);
        let mut moved = a.clone();
        moved.world.sensors.truncate(1);
        moved.world.tracks.clear();
        assert_eq!(MapKey::of(&a), MapKey::of(&moved));
        let mut other_cell = a.clone();
        other_cell.grid.cell *= 2.0;
        assert_ne!(MapKey::of(&a), MapKey::of(&other_cell));
        let mut inflated = a.clone();
        inflated.grid.inflation += 0.5;
        assert_ne!(MapKey::of(&a), MapKey::of(&inflated));
    }

    #[test]
    fn the_oldest_map_goes_first_when_full() {
        let a = square_world(32, 3, 8, 32, 1);
        let maps: Vec<Scenario> = (0..3)
            .map(|i| with_obstacle_moved(&a, 0.5 * i as f32))
            .collect();
        let cache = GridCache::new(2);
        let first = cache.grid_for(&maps[0]);
        cache.grid_for(&maps[1]);
        // maps[0] used again: maps[1] is now the oldest and goes.
        assert!(Arc::ptr_eq(&first, &cache.grid_for(&maps[0])));
        cache.grid_for(&maps[2]);
        assert_eq!(cache.len(), 2);
        assert!(Arc::ptr_eq(&first, &cache.grid_for(&maps[0])));
        let rebuilt = cache.grid_for(&maps[1]);
        assert_eq!(*rebuilt, CellGrid::new(&maps[1]));
    }

    #[test]
    fn a_cache_of_none_keeps_nothing() {
        let a = square_world(32, 3, 8, 32, 1);
        let cache = GridCache::new(0);
        let first = cache.grid_for(&a);
        assert!(!Arc::ptr_eq(&first, &cache.grid_for(&a)));
        assert_eq!(cache.len(), 0);
    }
}
