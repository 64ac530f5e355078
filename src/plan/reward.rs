//! The reward of equation (4) and the A* edge costs built from it (SPEC §6).
//!
//! R(k_l, k_i) = w_R·P_R(k_i) + w_S·ΔP_S^k(k_l, k_i) − w_d·d(k_l, k_i), with
//! ΔP_S^k(k_l, k_i) = G(k_i) − G(k_l) from the sensor's gain field. A* sees
//! cost(k_l, k_i) = d·(w_d + w_R·(1 − P_R(k_i)) + w_S·(1 − Ĝ(k_i))) with Ĝ the
//! gain normalised to [0, 1] over the sensor's free cells: non-negative, and
//! at least w_d per unit length, so w_d·euclidean distance is an admissible,
//! consistent heuristic.

use super::astar::{CostModel, Path};
use crate::fields::FieldSet;
use crate::world::RewardWeights;

/// Per-cell reward inputs of one sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct RewardField {
    /// P_R per cell (0 where undefined).
    pub p_r: Vec<f32>,
    /// G per cell (0 where undefined).
    pub gain: Vec<f32>,
    /// Ĝ per cell in [0, 1].
    pub g_hat: Vec<f32>,
    /// w_R, w_S, w_d and the distance weights of SPEC §6.
    pub weights: RewardWeights,
    /// w_d, or w_d_pursuit for pursuit.
    pub w_d: f32,
}

impl RewardField {
    /// Reward inputs of `sensor`: P_R of `track` (an index into the field
    /// set's tracks) or, without one, the best P_R over partially observed
    /// tracks (`partial[t]`).
    pub fn for_sensor(
        fields: &FieldSet,
        sensor: usize,
        track: Option<usize>,
        partial: &[bool],
        weights: RewardWeights,
        pursuit: bool,
    ) -> RewardField {
        let cells = fields.cells();
        let clean = |v: f32| if v.is_nan() { 0.0 } else { v };
        let p_r: Vec<f32> = match track {
            Some(t) => fields.p_r_of(t, sensor).iter().map(|&v| clean(v)).collect(),
            None => (0..cells)
                .map(|c| {
                    (0..fields.n_tracks)
                        .filter(|&t| partial.get(t).copied().unwrap_or(false))
                        .map(|t| clean(fields.p_r_of(t, sensor)[c]))
                        .fold(0.0, f32::max)
                })
                .collect(),
        };
        let gain: Vec<f32> = fields.gain_of(sensor).iter().map(|&v| clean(v)).collect();
        let (lo, hi) = fields
            .gain_of(sensor)
            .iter()
            .filter(|v| !v.is_nan())
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        let g_hat = fields
            .gain_of(sensor)
            .iter()
            .map(|&v| {
                if v.is_nan() || hi <= lo {
                    0.0
                } else {
                    ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
                }
            })
            .collect();
        RewardField {
            p_r,
            gain,
            g_hat,
            weights,
            w_d: if pursuit {
                weights.w_d_pursuit
            } else {
                weights.w_d
            },
        }
    }

    /// The greatest cost per unit length any edge can have (P_R and Ĝ lie in
    /// [0, 1]): a path of cost c is at least c / this long.
    pub fn max_cost_per_length(&self) -> f32 {
        self.w_d + self.weights.w_r + self.weights.w_s
    }

    /// R(k_l, k_i) for one step of length `length`.
    pub fn step_reward(&self, from: usize, to: usize, length: f32) -> f32 {
        let w = &self.weights;
        w.w_r * self.p_r[to] + w.w_s * (self.gain[to] - self.gain[from]) - self.w_d * length
    }

    /// Σ R of the cheapest path to a cell an explore just closed, from its
    /// parent's (`path_reward[parent]`, closed before it): the same
    /// additions, in the same order, as [`RewardField::path_reward`]. Stores
    /// it in `path_reward[cell]` and returns it.
    pub fn close(
        &self,
        shape: &crate::grid::GridShape,
        closed: &super::astar::Closed,
        path_reward: &mut [f32],
    ) -> f32 {
        let cell = closed.cell;
        let reward = match closed.parent {
            Some(parent) => {
                let step = shape.centre_of(parent).distance(shape.centre_of(cell));
                path_reward[parent] + self.step_reward(parent, cell, step)
            }
            None => 0.0,
        };
        path_reward[cell] = reward;
        reward
    }

    /// Σ R along a path, each step's R counting the cell it enters. A path
    /// of one cell (a sensor that stays) earns R(k, k) = w_R·P_R(k): the
    /// reward of where it stands.
    pub fn path_reward(&self, path: &Path) -> f32 {
        if let [only] = path.cells[..] {
            return self.step_reward(only, only, 0.0);
        }
        path.cells
            .windows(2)
            .zip(path.points.windows(2))
            .map(|(c, p)| self.step_reward(c[0], c[1], p[0].distance(p[1])))
            // Not `sum()`, which starts at −0.0: a one-cell path would get a
            // reward of −0.0, which proto3 cannot carry (it sends 0.0).
            .fold(0.0, |total, r| total + r)
    }
}

impl CostModel for RewardField {
    fn edge(&self, _from: usize, to: usize, length: f32) -> f32 {
        let w = &self.weights;
        length * (self.w_d + w.w_r * (1.0 - self.p_r[to]) + w.w_s * (1.0 - self.g_hat[to]))
    }

    fn min_cost_per_length(&self) -> f32 {
        self.w_d
    }
}
