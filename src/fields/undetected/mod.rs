//! The map of undetected targets u(c, t) (SPEC §6, "Sensing mode"): the
//! expected number of targets in cell c that are in S and that no sensor
//! has detected, advanced in steps of `dt` seconds.
//!
//! The targets' own law, in expectation: they arrive over the entry
//! stretches at the expected rate of the scenario's finite arrival process
//! (`count` arrivals, exponential gaps), each with an entry heading θ_0
//! uniform on the directions into S; they move at a speed from `[targets]
//! speed` (two classes, its Gauss points) along a heading redrawn uniformly
//! within ±π/2 of θ_0, with a new speed, at the rate 1/T̄ (T̄ the mean of
//! `heading_interval`); mass bound for an
//! obstacle cell stays where it is and takes another heading of its θ_0,
//! mass bound out of S leaves it; mass that newly enters
//! a sensor's disc (the disc moved over it, or it moved into the disc) is
//! thinned by (1 − p_detect), the detection model's expectation.
//!
//! The state is resolved by heading: `THETA0_BINS` bins of θ_0 times
//! `SPEED_CLASSES` speeds times `HEADING_BINS` bins of the current heading
//! relative to θ_0, so a heading persists between redraws as a target's does. Motion is a shift of each
//! layer by its velocity times dt, spread bilinearly over four cells; the
//! step is written as a gather (each cell sums what lands on it), which is
//! how a GPU kernel would compute it too.
//!
//! Not a tracker: it knows nothing of detections beyond their expectation,
//! and several discs over one cell thin it once (the union of the discs).

pub mod cpu;

use crate::grid::GridShape;

/// Bins of the entry heading θ_0 over the full circle.
pub const THETA0_BINS: usize = 8;
/// Bins of the current heading relative to θ_0, over (−π/2, π/2); odd, so
/// the middle bin is θ_0 itself (where a target enters).
pub const HEADING_BINS: usize = 5;
/// Speed classes: the two-point Gauss quadrature of the uniform speed law
/// (each class half the targets), redrawn with the heading.
pub const SPEED_CLASSES: usize = 2;
/// Layers per θ_0 bin: speed class major, relative heading minor.
pub const PER_THETA0: usize = SPEED_CLASSES * HEADING_BINS;
/// Layers of the state: θ_0 bin, then speed class, then relative heading.
pub const LAYERS: usize = THETA0_BINS * PER_THETA0;

/// What the map's step needs, as plain data (built from a scenario by
/// `plan::undetected_problem`).
#[derive(Debug, Clone, PartialEq)]
pub struct UndetectedProblem {
    /// Grid geometry.
    pub shape: GridShape,
    /// 1 where the cell centre lies in S.
    pub inside: Vec<u8>,
    /// 1 where a target may be (in S, outside every obstacle).
    pub target_free: Vec<u8>,
    /// The step, s.
    pub dt: f64,
    /// The speed classes, m/s: `[targets] speed`'s [a, b] at its two Gauss
    /// points (a + b)/2 ∓ (b − a)/(2√3).
    pub speeds: [f64; SPEED_CLASSES],
    /// Share of each cell's mass whose heading is redrawn in one step,
    /// 1 − exp(−dt / T̄).
    pub redraw: f64,
    /// Where one arriving target enters: (cell, θ_0 bin, probability),
    /// summing to 1 (empty when no target can enter).
    pub entry: Vec<(usize, usize, f64)>,
    /// Targets due in the game.
    pub count: u32,
    /// Mean gap between arrivals, s.
    pub mean_interarrival: f64,
    /// Probability that a disc entry is detected.
    pub p_detect: f64,
}

/// The map at one time, with its books.
#[derive(Debug, Clone, PartialEq)]
pub struct UndetectedMap {
    /// Time of the map, s.
    pub t: f64,
    /// Expected undetected targets, `[layer][cell]`.
    pub u: Vec<f64>,
    /// Cells some disc covered at `t` (what "newly" is measured against).
    pub covered: Vec<u8>,
    /// Expected arrivals so far.
    pub arrived: f64,
    /// Expected exits out of S so far (undetected ones).
    pub exited: f64,
    /// Expected detections so far (the mass thinned).
    pub detected: f64,
}

impl UndetectedMap {
    /// The prior at time 0: nothing arrived yet, nothing covered.
    pub fn empty(problem: &UndetectedProblem) -> UndetectedMap {
        let cells = problem.shape.len();
        UndetectedMap {
            t: 0.0,
            u: vec![0.0; LAYERS * cells],
            covered: vec![0; cells],
            arrived: 0.0,
            exited: 0.0,
            detected: 0.0,
        }
    }

    /// Expected undetected targets per cell, summed over headings.
    pub fn density(&self) -> Vec<f64> {
        let cells = self.covered.len();
        let mut out = vec![0.0; cells];
        for layer in self.u.chunks(cells) {
            for (o, v) in out.iter_mut().zip(layer) {
                *o += v;
            }
        }
        out
    }

    /// Expected undetected targets in S (summed in f64).
    pub fn total(&self) -> f64 {
        self.u.iter().sum()
    }
}

/// A layer's velocity, m/s: its θ_0 bin, speed class and relative heading
/// bin (bin centres).
pub fn layer_velocity(problem: &UndetectedProblem, layer: usize) -> glam::DVec2 {
    let (b, rest) = (layer / PER_THETA0, layer % PER_THETA0);
    let (speed, k) = (problem.speeds[rest / HEADING_BINS], rest % HEADING_BINS);
    let theta0 = (b as f64 + 0.5) * std::f64::consts::TAU / THETA0_BINS as f64;
    let relative = -std::f64::consts::FRAC_PI_2
        + (k as f64 + 0.5) * std::f64::consts::PI / HEADING_BINS as f64;
    let a = theta0 + relative;
    glam::DVec2::new(a.cos(), a.sin()) * speed
}

/// E[min(N(t), n)] for N a Poisson process of mean gap `mean_gap`: the
/// expected arrivals by time t of `n` targets whose gaps are exponential.
pub fn expected_arrivals(t: f64, n: u32, mean_gap: f64) -> f64 {
    if t <= 0.0 || n == 0 {
        return 0.0;
    }
    let lambda = t / mean_gap;
    // Σ_{i=1..n} P(N ≥ i) = Σ_{i=1..n} (1 − P(N ≤ i − 1)), the pmf built
    // in log space so a long game does not underflow it.
    let mut log_pmf = -lambda;
    let mut cdf = 0.0;
    let mut sum = 0.0;
    for i in 1..=n as u64 {
        cdf += log_pmf.exp();
        sum += (1.0 - cdf).max(0.0);
        log_pmf += lambda.ln() - (i as f64).ln();
    }
    sum
}

#[cfg(test)]
mod tests;
