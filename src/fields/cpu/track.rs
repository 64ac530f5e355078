//! Per-track fields on the CPU: C-target masks, P_R and observation cells.
//!
//! A track's P_R plane and cone mask depend on its cone (apex and axis), the
//! sensor radius and the grid, never on where the sensors are, so
//! [`ConeCache`] keeps the planes of the last evaluation and the next one
//! reuses those whose inputs are bit for bit the same: between two map
//! refreshes most tracks have had no new detection.

use crate::fields::cancel::Cancel;
use crate::fields::ctarget::{ConeShape, TrackCone};
use crate::fields::FieldProblem;
use crate::grid::GridShape;
use rayon::prelude::*;

pub(super) struct TrackFields {
    pub p_r: Vec<f32>,
    pub ctarget: Vec<u8>,
    pub observation: Vec<u8>,
}

/// What one (track, radius) plane was computed from, compared bit for bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct PlaneKey {
    origin: [u32; 2],
    axis: [u32; 2],
    shape: [u32; 5],
}

impl PlaneKey {
    fn new(cone: &TrackCone, shape: &ConeShape) -> PlaneKey {
        // A plane reads the cone through `to_frame` (apex and axis) only.
        // Every field of the shape is listed, so a new one fails to compile here.
        let ConeShape {
            half_width,
            half_angle,
            radius,
            n_offsets,
            n_angles,
        } = *shape;
        PlaneKey {
            origin: cone.origin.to_array().map(f32::to_bits),
            axis: cone.axis.to_array().map(f32::to_bits),
            shape: [
                half_width.to_bits(),
                half_angle.to_bits(),
                radius.to_bits(),
                n_offsets,
                n_angles,
            ],
        }
    }
}

/// P_R over every cell and the cone mask (inside S) of one (track, radius).
struct Plane {
    key: PlaneKey,
    p_r: Vec<f32>,
    mask: Vec<u8>,
}

/// The planes of the last evaluation, and the grid they are over.
#[derive(Default)]
pub(super) struct ConeCache {
    grid: Option<(GridShape, Vec<u8>)>,
    planes: Vec<Plane>,
}

impl ConeCache {
    /// The cached planes if they are over `p`'s grid and S, else none.
    fn take_for(&mut self, p: &FieldProblem) -> Vec<Plane> {
        let same_grid = self
            .grid
            .as_ref()
            .is_some_and(|(shape, inside)| same_shape(shape, &p.shape) && *inside == p.inside);
        if !same_grid {
            self.grid = Some((p.shape, p.inside.clone()));
            self.planes.clear();
        }
        std::mem::take(&mut self.planes)
    }
}

/// Equal sizes and equal bits of the cell side and origin.
fn same_shape(a: &GridShape, b: &GridShape) -> bool {
    // Every field is listed, so a new one fails to compile here.
    let bits =
        |&GridShape {
             nx,
             ny,
             cell,
             origin,
         }: &GridShape| (nx, ny, [cell, origin.x, origin.y].map(f32::to_bits));
    bits(a) == bits(b)
}

/// One plane, computed.
fn plane(p: &FieldProblem, cone: &TrackCone, shape: &ConeShape) -> Plane {
    let rays = shape.rays();
    let (p_r, mask) = (0..p.shape.len())
        .into_par_iter()
        .map(|i| {
            let f = cone.to_frame(p.shape.centre_of(i));
            (rays.p_r(f), (p.inside[i] != 0 && shape.contains(f)) as u8)
        })
        .unzip();
    Plane {
        key: PlaneKey::new(cone, shape),
        p_r,
        mask,
    }
}

/// Stops early once `cancel` is set (the caller discards the result, and
/// the cache keeps only planes computed whole).
pub(super) fn track_fields(
    p: &FieldProblem,
    cancel: &Cancel,
    cache: &mut ConeCache,
) -> TrackFields {
    let cells = p.shape.len();
    let n_sensors = p.sensors.len();
    let mut p_r = vec![0f32; p.tracks.len() * n_sensors * cells];
    let mut ctarget = vec![0u8; p.tracks.len() * n_sensors * cells];
    let mut observation = vec![0u8; n_sensors * cells];
    // P_R and the cone depend on the sensor only through its radius: evaluate
    // once per distinct radius and mask per kind.
    let mut radii: Vec<f32> = p.sensors.iter().map(|s| s.radius).collect();
    radii.sort_by(f32::total_cmp);
    radii.dedup();
    let mut previous = cache.take_for(p);
    for (t, cone) in p.tracks.iter().enumerate() {
        if cancel.is_cancelled() {
            break;
        }
        for &radius in &radii {
            let shape = p.cone_shape(radius);
            let key = PlaneKey::new(cone, &shape);
            let plane = match previous.iter().position(|plane| plane.key == key) {
                Some(at) => previous.swap_remove(at),
                None => plane(p, cone, &shape),
            };
            for (j, s) in p
                .sensors
                .iter()
                .enumerate()
                .filter(|(_, s)| s.radius == radius)
            {
                let free = &p.free[s.kind.index()];
                let at = (t * n_sensors + j) * cells;
                let out = &mut p_r[at..at + cells];
                for ((o, &v), &f) in out.iter_mut().zip(&plane.p_r).zip(free) {
                    *o = if f != 0 { v } else { f32::NAN };
                }
                ctarget[at..at + cells].copy_from_slice(&plane.mask);
                if cone.partial {
                    let obs = &mut observation[j * cells..(j + 1) * cells];
                    for ((o, &v), &f) in obs.iter_mut().zip(&plane.p_r).zip(free) {
                        *o |= (f != 0 && v > p.epsilon) as u8;
                    }
                }
            }
            cache.planes.push(plane);
        }
    }
    TrackFields {
        p_r,
        ctarget,
        observation,
    }
}
