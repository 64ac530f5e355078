//! The target heading model of SPEC §2 and the moments of Proposition 1.
//!
//! Every heading change draws θ ~ U(θ₀ − π/2, θ₀ + π/2) about the entry heading
//! θ₀, so a target always keeps v·v₀ > 0. The game's target automaton calls
//! [`draw_heading`]; the C-target's cone shape is justified by the moments
//! returned by [`proposition1_moments`] (as corrected in SPEC §2).

use rand::Rng;
use std::f64::consts::{FRAC_PI_2, PI};

/// Draws a heading uniformly from the open half-plane of directions about `theta0`.
pub fn draw_heading<R: Rng + ?Sized>(theta0: f64, rng: &mut R) -> f64 {
    theta0 + rng.random_range(-FRAC_PI_2..FRAC_PI_2)
}

/// Mean and variance of the along-bisector walk after `n` straight legs of length `d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkMoments {
    /// E\[A_n\], A_n = Σ d cos θ_i (across the bisector): 0.
    pub mean_a: f64,
    /// Var\[A_n\] = n d² / 2.
    pub var_a: f64,
    /// E\[B_n\], B_n = Σ d sin θ_i (along the bisector): 2 n d / π.
    pub mean_b: f64,
    /// Var\[B_n\] = n d² (π² − 8) / (2π²).
    pub var_b: f64,
}

/// Proposition 1 as corrected: headings θ_i uniform on (0, π) about the bisector.
pub fn proposition1_moments(n: u32, d: f64) -> WalkMoments {
    let n = n as f64;
    WalkMoments {
        mean_a: 0.0,
        var_a: n * d * d / 2.0,
        mean_b: 2.0 * n * d / PI,
        var_b: n * d * d * (PI * PI - 8.0) / (2.0 * PI * PI),
    }
}
