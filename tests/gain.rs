//! The gain field equals P_S^k recomputed with the disc actually moved
//! (SPEC §4), on random worlds.

mod common;
use common::*;
use proptest::prelude::*;

/// A random world: a (possibly non-convex) area, up to two obstacles, 1–6
/// sensors of both kinds, k in 1..=4, a coarse line space.
fn world_text() -> impl Strategy<Value = String> {
    (
        30.0f64..80.0,
        any::<bool>(),
        prop::collection::vec((0.05f64..0.95, 0.05f64..0.95, any::<bool>(), 2.0f64..12.0), 1..7),
        1i64..5,
        prop::sample::select(vec![24i64, 36, 60]),
        prop::sample::select(vec![64i64, 100, 256]),
        any::<bool>(),
    )
        .prop_map(|(side, notch, sensors, k, n_theta, n_rho, prior)| {
            let area = if notch {
                // L-ish area: the top-right quarter is cut away.
                format!(
                    "[[0.0, 0.0], [{side}, 0.0], [{side}, {h}], [{h}, {h}], [{h}, {side}], [0.0, {side}]]",
                    h = side * 0.75
                )
            } else {
                format!("[[0.0, 0.0], [{side}, 0.0], [{side}, {side}], [0.0, {side}]]")
            };
            let prior = if prior {
                "heading_prior = { direction_deg = 80.0, spread_deg = 40.0 }"
            } else {
                ""
            };
            let mut text = format!(
                "[area]\npolygon = {area}\n[grid]\ncell = {}\n[coverage]\nk = {k}\nn_theta = {n_theta}\n\
                 n_rho = {n_rho}\n{prior}\n[[obstacles]]\npolygon = [[{a}, {a}], [{b}, {a}], [{b}, {b}], [{a}, {b}]]\n",
                side / 18.0,
                a = side * 0.4,
                b = side * 0.5,
            );
            for (fx, fy, uav, r) in sensors {
                // Keep sensors in the lower half, away from the notch and obstacle.
                let (x, y) = (fx * side * 0.35, fy * side * 0.35);
                text += &sensor(if uav { "uav" } else { "ugv" }, x, y, r);
            }
            text
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]

    #[test]
    fn gain_equals_recomputation_with_the_disc_moved(text in world_text(), pick in any::<prop::sample::Index>()) {
        let s = scenario(&text);
        let (grid, problem, fields) = cpu_fields(&s);
        let discs: Vec<_> = problem.sensors.iter().map(|d| (d.position, d.radius)).collect();
        let now = problem.lines.track_coverage(&discs, problem.k);
        prop_assert!((fields.p_track_k - now).abs() < 1e-12);
        let j = pick.index(discs.len());
        let kind = problem.sensors[j].kind;
        let gain = fields.gain_of(j);
        let mut checked = 0;
        for cell in (0..grid.shape.len()).step_by(7) {
            if !grid.is_free(kind, cell) {
                prop_assert!(gain[cell].is_nan());
                continue;
            }
            let mut moved = discs.clone();
            moved[j].0 = grid.shape.centre_of(cell);
            let expected = problem.lines.track_coverage(&moved, problem.k) - now;
            prop_assert!((gain[cell] as f64 - expected).abs() < 1e-6,
                "cell {cell}: gain {} vs recomputed {expected}", gain[cell]);
            checked += 1;
        }
        prop_assert!(checked > 0);
    }
}

#[test]
fn gain_at_the_current_cell_is_zero_when_the_sensor_sits_on_its_centre() {
    // Sensor 0 sits on a cell centre: moving it there changes nothing.
    let text = square(
        40.0,
        2.0,
        "k = 2\nn_theta = 90\nn_rho = 256",
        &(sensor("ugv", 11.0, 13.0, 5.0) + &sensor("uav", 25.0, 21.0, 8.0)),
    );
    let s = scenario(&text);
    let (grid, _, fields) = cpu_fields(&s);
    let cell = grid.shape.cell_at(glam::Vec2::new(11.0, 13.0)).unwrap();
    assert!(fields.gain_of(0)[cell].abs() < 1e-7);
    // Moving it on top of the other sensor loses all 2-coverage from them.
    assert!(fields
        .gain_of(0)
        .iter()
        .filter(|g| !g.is_nan())
        .any(|&g| g > 0.0));
}
