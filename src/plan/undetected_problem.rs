//! The bridge from a scenario to the map of undetected targets: the
//! plain-data [`UndetectedProblem`] on its grid (masks, the targets' law,
//! where and with which entry headings they arrive).
//!
//! Like `problem.rs` for the other fields, it lives above `fields`, so the
//! map's kernels know nothing of the world.

use crate::fields::undetected::{UndetectedProblem, THETA0_BINS};
use crate::grid::CellGrid;
use crate::world::{EntryStretches, Scenario};
use glam::Vec2;

/// Entry headings sampled per entry point, uniform over the half-circle
/// of directions into S.
const HEADING_SAMPLES: usize = 64;

impl UndetectedProblem {
    /// The map's problem for `scenario` on `grid`, stepped every `dt` s.
    pub fn new(scenario: &Scenario, grid: &CellGrid, dt: f64) -> UndetectedProblem {
        let t = &scenario.targets;
        let mean_turn = 0.5 * (t.heading_interval[0] + t.heading_interval[1]) as f64;
        let computed;
        let stretches = if t.entry.is_empty() {
            computed = EntryStretches::compute(&scenario.world.area, &scenario.world.obstacles);
            &computed
        } else {
            &t.entry
        };
        UndetectedProblem {
            shape: grid.shape,
            inside: grid.inside.clone(),
            target_free: grid.target_free.clone(),
            dt,
            speeds: gauss_points(t.speed[0] as f64, t.speed[1] as f64),
            redraw: 1.0 - (-dt / mean_turn.max(1e-9)).exp(),
            entry: entry_weights(grid, stretches),
            count: t.count,
            mean_interarrival: t.mean_interarrival,
            p_detect: scenario.sensing.p_detect,
        }
    }
}

/// The two-point Gauss quadrature of U[a, b]: (a + b)/2 ∓ (b − a)/(2√3),
/// which matches the law's mean and variance.
fn gauss_points(a: f64, b: f64) -> [f64; 2] {
    let (mid, half) = (0.5 * (a + b), (b - a) / (2.0 * 3f64.sqrt()));
    [mid - half, mid + half]
}

/// One arrival's distribution over (cell, θ_0 bin): uniform by length over
/// the stretches (sampled at most a quarter cell apart), θ_0 uniform on the
/// directions into S at each point. Cells are merged and sorted, so the
/// list is the same however the stretches were cut.
fn entry_weights(grid: &CellGrid, stretches: &EntryStretches) -> Vec<(usize, usize, f64)> {
    let total = stretches.total_length();
    if total <= 0.0 {
        return Vec::new();
    }
    let shape = grid.shape;
    let bin_width = std::f64::consts::TAU / THETA0_BINS as f64;
    let mut weights = std::collections::BTreeMap::<(usize, usize), f64>::new();
    for st in stretches.stretches() {
        let points = ((st.length() / (shape.cell as f64 / 4.0)).ceil() as usize).max(1);
        let inward = st.inward.y.atan2(st.inward.x);
        for i in 0..points {
            let share = (i as f64 + 0.5) / points as f64;
            let p = st.start + (st.end - st.start) * share + st.inward * stretches.offset();
            let Some(cell) = shape.cell_at(Vec2::new(p.x as f32, p.y as f32)) else {
                continue;
            };
            if grid.target_free[cell] == 0 {
                continue;
            }
            let w = st.length() / points as f64 / total / HEADING_SAMPLES as f64;
            for h in 0..HEADING_SAMPLES {
                let phi = -std::f64::consts::FRAC_PI_2
                    + (h as f64 + 0.5) * std::f64::consts::PI / HEADING_SAMPLES as f64;
                let theta = (inward + phi).rem_euclid(std::f64::consts::TAU);
                let b = ((theta / bin_width) as usize).min(THETA0_BINS - 1);
                *weights.entry((cell, b)).or_default() += w;
            }
        }
    }
    // Points whose cell no target may occupy were dropped: renormalise.
    let sum: f64 = weights.values().sum();
    weights
        .into_iter()
        .map(|((c, b), w)| (c, b, w / sum))
        .collect()
}
