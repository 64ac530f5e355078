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

/// A cell as a search closes it: its least cost from the start is final.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closed {
    /// The cell.
    pub cell: usize,
    /// The cell it is reached from on its cheapest path (`None` for the start).
    pub parent: Option<usize>,
    /// Least cost from the start.
    pub cost: f32,
    /// Length of that cheapest path.
    pub length: f32,
}

/// Whether a search goes on after a closed cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Explore {
    /// Expand this cell and go on.
    Continue,
    /// Stop here (the cell is not expanded).
    Stop,
}

/// A heap entry: f (high 32 bits) over the cell (low 32 bits). f is a
/// non-negative float, whose bit pattern orders like its value, so one u64
/// comparison orders by f, then by cell: deterministic and cheap. g is read
/// from the node: the first entry of a cell to pop carries its best f, hence
/// its best g (the heuristic is consistent), and later ones are skipped as
/// the cell is closed by then.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Entry(std::cmp::Reverse<u64>);

impl Entry {
    #[inline(always)]
    fn new(f: f32, cell: u32) -> Entry {
        Entry(std::cmp::Reverse(
            ((f.to_bits() as u64) << 32) | cell as u64,
        ))
    }

    #[inline(always)]
    fn cell(&self) -> usize {
        (self.0 .0 & 0xffff_ffff) as usize
    }
}

/// Per-cell search state, kept together so a relaxation touches one cache line.
#[derive(Clone, Copy)]
struct Node {
    g: f32,
    length: f32,
    parent: u32,
    /// 2·generation when opened in the current search, 2·generation + 1 once
    /// closed; anything else means untouched.
    stamp: u32,
}

const UNTOUCHED: Node = Node {
    g: f32::INFINITY,
    length: 0.0,
    parent: u32::MAX,
    stamp: 0,
};

/// What every expansion of one search reads: the free mask, the grid's size,
/// the two edge lengths, this generation's stamps, the costs and the heuristic.
struct Pass<'a, C: ?Sized, H> {
    free: &'a [u8],
    nx: usize,
    ny: usize,
    /// Orthogonal edge length: the cell side.
    straight: f32,
    /// Diagonal edge length: side·√2.
    diagonal: f32,
    /// Stamp of a cell opened in this search.
    open: u32,
    /// Stamp of a cell closed in this search.
    closed: u32,
    costs: &'a C,
    /// Lower bound on the cost to the goal, from cell coordinates (x, y).
    heuristic: H,
}

/// Reusable search state for one grid.
pub struct GridSearch {
    nodes: Vec<Node>,
    generation: u32,
    heap: BinaryHeap<Entry>,
}

impl GridSearch {
    /// Search state for grids of `cells` cells.
    pub fn new(cells: usize) -> GridSearch {
        GridSearch {
            nodes: vec![UNTOUCHED; cells],
            generation: 0,
            heap: BinaryHeap::new(),
        }
    }

    /// How many cells this state is for.
    pub fn cells(&self) -> usize {
        self.nodes.len()
    }

    fn next_generation(&mut self) {
        self.generation += 1;
        if self.generation >= u32::MAX / 2 {
            // After 2³¹ searches, really clear once.
            self.nodes.iter_mut().for_each(|n| *n = UNTOUCHED);
            self.generation = 1;
        }
        self.heap.clear();
    }

    /// The cheapest path for `kind` from `start` to `goal` under `costs`.
    /// Start (and a single goal cell) must be free for `kind`.
    pub fn search<C: CostModel + ?Sized>(
        &mut self,
        grid: &CellGrid,
        kind: SensorKind,
        start: usize,
        goal: &Goal<'_>,
        costs: &C,
    ) -> Result<SearchOutcome, PlanError> {
        let cells = grid.shape.len();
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
        let shape = grid.shape;
        // Evaluated on cell coordinates: no division in the inner loop.
        let heuristic = |x: usize, y: usize| -> f32 {
            if per_length == 0.0 {
                return 0.0;
            }
            let p = shape.centre(x, y);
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
        let mut found = None;
        let expansions = self.run(grid, kind, start, costs, heuristic, |closed| {
            if is_goal(closed.cell, closed.length) {
                found = Some(closed.cell);
                Explore::Stop
            } else {
                Explore::Continue
            }
        })?;
        Ok(match found {
            Some(cell) => SearchOutcome::Found(self.path_to(grid, cell, expansions)),
            None => SearchOutcome::NoPath { expansions },
        })
    }

    /// A single-source search without a goal (Dijkstra: the heuristic is
    /// zero): cells are closed in order of their least cost from `start`, and
    /// `visit` sees each one as it closes, its parent already closed, until
    /// it answers [`Explore::Stop`] or every reachable cell is closed.
    /// Returns the number of cells closed. Afterwards
    /// [`path_to_closed`](GridSearch::path_to_closed) gives the cheapest path
    /// to any closed cell: one search yields the whole tree of cheapest paths.
    pub fn explore<C: CostModel + ?Sized>(
        &mut self,
        grid: &CellGrid,
        kind: SensorKind,
        start: usize,
        costs: &C,
        visit: impl FnMut(Closed) -> Explore,
    ) -> Result<usize, PlanError> {
        self.run(grid, kind, start, costs, |_, _| 0.0, visit)
    }

    /// The cheapest path to `cell`, closed by the last [`explore`](GridSearch::explore).
    /// `None` if the last search did not close it.
    pub fn path_to_closed(&self, grid: &CellGrid, cell: usize) -> Option<Path> {
        let closed = 2 * self.generation + 1;
        (self.nodes.get(cell)?.stamp == closed).then(|| self.path_to(grid, cell, 0))
    }

    /// The search itself: best-first by cost plus `heuristic` (which must be
    /// consistent), reporting every closed cell to `on_close`.
    fn run<C: CostModel + ?Sized>(
        &mut self,
        grid: &CellGrid,
        kind: SensorKind,
        start: usize,
        costs: &C,
        heuristic: impl Fn(usize, usize) -> f32,
        mut on_close: impl FnMut(Closed) -> Explore,
    ) -> Result<usize, PlanError> {
        let cells = grid.shape.len();
        if self.nodes.len() != cells {
            *self = GridSearch::new(cells);
        }
        if start >= cells || !grid.is_free(kind, start) {
            return Err(PlanError::StartNotFree { cell: start, kind });
        }
        self.next_generation();
        let h = grid.shape.cell;
        let pass = Pass {
            free: grid.free_mask(kind),
            nx: grid.shape.nx,
            ny: grid.shape.ny,
            straight: h,
            diagonal: h * std::f32::consts::SQRT_2,
            open: 2 * self.generation,
            closed: 2 * self.generation + 1,
            costs,
            heuristic,
        };
        self.open_start(&pass, start);
        let mut expansions = 0usize;
        while let Some(entry) = self.heap.pop() {
            let cell = entry.cell();
            let node = self.nodes[cell];
            if node.stamp == pass.closed {
                continue; // stale entry
            }
            self.nodes[cell].stamp = pass.closed;
            expansions += 1;
            let report = Closed {
                cell,
                parent: (node.parent != u32::MAX).then_some(node.parent as usize),
                cost: node.g,
                length: node.length,
            };
            if on_close(report) == Explore::Stop {
                return Ok(expansions);
            }
            self.expand(&pass, cell, node);
        }
        Ok(expansions)
    }

    /// Opens `start` at cost zero: the heap's one entry.
    fn open_start<C: CostModel + ?Sized, H: Fn(usize, usize) -> f32>(
        &mut self,
        pass: &Pass<'_, C, H>,
        start: usize,
    ) {
        self.nodes[start] = Node {
            g: 0.0,
            length: 0.0,
            parent: u32::MAX,
            stamp: pass.open,
        };
        let nx = pass.nx;
        self.heap.push(Entry::new(
            (pass.heuristic)(start % nx, start / nx),
            start as u32,
        ));
    }

    /// Relaxes the free 8-neighbours of the just-closed `cell`, whose state
    /// is `node`. Same rule as CellGrid::neighbours: no diagonal past a
    /// blocked orthogonal cell. Forced inline: it is the body of the hot loop.
    #[inline(always)]
    fn expand<C: CostModel + ?Sized, H: Fn(usize, usize) -> f32>(
        &mut self,
        pass: &Pass<'_, C, H>,
        cell: usize,
        node: Node,
    ) {
        let (free, nx, h, diagonal) = (pass.free, pass.nx, pass.straight, pass.diagonal);
        let (x, y) = (cell % nx, cell / nx);
        let left = x > 0 && free[cell - 1] != 0;
        let right = x + 1 < nx && free[cell + 1] != 0;
        let down = y > 0 && free[cell - nx] != 0;
        let up = y + 1 < pass.ny && free[cell + nx] != 0;
        if right {
            self.relax(pass, cell, node, cell + 1, (x + 1, y), h);
        }
        if left {
            self.relax(pass, cell, node, cell - 1, (x - 1, y), h);
        }
        if up {
            self.relax(pass, cell, node, cell + nx, (x, y + 1), h);
        }
        if down {
            self.relax(pass, cell, node, cell - nx, (x, y - 1), h);
        }
        if right && up && free[cell + nx + 1] != 0 {
            self.relax(pass, cell, node, cell + nx + 1, (x + 1, y + 1), diagonal);
        }
        if right && down && free[cell + 1 - nx] != 0 {
            self.relax(pass, cell, node, cell + 1 - nx, (x + 1, y - 1), diagonal);
        }
        if left && up && free[cell + nx - 1] != 0 {
            self.relax(pass, cell, node, cell + nx - 1, (x - 1, y + 1), diagonal);
        }
        if left && down && free[cell - nx - 1] != 0 {
            self.relax(pass, cell, node, cell - nx - 1, (x - 1, y - 1), diagonal);
        }
    }

    /// Offers `next`, at cell coordinates `at`, the path through the closed
    /// `cell` (state `node`) over an edge of length `len`: opened or
    /// improved, it is pushed again.
    #[inline(always)]
    fn relax<C: CostModel + ?Sized, H: Fn(usize, usize) -> f32>(
        &mut self,
        pass: &Pass<'_, C, H>,
        cell: usize,
        node: Node,
        next: usize,
        at: (usize, usize),
        len: f32,
    ) {
        let n = &mut self.nodes[next];
        if n.stamp != pass.closed {
            let candidate = node.g + pass.costs.edge(cell, next, len);
            if n.stamp != pass.open || candidate < n.g {
                *n = Node {
                    g: candidate,
                    length: node.length + len,
                    parent: cell as u32,
                    stamp: pass.open,
                };
                self.heap.push(Entry::new(
                    candidate + (pass.heuristic)(at.0, at.1),
                    next as u32,
                ));
            }
        }
    }

    fn path_to(&self, grid: &CellGrid, goal: usize, expansions: usize) -> Path {
        let mut cells = vec![goal];
        let mut at = goal;
        while self.nodes[at].parent != u32::MAX {
            at = self.nodes[at].parent as usize;
            cells.push(at);
        }
        cells.reverse();
        Path {
            points: cells.iter().map(|&c| grid.shape.centre_of(c)).collect(),
            cells,
            cost: self.nodes[goal].g,
            length: self.nodes[goal].length,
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
