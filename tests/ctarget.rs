//! C-target cones and P_R (SPEC §5): hypotheses stay in the cone, P_R is 1 at
//! the apex and falls along the bisector, observation cells follow ε.

mod common;
use common::*;
use glam::Vec2;
use marcopolo::fields::ctarget::ConeShape;

/// Sensors 0 and 1 saw target 7 moving north along x = 51; the last detection
/// (51, 41) is a cell centre (cell 2), so the apex is one too. k = 3.
fn world() -> String {
    let sensors = sensor("ugv", 51.0, 15.0, 6.0)
        + &sensor("ugv", 45.0, 41.0, 6.0)
        + &sensor("uav", 80.0, 20.0, 12.0)
        + "[[tracks]]\ntarget = 7\ndetections = [{ t = 0.0, position = [51.0, 21.0], sensor = 0 }, \
           { t = 10.0, position = [51.0, 41.0], sensor = 1 }]\n";
    square(100.0, 2.0, "k = 3\nepsilon = 0.2", &sensors)
}

#[test]
fn hypothesis_rays_lie_inside_the_cone() {
    let s = scenario(&world());
    let (_, problem, _) = cpu_fields(&s);
    for sensor in &problem.sensors {
        let shape = problem.cone_shape(sensor.radius);
        for i in 0..shape.n_offsets {
            for m in 0..shape.n_angles {
                let (s_off, _) = shape.hypothesis(i, 0);
                let (_, delta) = shape.hypothesis(0, m);
                assert!(s_off.abs() <= shape.half_width && delta.abs() <= shape.half_angle);
                for step in 0..50 {
                    let t = step as f32 * 3.0;
                    let p = Vec2::new(s_off - t * delta.sin(), t * delta.cos());
                    assert!(
                        shape.contains(p + Vec2::new(0.0, 1e-4)),
                        "ray ({i},{m}) at t={t}: {p}"
                    );
                }
            }
        }
    }
}

#[test]
fn p_r_is_one_at_the_apex_and_falls_along_the_bisector() {
    let s = scenario(&world());
    let (grid, problem, fields) = cpu_fields(&s);
    let cone = problem.tracks[0];
    assert!(cone.partial);
    assert!((cone.origin - Vec2::new(51.0, 41.0)).length() < 1e-4);
    assert!((cone.axis - Vec2::new(0.0, 1.0)).length() < 1e-6);
    for j in 0..problem.sensors.len() {
        let p_r = fields.p_r_of(0, j);
        let at = |y: f32| p_r[grid.shape.cell_at(Vec2::new(51.0, y)).unwrap()];
        assert_eq!(at(41.0), 1.0, "sensor {j} at the apex");
        let along: Vec<f32> = (0..25).map(|i| at(41.0 + 2.0 * i as f32)).collect();
        for w in along.windows(2) {
            assert!(
                w[1] <= w[0] + 1e-6,
                "sensor {j}: P_R rises along the bisector: {along:?}"
            );
        }
        assert!(
            along[24] < along[0],
            "sensor {j}: P_R never falls: {along:?}"
        );
        // Behind the apex, farther than r, no hypothesis is seen.
        assert_eq!(at(41.0 - problem.sensors[j].radius - 4.0), 0.0);
    }
}

#[test]
fn p_r_falls_with_distance_for_every_shape() {
    for (a, beta, r) in [(1.0, 0.3, 5.0), (0.2, 0.1, 2.0), (3.0, 0.6, 15.0)] {
        let shape = ConeShape {
            half_width: a,
            half_angle: beta,
            radius: r,
            n_offsets: 9,
            n_angles: 17,
        };
        assert_eq!(shape.p_r(Vec2::ZERO), 1.0);
        let far = shape.p_r(Vec2::new(0.0, 40.0 * r));
        assert!(far < 0.5, "a={a} β={beta} r={r}: {far}");
    }
}

#[test]
fn observation_cells_are_free_cells_over_epsilon() {
    let s = scenario(&world());
    let (grid, problem, fields) = cpu_fields(&s);
    for (j, sensor) in problem.sensors.iter().enumerate() {
        let obs = fields.observation_of(j);
        let p_r = fields.p_r_of(0, j);
        let ct = fields.ctarget_of(0, j);
        let mut n_obs = 0;
        for cell in 0..grid.shape.len() {
            let free = grid.is_free(sensor.kind, cell);
            let expected = free && p_r[cell] > problem.epsilon;
            assert_eq!(obs[cell] != 0, expected, "sensor {j} cell {cell}");
            assert_eq!(p_r[cell].is_nan(), !free);
            n_obs += expected as usize;
            let f = problem.tracks[0].to_frame(grid.shape.centre_of(cell));
            assert_eq!(ct[cell] != 0, problem.cone_shape(sensor.radius).contains(f));
        }
        assert!(n_obs > 0, "sensor {j} has no observation cell");
    }
}

#[test]
fn a_fully_observed_track_makes_no_observation_cells() {
    let text = world().replace("k = 3", "k = 2");
    let s = scenario(&text);
    let (_, problem, fields) = cpu_fields(&s);
    assert!(!problem.tracks[0].partial);
    assert!(fields.observation.iter().all(|&o| o == 0));
    assert_eq!(
        fields.p_r_of(0, 0)[problem.shape.cell_at(Vec2::new(51.0, 41.0)).unwrap()],
        1.0
    );
}

/// P_R at a frame point straight from SPEC §5: per ray its trigonometry,
/// the share of rays passing within r (the per-point code the backend had
/// before its rays were computed once).
fn p_r_reference(shape: &ConeShape, f: Vec2) -> f32 {
    let r = shape.radius;
    let reach = shape.half_width + (f.y + r).max(0.0) * shape.half_angle.tan() + r;
    if f.y < -r || f.x.abs() > reach {
        return 0.0;
    }
    let mut hits = 0u32;
    for m in 0..shape.n_angles {
        let (_, delta) = shape.hypothesis(0, m);
        let (dx, dy) = (-delta.sin(), delta.cos());
        for i in 0..shape.n_offsets {
            let (s, _) = shape.hypothesis(i, 0);
            let (vx, vy) = (f.x - s, f.y);
            let t = vx * dx + vy * dy;
            let dist2 = if t < 0.0 {
                vx * vx + vy * vy
            } else {
                let c = vx * dy - vy * dx;
                c * c
            };
            hits += (dist2 <= r * r) as u32;
        }
    }
    hits as f32 / (shape.n_offsets * shape.n_angles) as f32
}

#[test]
fn rays_give_the_reference_p_r_bit_for_bit() {
    let s = scenario(&world());
    let (grid, problem, fields) = cpu_fields(&s);
    let mut seen = 0;
    for (j, sensor) in problem.sensors.iter().enumerate() {
        let shape = problem.cone_shape(sensor.radius);
        let rays = shape.rays();
        let plane = fields.p_r_of(0, j);
        for (cell, &computed) in plane.iter().enumerate() {
            let f = problem.tracks[0].to_frame(grid.shape.centre_of(cell));
            let expect = p_r_reference(&shape, f);
            assert_eq!(rays.p_r(f).to_bits(), expect.to_bits(), "cell {cell}");
            if !computed.is_nan() {
                assert_eq!(computed.to_bits(), expect.to_bits(), "backend, cell {cell}");
            }
            seen += (expect > 0.0 && expect < 1.0) as usize;
        }
    }
    assert!(seen > 100, "only {seen} cells with 0 < P_R < 1");
}

/// The CPU backend keeps its last P_R planes for the next evaluation: a
/// sequence of problems, each changing one input of a plane (or none),
/// gives each one's fields of a fresh backend, bit for bit.
#[test]
fn reused_p_r_planes_change_no_field() {
    use marcopolo::fields::{cpu::CpuBackend, FieldBackend, FieldProblem};
    let first = scenario(&world());
    let (_, problem, _) = cpu_fields(&first);
    let changed = |change: &dyn Fn(&mut FieldProblem)| {
        let mut p = problem.clone();
        change(&mut p);
        p
    };
    let moved = changed(&|p| p.tracks[0].origin += Vec2::new(4.0, 0.0));
    let mut two = moved.clone();
    two.tracks.push(problem.tracks[0]);
    let turned = changed(&|p| p.tracks[0].axis = Vec2::new(0.6, 0.8));
    let sensors_moved = changed(&|p| p.sensors[0].position += Vec2::new(3.0, 1.0));
    let wider = changed(&|p| p.cone.half_angle *= 1.5);
    let more_rays = changed(&|p| p.cone.n_angles += 2);
    let apex = changed(&|p| p.cone.apex_half_width = Some(3.0));
    let epsilon = changed(&|p| p.epsilon = 0.3);
    // The same grid with one cell of the cone's bisector no longer in S.
    let cut = changed(&|p| {
        let cell = p.shape.cell_at(Vec2::new(51.0, 61.0)).unwrap();
        p.inside[cell] = 0;
    });
    let other = scenario(&world().replace("cell = 2", "cell = 2.5"));
    let (_, other_grid, _) = cpu_fields(&other);
    assert_ne!(other_grid.shape.nx, problem.shape.nx, "the other grid");
    let mut kept = CpuBackend::new();
    let mut previous: Option<marcopolo::fields::FieldSet> = None;
    // Each change comes right after the first problem, whose planes the
    // backend then holds: a key blind to that input would reuse them.
    for (label, p, same_p_r) in [
        ("first", &problem, false),
        ("moved", &moved, false),
        ("first", &problem, false),
        ("turned", &turned, false),
        ("first", &problem, false),
        ("sensors moved", &sensors_moved, true),
        ("wider", &wider, false),
        ("first", &problem, false),
        ("more rays", &more_rays, false),
        ("first", &problem, false),
        ("apex", &apex, false),
        ("first", &problem, false),
        ("epsilon", &epsilon, false),
        ("first", &problem, false),
        ("cut", &cut, false),
        ("first", &problem, false),
        ("two tracks", &two, false),
        ("other grid", &other_grid, false),
        ("first again", &problem, false),
    ] {
        let reused = kept.compute(p).unwrap();
        let fresh = CpuBackend::new().compute(p).unwrap();
        assert!(reused.same_bits(&fresh), "{label}: fields differ");
        // Each change above moves P_R or the cone mask, so reusing the
        // previous plane would have been caught; moving a sensor does not.
        if let Some(before) = &previous {
            let bits = |f: &marcopolo::fields::FieldSet| {
                (
                    f.p_r.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    f.ctarget.clone(),
                )
            };
            if before.n_sensors == fresh.n_sensors && before.n_tracks == fresh.n_tracks {
                assert_eq!(
                    bits(before) == bits(&fresh),
                    same_p_r,
                    "{label}: P_R planes"
                );
            }
        }
        previous = Some(fresh);
    }
}
