//! The discretised line space of SPEC §4 and the one rule, shared by every
//! backend, that decides which lines meet a disc or the area.
//!
//! A line is L(θ_a, ρ_b) = {x : (x − c)·n(θ_a) = ρ_b}. Whether it meets a disc
//! of centre p and radius r is decided on the *index position*
//! u = ((p − c)·n(θ_a) + R)·N_ρ/(2R) − ½, in which ρ_b sits at u = b, and the
//! radius in index units w = r·N_ρ/(2R): the disc meets the lines with
//! |b − u| ≤ w. With m = ⌊u⌋, f = u − m, i_w = ⌊w⌋ and f_w = w − i_w (all
//! exact in f32) that is b ∈ \[m − i_w + \[f > f_w\], m + i_w + \[f + f_w ≥ 1\]\]
//! ([`window`]). Written this way the window depends on u only through m and
//! one of three cases, which lets the gain kernels use one table lookup per
//! cell, and makes the CPU's depth counts, its gain windows and the WGSL
//! kernels evaluate the very same f32 expressions: that is what keeps the gain
//! field identical to a recomputation and the backends in parity.

use crate::world::HeadingPrior;
use glam::Vec2;
use std::f32::consts::PI;

/// The (θ, ρ) grid over lines, relative to the hull's vertex centroid c.
#[derive(Debug, Clone, PartialEq)]
pub struct LineSpace {
    /// c: centroid of the vertices of S's convex hull.
    pub centre: Vec2,
    /// R = max over hull vertices of |v − c|.
    pub radius: f32,
    /// Line directions N_θ over [0, π).
    pub n_theta: u32,
    /// Offsets N_ρ per direction, across the hull.
    pub n_rho: u32,
    /// N_ρ / (2R): index units per unit of ρ.
    pub inv_step: f32,
    /// cos θ_a.
    pub cos: Vec<f32>,
    /// sin θ_a.
    pub sin: Vec<f32>,
    /// Per θ_a, the half-open range [first, end) of b whose line meets S.
    pub meets: Vec<[u32; 2]>,
    /// Optional prior weight w(a, b) ≥ 0, row-major over (a, b); `None` means 1.
    pub weights: Option<Vec<f32>>,
    /// Σ over lines meeting S of w.
    pub total_weight: f64,
}

impl LineSpace {
    /// Builds the line space for the convex hull `hull` of S.
    pub fn new(hull: &[Vec2], n_theta: u32, n_rho: u32, prior: Option<HeadingPrior>) -> Self {
        let centre = hull.iter().copied().sum::<Vec2>() / hull.len() as f32;
        let radius = hull
            .iter()
            .map(|v| (*v - centre).length())
            .fold(0.0, f32::max);
        let inv_step = n_rho as f32 / (2.0 * radius);
        let theta = |a: u32| (a as f32 + 0.5) * PI / n_theta as f32;
        let cos: Vec<f32> = (0..n_theta).map(|a| theta(a).cos()).collect();
        let sin: Vec<f32> = (0..n_theta).map(|a| theta(a).sin()).collect();
        let mut space = LineSpace {
            centre,
            radius,
            n_theta,
            n_rho,
            inv_step,
            cos,
            sin,
            meets: Vec::new(),
            weights: None,
            total_weight: 0.0,
        };
        space.meets = (0..n_theta as usize)
            .map(|a| {
                let (lo, hi) =
                    hull.iter()
                        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| {
                            let q = space.project(a, *v);
                            (lo.min(q), hi.max(q))
                        });
                let (first, end) = space.span(space.index_position(lo), space.index_position(hi));
                [first, end]
            })
            .collect();
        if let Some(prior) = prior {
            let w: Vec<f32> = (0..n_theta)
                .flat_map(|a| {
                    // A line with normal θ runs along θ + π/2; compare modulo π.
                    let along = theta(a) + PI / 2.0;
                    let mut diff = (along - prior.direction).rem_euclid(PI);
                    if diff > PI / 2.0 {
                        diff = PI - diff;
                    }
                    let w = if diff <= prior.spread { 1.0 } else { 0.0 };
                    std::iter::repeat_n(w, n_rho as usize)
                })
                .collect();
            space.weights = Some(w);
        }
        space.total_weight = (0..n_theta as usize)
            .map(|a| {
                let [first, end] = space.meets[a];
                (first..end)
                    .map(|b| space.weight(a, b as usize) as f64)
                    .sum::<f64>()
            })
            .sum();
        space
    }

    /// (p − c)·n(θ_a): the signed offset of p in direction θ_a.
    #[inline(always)]
    pub fn project(&self, a: usize, p: Vec2) -> f32 {
        let d = p - self.centre;
        d.x * self.cos[a] + d.y * self.sin[a]
    }

    /// The index position u of offset q: ρ_b sits at u = b.
    #[inline(always)]
    pub fn index_position(&self, q: f32) -> f32 {
        (q + self.radius) * self.inv_step - 0.5
    }

    /// Half-open range [first, end) of the b with lo ≤ b ≤ hi in index units,
    /// clamped to [0, N_ρ]. Exact ceil and floor by truncation of clamped
    /// non-negative values (baseline x86 has no vector floor instruction).
    #[inline(always)]
    pub fn span(&self, lo: f32, hi: f32) -> (u32, u32) {
        span(lo, hi, self.n_rho)
    }

    /// The lines of angle a that meet the disc (p, r), as a range of b.
    #[inline(always)]
    pub fn disc_span(&self, a: usize, p: Vec2, r: f32) -> (u32, u32) {
        let u = self.index_position(self.project(a, p));
        window(u, r * self.inv_step, self.n_rho)
    }

    /// w(a, b).
    #[inline(always)]
    pub fn weight(&self, a: usize, b: usize) -> f32 {
        match &self.weights {
            Some(w) => w[a * self.n_rho as usize + b],
            None => 1.0,
        }
    }

    /// P_S^k of an arbitrary set of discs (centre, radius), straight from the
    /// definition. The reference every faster path is tested against.
    pub fn track_coverage(&self, discs: &[(Vec2, f32)], k: u32) -> f64 {
        let n = self.n_rho as usize;
        let mut depth = vec![0u32; n + 1];
        let mut covered = 0.0f64;
        for a in 0..self.n_theta as usize {
            depth.iter_mut().for_each(|d| *d = 0);
            for &(p, r) in discs {
                let (first, end) = self.disc_span(a, p, r);
                for d in &mut depth[first as usize..end as usize] {
                    *d += 1;
                }
            }
            let [first, end] = self.meets[a];
            for (b, &d) in depth
                .iter()
                .enumerate()
                .take(end as usize)
                .skip(first as usize)
            {
                if d >= k {
                    covered += self.weight(a, b) as f64;
                }
            }
        }
        covered / self.total_weight
    }
}

/// The window [first, end) of lines b with |b − u| ≤ w, clamped to [0, n],
/// by the exact floor-and-case rule of the module docs.
#[inline(always)]
pub fn window(u: f32, w: f32, n: u32) -> (u32, u32) {
    let (m, iw) = (floor(u), floor(w));
    let (f, fw) = (u - m, w - iw);
    let first = m - iw + (f > fw) as u32 as f32;
    let end = m + iw + 1.0 + (f + fw >= 1.0) as u32 as f32;
    let nf = n as f32;
    let first = first.clamp(0.0, nf);
    let end = end.clamp(0.0, nf).max(first);
    (first as u32, end as u32)
}

/// ⌊x⌋ for |x| < 2³¹, by truncation: exact, and free of the libm call that
/// `f32::floor` costs on baseline x86-64.
#[inline(always)]
pub fn floor(x: f32) -> f32 {
    let t = x as i32 as f32;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// The middle of the three window cases of [`window`] for radius w: as
/// (Δfirst, Δend) over the case with f ≤ f_w and f + f_w < 1.
#[inline(always)]
pub fn middle_case(w: f32) -> (u32, u32) {
    if w - floor(w) >= 0.5 {
        (0, 1)
    } else {
        (1, 0)
    }
}

/// See [`LineSpace::span`].
#[inline(always)]
pub fn span(lo: f32, hi: f32, n: u32) -> (u32, u32) {
    let nf = n as f32;
    let t = lo.clamp(0.0, nf);
    let i = t as u32;
    let first = i + ((i as f32) < t) as u32;
    let end = if hi < 0.0 {
        0
    } else {
        ((hi.min(nf) as u32) + 1).min(n)
    };
    (first, end.max(first))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn span_matches_floor_and_ceil() {
        let cases = [
            (-3.0, -1.5),
            (-0.5, 0.0),
            (0.0, 0.0),
            (0.2, 3.7),
            (2.0, 5.0),
            (7.5, 20.0),
        ];
        for (lo, hi) in cases {
            let (first, end) = span(lo, hi, 10);
            let expect_first = lo.ceil().clamp(0.0, 10.0) as u32;
            let expect_end = (hi.floor() + 1.0).clamp(0.0, 10.0) as u32;
            assert_eq!(
                (first, end),
                (expect_first, expect_end.max(expect_first)),
                "{lo} {hi}"
            );
        }
    }

    #[test]
    fn floor_by_truncation_is_exact() {
        for x in [
            -3.5f32,
            -3.0,
            -0.25,
            -0.0,
            0.0,
            0.75,
            2.0,
            1e6 + 0.5,
            -1e6 - 0.5,
            12345.678,
        ] {
            assert_eq!(floor(x), x.floor(), "{x}");
        }
    }

    #[test]
    fn window_is_the_set_of_lines_within_w() {
        for &w in &[0.3f32, 0.5, 0.7, 2.0, 2.25, 7.9] {
            for i in 0..400 {
                let u = -12.0 + i as f32 * 0.0731;
                let (first, end) = window(u, w, 20);
                let expect: Vec<u32> = (0..20u32)
                    .filter(|&b| (b as f64 - u as f64).abs() <= w as f64)
                    .collect();
                let got: Vec<u32> = (first..end).collect();
                assert_eq!(got, expect, "u={u} w={w}");
            }
        }
    }

    #[test]
    fn every_line_through_the_square_meets_it() {
        let sq = [
            Vec2::ZERO,
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ];
        let ls = LineSpace::new(&sq, 90, 256, None);
        // Cauchy–Crofton: measure of lines meeting a convex set = its perimeter.
        let measure = ls.total_weight * (PI as f64 / 90.0) * (2.0 * ls.radius as f64 / 256.0);
        assert!((measure - 4.0).abs() < 0.02, "{measure}");
    }

    #[test]
    fn heading_prior_keeps_only_matching_lines() {
        let sq = [
            Vec2::ZERO,
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ];
        let prior = HeadingPrior {
            direction: PI / 2.0,
            spread: PI / 4.0,
        };
        let ls = LineSpace::new(&sq, 180, 64, Some(prior));
        let all = LineSpace::new(&sq, 180, 64, None);
        assert!(
            ls.total_weight > 0.3 * all.total_weight && ls.total_weight < 0.7 * all.total_weight
        );
        // θ near 0: the line runs north-south, inside the prior.
        assert_eq!(ls.weight(0, 10), 1.0);
        assert_eq!(ls.weight(90, 10), 0.0);
    }
}
