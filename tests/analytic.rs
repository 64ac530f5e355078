//! SPEC §4's analytic values at the default resolution (360 × 1024), within 0.5%.

mod common;
use common::*;
use std::f64::consts::PI;

const SIDE: f64 = 100.0;

fn p_track(k: u32, discs: &[(f64, f64)], r: f64) -> f64 {
    let sensors: String = discs.iter().map(|&(x, y)| sensor("uav", x, y, r)).collect();
    let s = scenario(&square(SIDE, 4.0, &format!("k = {k}"), &sensors));
    assert_eq!(
        (s.coverage.n_theta, s.coverage.n_rho),
        (360, 1024),
        "default resolution"
    );
    cpu_fields(&s).2.p_track_k
}

fn assert_close(got: f64, expected: f64, what: &str) {
    let rel = (got - expected).abs() / expected;
    assert!(
        rel < 0.005,
        "{what}: got {got}, expected {expected} (relative error {rel:.4})"
    );
}

#[test]
fn one_disc_is_perimeter_ratio() {
    for (r, x, y) in [
        (5.0, 37.3, 61.9),
        (10.0, 30.0, 60.0),
        (20.0, 50.0, 50.0),
        (3.0, 10.0, 90.0),
    ] {
        let expected = 2.0 * PI * r / (4.0 * SIDE);
        assert_close(
            p_track(1, &[(x, y)], r),
            expected,
            &format!("one disc r={r}"),
        );
    }
}

/// A disc centred exactly on c has the same offset at every θ, so the ρ
/// lattice cannot average out: the error is bounded by one line per θ,
/// Δρ / 2r, not by 0.5%. This pins that bound down.
#[test]
fn centred_disc_error_is_bounded_by_one_line_per_angle() {
    let r = 5.0;
    let delta_rho = 2.0 * (SIDE / 2.0) * 2f64.sqrt() / 1024.0;
    let expected = 2.0 * PI * r / (4.0 * SIDE);
    let got = p_track(1, &[(50.0, 50.0)], r);
    assert!(
        (got - expected).abs() / expected <= delta_rho / (2.0 * r) + 1e-3,
        "{got}"
    );
}

#[test]
fn two_discs_at_several_distances() {
    let r: f64 = 8.0;
    for d in [17.0, 20.0, 30.0, 45.0, 70.0] {
        let discs = [(50.0 - d / 2.0, 50.0), (50.0 + d / 2.0, 50.0)];
        let expected = (2.0 * (d * d - 4.0 * r * r).sqrt() + 4.0 * r * (2.0 * r / d).asin()
            - 2.0 * d)
            / (4.0 * SIDE);
        assert_close(p_track(2, &discs, r), expected, &format!("two discs d={d}"));
    }
}

#[test]
fn two_discs_rotated_and_off_centre() {
    let (r, d): (f64, f64) = (6.0, 25.0);
    let angle: f64 = 0.7;
    let (cx, cy) = (40.0, 55.0);
    let (dx, dy) = (angle.cos() * d / 2.0, angle.sin() * d / 2.0);
    let discs = [(cx - dx, cy - dy), (cx + dx, cy + dy)];
    let expected = (2.0 * (d * d - 4.0 * r * r).sqrt() + 4.0 * r * (2.0 * r / d).asin() - 2.0 * d)
        / (4.0 * SIDE);
    assert_close(p_track(2, &discs, r), expected, "rotated pair");
}

#[test]
fn depth_beyond_sensor_count_is_never_reached() {
    assert_eq!(p_track(3, &[(30.0, 30.0), (70.0, 70.0)], 10.0), 0.0);
}
