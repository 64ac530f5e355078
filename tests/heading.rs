//! Proposition 1 as corrected in SPEC §2: sample moments of A_n and B_n drawn
//! from the target heading model match the analytic ones.

use marcopolo::world::heading::{draw_heading, proposition1_moments};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::FRAC_PI_2;

#[test]
fn walk_moments_match_proposition_1() {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let samples = 40_000usize;
    for (n, d) in [(1u32, 1.0f64), (5, 2.0), (20, 0.5)] {
        let (mut a, mut b) = (Vec::with_capacity(samples), Vec::with_capacity(samples));
        for _ in 0..samples {
            let (mut sa, mut sb) = (0.0, 0.0);
            for _ in 0..n {
                // θ₀ = π/2: headings fall in (0, π) about the bisector (the y axis).
                let theta = draw_heading(FRAC_PI_2, &mut rng);
                assert!(theta > 0.0 && theta < std::f64::consts::PI);
                sa += d * theta.cos();
                sb += d * theta.sin();
            }
            a.push(sa);
            b.push(sb);
        }
        let m = proposition1_moments(n, d);
        for (xs, mean, var, name) in [(&a, m.mean_a, m.var_a, "A"), (&b, m.mean_b, m.var_b, "B")] {
            let k = xs.len() as f64;
            let sample_mean = xs.iter().sum::<f64>() / k;
            let sample_var = xs.iter().map(|x| (x - sample_mean).powi(2)).sum::<f64>() / (k - 1.0);
            // Mean within 5 standard errors; variance within 5% (its relative
            // standard error is about sqrt(2/k) ≈ 0.7% here).
            let se = (var / k).sqrt();
            assert!(
                (sample_mean - mean).abs() < 5.0 * se,
                "{name}_{n}: mean {sample_mean} vs {mean}"
            );
            assert!(
                (sample_var / var - 1.0).abs() < 0.05,
                "{name}_{n}: var {sample_var} vs {var}"
            );
        }
    }
}

#[test]
fn the_paper_s_uncorrected_variances_are_rejected() {
    // The paper prints Var[A_n] = n d / 2; with d = 2 the corrected n d² / 2 is
    // twice that, and the samples must side with the correction.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (n, d, samples) = (4u32, 2.0f64, 40_000usize);
    let xs: Vec<f64> = (0..samples)
        .map(|_| {
            (0..n)
                .map(|_| d * draw_heading(FRAC_PI_2, &mut rng).cos())
                .sum()
        })
        .collect();
    let mean = xs.iter().sum::<f64>() / samples as f64;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (samples as f64 - 1.0);
    let corrected = proposition1_moments(n, d).var_a;
    let paper = n as f64 * d / 2.0;
    assert!((var - corrected).abs() < (var - paper).abs());
}
