//! Grid A* over one sensor kind's connectivity graph (SPEC §6).
//!
//! Flat arrays indexed by cell, a binary heap and generation stamps instead of
//! re-initialising: a [`GridSearch`] is built once per grid and reused, so a
//! search touches only the cells it expands. No hashing in the inner loop.
//! Edge costs come from a [`CostModel`] and must be non-negative; the
//! heuristic must be admissible and consistent for the result to be optimal
//! (the models here are, and tests check it).

use super::PlanError;
use crate::grid::CellGrid;
use crate::world::SensorKind;
use glam::Vec2;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// What a search is looking for.
pub enum Goal<'a> {
    /// One cell.
    Cell(usize),
    /// Any cell whose mask byte is non-zero (same length as the grid).
    Mask(&'a [u8]),
    /// Any cell accepted by the predicate, given the cell and the path length
    /// (distance, not cost) to it. The heuristic is zero for this goal.
    Predicate(&'a dyn Fn(usize, f32) -> bool),
}

/// Costs of edges and the heuristic towards a goal.
pub trait CostModel {
    /// Cost of the edge `from → to` of length `length`; must be ≥ 0.
    fn edge(&self, from: usize, to: usize, length: f32) -> f32;
    /// A lower bound on the cost of any path from `cell` to the goal, as a
    /// multiple of the Euclidean distance: the cheapest cost per unit length.
    fn min_cost_per_length(&self) -> f32;
}

/// A found path.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Cells from start to goal, both included.
    pub cells: Vec<usize>,
    /// Their centres.
    pub points: Vec<Vec2>,
    /// Total edge cost.
    pub cost: f32,
    /// Total length.
    pub length: f32,
    /// Nodes expanded (popped and not stale).
    pub expansions: usize,
}

/// The result of a search: a path, or the proof that none exists.
#[derive(Debug, Clone, PartialEq)]
pub enum SearchOutcome {
    /// The cheapest path to a goal cell.
    Found(Path),
    /// Every cell reachable from the start was expanded without meeting the goal.
    NoPath {
        /// Nodes expanded before giving up.
        expansions: usize,
    },
}

#[derive(Clone, Copy, PartialEq)]
struct Entry {
    f: f32,
    g: f32,
    cell: u32,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // Min-heap on f; among equal f prefer the larger g (deeper node), then
        // the lower cell index, so searches are deterministic.
        other
            .f
            .total_cmp(&self.f)
            .then_with(|| self.g.total_cmp(&other.g))
            .then_with(|| other.cell.cmp(&self.cell))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Reusable search state for one grid.
pub struct GridSearch {
    g: Vec<f32>,
    length: Vec<f32>,
    parent: Vec<u32>,
    stamp: Vec<u32>,
    closed: Vec<u32>,
    generation: u32,
    heap: BinaryHeap<Entry>,
}

impl GridSearch {
    /// Search state for grids of `cells` cells.
    pub fn new(cells: usize) -> GridSearch {
        GridSearch {
            g: vec![f32::INFINITY; cells],
            length: vec![0.0; cells],
            parent: vec![u32::MAX; cells],
            stamp: vec![0; cells],
            closed: vec![0; cells],
            generation: 0,
            heap: BinaryHeap::new(),
        }
    }

    fn next_generation(&mut self) {
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            // After 2³² searches, really clear once.
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.closed.iter_mut().for_each(|s| *s = 0);
            self.generation = 1;
        }
        self.heap.clear();
    }

    #[inline(always)]
    fn g_of(&self, cell: usize) -> f32 {
        if self.stamp[cell] == self.generation {
            self.g[cell]
        } else {
            f32::INFINITY
        }
    }

    /// The cheapest path for `kind` from `start` to `goal` under `costs`.
    /// Start (and a single goal cell) must be free for `kind`.
    pub fn search(
        &mut self,
        grid: &CellGrid,
        kind: SensorKind,
        start: usize,
        goal: &Goal<'_>,
        costs: &dyn CostModel,
    ) -> Result<SearchOutcome, PlanError> {
        let cells = grid.shape.len();
        if self.g.len() != cells {
            *self = GridSearch::new(cells);
        }
        if start >= cells || !grid.is_free(kind, start) {
            return Err(PlanError::StartNotFree { cell: start, kind });
        }
        let target = match goal {
            Goal::Cell(c) => {
                if *c >= cells || !grid.is_free(kind, *c) {
                    return Err(PlanError::GoalNotFree { cell: *c, kind });
                }
                Some(grid.shape.centre_of(*c))
            }
            Goal::Mask(m) if m.len() != cells => {
                return Err(PlanError::GoalMaskSize {
                    expected: cells,
                    got: m.len(),
                });
            }
            _ => None,
        };
        let per_length = costs.min_cost_per_length().max(0.0);
        // Bounding box of a mask goal: the distance to it is admissible.
        let mask_box = match goal {
            Goal::Mask(m) => mask_bounds(grid, m),
            _ => None,
        };
        let heuristic = |cell: usize| -> f32 {
            let p = grid.shape.centre_of(cell);
            match (target, mask_box) {
                (Some(t), _) => per_length * p.distance(t),
                (None, Some((lo, hi))) => per_length * (p - p.clamp(lo, hi)).length(),
                _ => 0.0,
            }
        };
        let is_goal = |cell: usize, length: f32| match goal {
            Goal::Cell(c) => cell == *c,
            Goal::Mask(m) => m[cell] != 0,
            Goal::Predicate(p) => p(cell, length),
        };

        self.next_generation();
        let generation = self.generation;
        self.stamp[start] = generation;
        self.g[start] = 0.0;
        self.length[start] = 0.0;
        self.parent[start] = u32::MAX;
        self.heap.push(Entry {
            f: heuristic(start),
            g: 0.0,
            cell: start as u32,
        });
        let mut expansions = 0usize;
        while let Some(Entry { g, cell, .. }) = self.heap.pop() {
            let cell = cell as usize;
            if self.closed[cell] == generation || g > self.g_of(cell) {
                continue; // stale entry
            }
            self.closed[cell] = generation;
            expansions += 1;
            if is_goal(cell, self.length[cell]) {
                return Ok(SearchOutcome::Found(self.path_to(grid, cell, expansions)));
            }
            for (next, len) in grid.neighbours(kind, cell) {
                if self.closed[next] == generation {
                    continue;
                }
                let edge = costs.edge(cell, next, len);
                debug_assert!(edge >= 0.0, "negative edge cost {edge}");
                let candidate = g + edge;
                if candidate < self.g_of(next) {
                    self.stamp[next] = generation;
                    self.g[next] = candidate;
                    self.length[next] = self.length[cell] + len;
                    self.parent[next] = cell as u32;
                    self.heap.push(Entry {
                        f: candidate + heuristic(next),
                        g: candidate,
                        cell: next as u32,
                    });
                }
            }
        }
        Ok(SearchOutcome::NoPath { expansions })
    }

    fn path_to(&self, grid: &CellGrid, goal: usize, expansions: usize) -> Path {
        let mut cells = vec![goal];
        let mut at = goal;
        while self.parent[at] != u32::MAX {
            at = self.parent[at] as usize;
            cells.push(at);
        }
        cells.reverse();
        Path {
            points: cells.iter().map(|&c| grid.shape.centre_of(c)).collect(),
            cells,
            cost: self.g[goal],
            length: self.length[goal],
            expansions,
        }
    }
}

fn mask_bounds(grid: &CellGrid, mask: &[u8]) -> Option<(Vec2, Vec2)> {
    let mut bounds: Option<(Vec2, Vec2)> = None;
    for (cell, _) in mask.iter().enumerate().filter(|(_, &m)| m != 0) {
        let p = grid.shape.centre_of(cell);
        bounds = Some(match bounds {
            Some((lo, hi)) => (lo.min(p), hi.max(p)),
            None => (p, p),
        });
    }
    bounds
}

/// Pure distance costs: w_d per unit length.
#[derive(Debug, Clone, Copy)]
pub struct DistanceCost {
    /// Cost per unit length.
    pub per_length: f32,
}

impl CostModel for DistanceCost {
    fn edge(&self, _: usize, _: usize, length: f32) -> f32 {
        length * self.per_length
    }
    fn min_cost_per_length(&self) -> f32 {
        self.per_length
    }
}
