//! How a call is cut into tiles that fit the storage-binding limit: how many
//! sensors share one submission of the sensor kernels and how many
//! (track, radius) planes one of the track kernel, and the error when even one
//! would not fit. The result is the [`SizeKey`] the buffers are sized by.
//!
//! Sizes are capacities, not counts: sensors, tracks and distinct radii are
//! rounded up to powers of two, so a call with one more track (or sensor)
//! than the last usually fits the buffers it already has.

use super::layout::{hit_words, hits_fit_16_bits};
use super::resources::{bytes, SizeKey};
use crate::fields::{FieldError, FieldProblem};

/// Room for `n` items: the next power of two, at least 1.
pub(super) fn capacity(n: usize) -> u32 {
    (n.max(1) as u32).next_power_of_two()
}

/// The size key of `problem` (with `n_radii` distinct sensor radii) on a
/// device with `limits`; `max_binding` lowers the storage-binding limit
/// (tests use it to force several tiles).
pub(super) fn size_key(
    problem: &FieldProblem,
    n_radii: usize,
    limits: &wgpu::Limits,
    max_binding: Option<u64>,
) -> Result<SizeKey, FieldError> {
    let max_binding = max_binding
        .unwrap_or(limits.max_storage_buffer_binding_size)
        .min(limits.max_storage_buffer_binding_size)
        .min(limits.max_buffer_size);
    let cells = problem.shape.len() as u64;
    let (theta, rho) = (problem.lines.n_theta as u64, problem.lines.n_rho as u64);
    let cone = &problem.cone;
    let packed = hits_fit_16_bits(cone.n_offsets, cone.n_angles);
    let (sensor_cap, track_cap, radius_cap) = (
        capacity(problem.sensors.len()),
        capacity(problem.tracks.len()),
        capacity(n_radii),
    );
    let words = cells.div_ceil(32);
    // One sensor's prefix table, or its gain field, whichever is larger.
    let per_sensor = bytes::<f32>(theta * (rho + 1)).max(bytes::<f32>(cells));
    // One plane's hit counts, or its C-target bits.
    let per_plane = bytes::<u32>(hit_words(cells as u32, packed) as u64).max(bytes::<u32>(words));
    let fits = |what: &'static str, bytes: u64| {
        if bytes > max_binding {
            Err(FieldError::TooLarge {
                what,
                bytes,
                limit: max_binding,
            })
        } else {
            Ok(())
        }
    };
    fits("one sensor's prefix table or gain field", per_sensor)?;
    fits("the line-depth table", bytes::<u32>(theta * rho))?;
    // A tile is at most one dispatch's z extent.
    let max_z = limits.max_compute_workgroups_per_dimension as u64;
    let sensor_tile = (max_binding / per_sensor)
        .min(sensor_cap as u64)
        .min(max_z)
        .max(1);
    let planes = track_cap as u64 * radius_cap as u64;
    let plane_tile = (max_binding / per_plane).min(planes).min(max_z).max(1);
    Ok(SizeKey {
        cells: cells as u32,
        n_theta: problem.lines.n_theta,
        n_rho: problem.lines.n_rho,
        sensor_cap,
        track_cap,
        radius_cap,
        n_angles: cone.n_angles,
        n_offsets: cone.n_offsets,
        hits_packed: packed,
        has_weights: problem.lines.weights.is_some(),
        sensor_tile: sensor_tile as u32,
        plane_tile: plane_tile as u32,
    })
}

#[cfg(test)]
mod tests {
    use super::capacity;

    #[test]
    fn capacities_are_powers_of_two_with_room_for_one() {
        let caps: Vec<u32> = [0, 1, 2, 3, 4, 5, 64, 65].map(capacity).to_vec();
        assert_eq!(caps, vec![1, 1, 2, 4, 4, 8, 64, 128]);
    }
}
