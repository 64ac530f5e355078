//! GPU and CPU backends agree on random worlds (fixed seeds): |ΔP_S^k| ≤ 1e-4,
//! gains and P_R within 1e-4 absolute everywhere, masks identical. Worlds use
//! the default line space (360 × 1024): the device may fuse multiply-adds, so
//! a line exactly on a disc's edge can fall either way, and one line is worth
//! 1/Σw ≈ 3e-6 of P_S^k there (at 60 × 160 it would be 1.5e-4); the masks'
//! edges (cone, P_R hit counts) are computed fusion-proof, so they must match
//! exactly. Also: tiled runs agree, a second call re-uploads only what changed
//! and allocates nothing, and nor does a call with one more track. Each test skips (saying so) without an adapter, and fails under
//! MARCOPOLO_REQUIRE_GPU=1.

mod common;
use common::*;
use glam::Vec2;
use marcopolo::fields::gpu::{GpuBackend, GpuOptions};
use marcopolo::fields::{
    cpu::CpuBackend, FieldBackend, FieldProblem, FieldSet, Parity, Values, FIELDS,
};
use marcopolo::grid::CellGrid;
use marcopolo::world::{Polygon, Scenario};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write as _;

fn compare(label: &str, cpu: &FieldSet, gpu: &FieldSet) {
    assert_eq!(
        (cpu.nx, cpu.ny, cpu.n_sensors, cpu.n_tracks),
        (gpu.nx, gpu.ny, gpu.n_sensors, gpu.n_tracks),
        "{label}: shapes"
    );
    assert!(
        (cpu.p_track_k - gpu.p_track_k).abs() <= 1e-4,
        "{label}: P_S^k {} vs {}",
        cpu.p_track_k,
        gpu.p_track_k
    );
    assert!(
        (cpu.area_coverage - gpu.area_coverage).abs() <= 1e-12,
        "{label}: area coverage"
    );
    // Every field of the table, as the table says the backends agree.
    for spec in FIELDS {
        let name = spec.name;
        match (spec.values(cpu), spec.values(gpu), spec.parity) {
            (c, g, Parity::Exact) => assert_eq!(c, g, "{label}: {name} differs"),
            (Values::F32(c), Values::F32(g), Parity::Within(tolerance)) => {
                assert_eq!(c.len(), g.len(), "{label}: {name} length");
                let mut worst = 0f32;
                for (i, (c, g)) in c.iter().zip(g).enumerate() {
                    assert_eq!(
                        c.is_nan(),
                        g.is_nan(),
                        "{label}: {name} NaN mask differs at {i}"
                    );
                    if !c.is_nan() {
                        worst = worst.max((c - g).abs());
                        assert!(
                            (c - g).abs() <= tolerance,
                            "{label}: {name}[{i}] {c} vs {g}"
                        );
                    }
                }
                eprintln!("{label}: max |Δ{name}| = {worst:e}");
            }
            _ => panic!("{name}: a tolerance on a mask"),
        }
    }
}

fn fields(s: &Scenario, gpu: &mut GpuBackend) -> (FieldSet, FieldSet) {
    let grid = CellGrid::new(s);
    let problem = FieldProblem::new(s, &grid);
    let cpu = CpuBackend::new().compute(&problem).unwrap();
    let g = gpu.compute(&problem).unwrap();
    (cpu, g)
}

fn polygon_text(points: &[Vec2]) -> String {
    let inner: Vec<String> = points
        .iter()
        .map(|p| format!("[{}, {}]", p.x, p.y))
        .collect();
    format!("[{}]", inner.join(", "))
}

/// A random valid world: convex or star-shaped area, obstacles, zones,
/// `n_sensors` of both kinds, k in 1..=4, 1–3 tracks of 2–4 detections (none with one sensor).
/// `cells` fixes the grid side in cells; `tracks` the track count (else 1–3).
fn random_world(
    seed: u64,
    n_sensors: usize,
    cells: Option<f32>,
    tracks: Option<usize>,
) -> Scenario {
    let (n_theta, n_rho) = (360, 1024);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let size: f32 = rng.random_range(40.0..120.0);
    let c = Vec2::splat(size / 2.0);
    let convex = rng.random_bool(0.5);
    let n_vertices = rng.random_range(5..11);
    let mut angles: Vec<f32> = (0..n_vertices)
        .map(|_| rng.random_range(0.0..std::f32::consts::TAU))
        .collect();
    angles.sort_by(f32::total_cmp);
    let area_pts: Vec<Vec2> = angles
        .iter()
        .map(|&a| {
            let r = if convex {
                size / 2.0
            } else {
                rng.random_range(0.55..1.0) * size / 2.0
            };
            c + Vec2::new(a.cos(), a.sin()) * r
        })
        .collect();
    let area = Polygon::new(area_pts.clone()).expect("star-shaped polygons are simple");
    let mut text = format!(
        "[area]\npolygon = {}\n[grid]\ncell = {}\n[coverage]\nk = {}\nn_theta = {n_theta}\nn_rho = {n_rho}\n",
        polygon_text(&area_pts),
        size / cells.unwrap_or_else(|| rng.random_range(24.0..40.0)),
        rng.random_range(1..5),
    );
    if rng.random_bool(0.3) {
        text += "heading_prior = { direction_deg = 60.0, spread_deg = 50.0 }\n";
    }
    let square = |p: Vec2, w: f32| {
        vec![
            p,
            p + Vec2::new(w, 0.0),
            p + Vec2::new(w, w),
            p + Vec2::new(0.0, w),
        ]
    };
    let mut obstacles = Vec::new();
    for _ in 0..rng.random_range(0..4) {
        let w = size * rng.random_range(0.05..0.15);
        let p = c + Vec2::new(rng.random_range(-0.4..0.3), rng.random_range(-0.4..0.3)) * size;
        let sq = square(p, w);
        if sq.iter().all(|v| area.contains(*v)) {
            writeln!(text, "[[obstacles]]\npolygon = {}", polygon_text(&sq)).unwrap();
            obstacles.push(Polygon::new(sq).unwrap());
        }
    }
    let mut zones = Vec::new();
    for _ in 0..rng.random_range(0..3) {
        let w = size * rng.random_range(0.05..0.2);
        let p = c + Vec2::new(rng.random_range(-0.6..0.5), rng.random_range(-0.6..0.5)) * size;
        let tri = vec![p, p + Vec2::new(w, 0.0), p + Vec2::new(0.3 * w, w)];
        writeln!(text, "[[comm_zones]]\npolygon = {}", polygon_text(&tri)).unwrap();
        zones.push(Polygon::new(tri).unwrap());
    }
    let mut placed = 0;
    while placed < n_sensors {
        let uav = rng.random_bool(0.4);
        let p = c + Vec2::new(rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5)) * size;
        let blocked = zones.iter().any(|z| z.contains(p))
            || (!uav && obstacles.iter().any(|o| o.contains(p)));
        if area.contains(p) && !blocked {
            let r = size
                * if uav {
                    rng.random_range(0.08..0.2)
                } else {
                    rng.random_range(0.03..0.1)
                };
            text += &sensor(
                if uav { "uav" } else { "ugv" },
                p.x as f64,
                p.y as f64,
                r as f64,
            );
            placed += 1;
        }
    }
    let n_tracks = if n_sensors >= 2 {
        tracks.unwrap_or_else(|| rng.random_range(1..4usize))
    } else {
        0
    };
    for t in 0..n_tracks {
        let n = rng.random_range(2..=4usize.min(n_sensors));
        let mut ids: Vec<usize> = (0..n_sensors).collect();
        for i in 0..n {
            let j = rng.random_range(i..n_sensors);
            ids.swap(i, j);
        }
        let start = c + Vec2::new(rng.random_range(-0.4..0.4), rng.random_range(-0.4..0.4)) * size;
        let heading = rng.random_range(0.0..std::f32::consts::TAU);
        let dets: Vec<String> = (0..n)
            .map(|i| {
                let along = i as f32 * size * 0.08;
                let p = start
                    + Vec2::new(heading.cos(), heading.sin()) * along
                    + Vec2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                format!(
                    "{{ t = {}, position = [{}, {}], sensor = {} }}",
                    i as f32 * 4.0,
                    p.x,
                    p.y,
                    ids[i]
                )
            })
            .collect();
        writeln!(
            text,
            "[[tracks]]\ntarget = {t}\ndetections = [{}]",
            dets.join(", ")
        )
        .unwrap();
    }
    Scenario::from_toml_str(&text, &format!("random world {seed}"))
        .unwrap_or_else(|e| panic!("{e}\n{text}"))
}

#[test]
fn random_worlds_agree() {
    let Some(mut gpu) = gpu() else { return };
    let sensor_counts = [1usize, 2, 3, 5, 8, 13, 21, 34, 64, 4, 16, 64];
    for (seed, &n) in sensor_counts.iter().enumerate() {
        let s = random_world(seed as u64, n, None, None);
        let (cpu, g) = fields(&s, &mut gpu);
        compare(
            &format!("seed {seed} ({n} sensors, k {})", s.coverage.k),
            &cpu,
            &g,
        );
    }
}

#[test]
fn larger_grid_agrees() {
    let Some(mut gpu) = gpu() else { return };
    let s = random_world(101, 24, Some(60.0), None);
    let (cpu, g) = fields(&s, &mut gpu);
    compare("larger grid", &cpu, &g);
}

#[test]
fn figure2_scenario_agrees() {
    let Some(mut gpu) = gpu() else { return };
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/figure2.toml");
    let s = Scenario::load(std::path::Path::new(path)).unwrap();
    let (cpu, g) = fields(&s, &mut gpu);
    eprintln!("adapter: {}", gpu.adapter_name());
    compare("figure2", &cpu, &g);
}

#[test]
fn tiled_run_agrees_with_the_cpu() {
    let Some(_serialise) = gpu() else { return };
    // A 1.5 MiB binding limit holds one sensor's prefix table (360 × 1025
    // floats) and 19 (track, radius) planes of packed hit counts on 200²
    // cells (80 kB each) of the 48 here (3 tracks, 16 radii), so both sensors
    // and planes need several tiles.
    let options = GpuOptions {
        max_binding_bytes: Some(1536 * 1024),
        ..GpuOptions::default()
    };
    let mut tiled = GpuBackend::new(options).unwrap();
    let s = random_world(7, 16, Some(200.0), Some(3));
    assert!(
        !s.world.tracks.is_empty(),
        "the test world must have tracks"
    );
    let (cpu, g) = fields(&s, &mut tiled);
    let timings = tiled.last_timings();
    let (sensor_tiles, pair_tiles) = timings.tiles;
    assert!(
        sensor_tiles > 1 && pair_tiles > 1,
        "tiles: {sensor_tiles} and {pair_tiles}"
    );
    // Per-kernel device times exist exactly with timestamps, every kernel
    // ran (summed over the tiles), and device_compute is their sum.
    assert_eq!(timings.kernels.is_some(), tiled.has_timestamps());
    if let Some(kernels) = timings.kernels {
        let sum: std::time::Duration = kernels.iter().map(|(_, d)| *d).sum();
        assert_eq!(timings.device_compute, Some(sum));
        for (kernel, d) in kernels {
            assert!(!d.is_zero(), "{} has no device time", kernel.name());
        }
    }
    compare("tiled", &cpu, &g);
}

#[test]
fn second_call_reuploads_only_what_changed_and_allocates_nothing() {
    let Some(mut gpu) = gpu() else { return };
    let mut s = random_world(11, 9, None, None);
    let grid = CellGrid::new(&s);
    let problem = FieldProblem::new(&s, &grid);
    gpu.compute(&problem).unwrap();
    let buffers = gpu.buffers_created();
    gpu.compute(&problem).unwrap();
    assert_eq!(
        gpu.buffers_created(),
        buffers,
        "same problem allocated new buffers"
    );
    let up = gpu.last_upload();
    assert!(
        !(up.params || up.lines || up.sensors || up.masks || up.tracks),
        "{up:?}"
    );
    // Move one sensor to another free cell: only the sensors are uploaded.
    let kind = s.world.sensors[0].kind;
    let target = (0..grid.shape.len())
        .rev()
        .find(|&c| grid.is_free(kind, c))
        .unwrap();
    s.world.sensors[0].position = grid.shape.centre_of(target);
    let moved = FieldProblem::new(&s, &grid);
    let g = gpu.compute(&moved).unwrap();
    assert_eq!(
        gpu.buffers_created(),
        buffers,
        "moving a sensor allocated new buffers"
    );
    let up = gpu.last_upload();
    assert!(
        up.sensors && !up.params && !up.lines && !up.masks && !up.tracks,
        "{up:?}"
    );
    let cpu = CpuBackend::new().compute(&moved).unwrap();
    compare("after a move", &cpu, &g);
}

#[test]
fn a_call_with_one_more_track_allocates_nothing_under_capacity() {
    let Some(mut gpu) = gpu() else { return };
    // Three tracks leave room for four (buffers are sized by powers of two).
    let s = random_world(12, 9, None, Some(4));
    let grid = CellGrid::new(&s);
    let mut problem = FieldProblem::new(&s, &grid);
    assert_eq!(problem.tracks.len(), 4, "the test world must have 4 tracks");
    let all = problem.tracks.clone();
    problem.tracks.truncate(all.len() - 1);
    gpu.compute(&problem).unwrap();
    let buffers = gpu.buffers_created();
    problem.tracks = all;
    let g = gpu.compute(&problem).unwrap();
    assert_eq!(
        gpu.buffers_created(),
        buffers,
        "one more track allocated new buffers"
    );
    assert!(gpu.last_upload().tracks);
    let cpu = CpuBackend::new().compute(&problem).unwrap();
    compare("one more track", &cpu, &g);
    // Fewer tracks than before fit too.
    problem.tracks.truncate(1);
    let g = gpu.compute(&problem).unwrap();
    assert_eq!(gpu.buffers_created(), buffers, "fewer tracks allocated");
    let cpu = CpuBackend::new().compute(&problem).unwrap();
    compare("fewer tracks", &cpu, &g);
}

#[test]
fn a_cancelled_evaluation_stops_on_both_backends_and_an_uncancelled_one_is_unchanged() {
    use marcopolo::fields::cancel::Cancel;
    use marcopolo::fields::FieldError;
    let Some(mut gpu) = gpu() else { return };
    let s = random_world(3, 8, Some(60.0), Some(2));
    let grid = CellGrid::new(&s);
    let problem = FieldProblem::new(&s, &grid);
    let cancelled = Cancel::new();
    cancelled.cancel();
    let mut cpu = CpuBackend::new();
    let backends: [&mut dyn FieldBackend; 2] = [&mut cpu, &mut *gpu];
    for backend in backends {
        let name = backend.name().to_string();
        let stopped = backend.compute_cancellable(&problem, &cancelled);
        assert!(
            matches!(stopped, Err(FieldError::Cancelled)),
            "{name}: {stopped:?}"
        );
        let plain = backend.compute(&problem).unwrap();
        let live = backend
            .compute_cancellable(&problem, &Cancel::new())
            .unwrap();
        assert!(
            plain.same_bits(&live),
            "{name}: a live token changed the fields"
        );
    }
}
