//! Synthetic scenarios of a chosen size, for benchmarks and tests.
//!
//! Not a scenario generator for studies: the layout is fixed (a square area
//! with four square obstacles and one comm-poor zone) and only the size, the
//! sensor count and the seed vary.

use super::{
    ConeParams, CoverageParams, GameParams, GridParams, NoiseParams, PlanParams, Polygon, Scenario,
    Sensor, SensorKind, TargetParams, World, DEFAULT_MAX_MEMORY_MIB,
};
use glam::Vec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A square world of `cells` × `cells` unit cells with `sensors` sensors
/// (alternately UGV and UAV) at seeded random free positions.
pub fn square_world(cells: usize, sensors: usize, n_theta: u32, n_rho: u32, seed: u64) -> Scenario {
    let side = cells as f32;
    let mut world = layout(side);
    place_sensors(&mut world, side, sensors, seed);
    Scenario {
        world,
        grid: GridParams {
            cell: 1.0,
            inflation: 0.0,
            max_memory_mib: DEFAULT_MAX_MEMORY_MIB,
        },
        coverage: CoverageParams {
            k: 3,
            epsilon: 0.2,
            n_theta,
            n_rho,
            min_area_coverage: 0.0,
            cone: ConeParams {
                apex_half_width: None,
                half_angle: std::f32::consts::PI * 0.1,
                n_offsets: 9,
                n_angles: 17,
            },
            heading_prior: None,
        },
        plan: PlanParams::default(),
        targets: TargetParams::default(),
        game: GameParams::default(),
        noise: NoiseParams::default(),
        sensing: Default::default(),
    }
}

/// The fixed layout on a square of side `side`: four square obstacles, one
/// comm-poor zone in the middle, no sensors or tracks yet.
fn layout(side: f32) -> World {
    let area = square(0.0, 0.0, side);
    let obstacles = [(0.2, 0.2), (0.65, 0.2), (0.2, 0.65), (0.65, 0.65)]
        .iter()
        .map(|&(fx, fy)| square(fx * side, fy * side, 0.12 * side))
        .collect();
    let zones = vec![square(0.44 * side, 0.44 * side, 0.12 * side)];
    World {
        area,
        obstacles,
        zones,
        sensors: Vec::new(),
        tracks: Vec::new(),
    }
}

/// The axis-aligned square of side `w` with lower-left corner (x0, y0).
fn square(x0: f32, y0: f32, w: f32) -> Polygon {
    Polygon::new_convex(vec![
        Vec2::new(x0, y0),
        Vec2::new(x0 + w, y0),
        Vec2::new(x0 + w, y0 + w),
        Vec2::new(x0, y0 + w),
    ])
    .expect("axis-aligned squares are convex")
}

/// Adds `sensors` sensors, alternately UGV and UAV, each at the first
/// seeded random point of the square of side `side` free for its kind.
fn place_sensors(world: &mut World, side: f32, sensors: usize, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    while world.sensors.len() < sensors {
        let kind = if world.sensors.len().is_multiple_of(2) {
            SensorKind::Ugv
        } else {
            SensorKind::Uav
        };
        let p = Vec2::new(rng.random_range(0.0..side), rng.random_range(0.0..side));
        if world.is_free(kind, p, 0.0) {
            // Aerial discs twice the ground ones, as in the paper's Figure 2.
            let radius = if kind == SensorKind::Uav {
                side / 10.0
            } else {
                side / 20.0
            };
            world.sensors.push(Sensor {
                kind,
                position: p,
                radius,
                speed: 1.0,
            });
        }
    }
}
