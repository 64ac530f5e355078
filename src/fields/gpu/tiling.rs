//! How a call is cut into tiles that fit the storage-binding limit: how many
//! sensors share one submission of the sensor kernels and how many
//! (track, sensor) pairs one of the track kernel, and the error when even one
//! would not fit. The result is the [`SizeKey`] the buffers are sized by.

use super::resources::{bytes, SizeKey};
use crate::fields::{FieldError, FieldProblem};

/// The size key of `problem` on a device with `limits`; `max_binding`
/// lowers the storage-binding limit (tests use it to force several tiles).
pub(super) fn size_key(
    problem: &FieldProblem,
    limits: &wgpu::Limits,
    max_binding: Option<u64>,
) -> Result<SizeKey, FieldError> {
    let max_binding = max_binding
        .unwrap_or(limits.max_storage_buffer_binding_size)
        .min(limits.max_storage_buffer_binding_size)
        .min(limits.max_buffer_size);
    let cells = problem.shape.len() as u64;
    let (n_sensors, n_tracks) = (problem.sensors.len() as u64, problem.tracks.len() as u64);
    let (theta, rho) = (problem.lines.n_theta as u64, problem.lines.n_rho as u64);
    let words = cells.div_ceil(32);
    // One sensor's prefix table, or its gain field, whichever is larger.
    let per_sensor = bytes::<f32>(theta * (rho + 1)).max(bytes::<f32>(cells));
    // One pair's P_R field and C-target bits.
    let per_pair = bytes::<f32>(cells) + bytes::<u32>(words);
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
    fits("the observation bit masks", bytes::<u32>(n_sensors * words))?;
    // A tile is at most one dispatch's z extent.
    let max_z = limits.max_compute_workgroups_per_dimension as u64;
    let sensor_tile = (max_binding / per_sensor).min(n_sensors).min(max_z).max(1);
    let pairs = n_tracks * n_sensors;
    let pair_tile = (max_binding / per_pair).min(pairs.max(1)).min(max_z).max(1);
    Ok(SizeKey {
        cells: cells as u32,
        n_theta: problem.lines.n_theta,
        n_rho: problem.lines.n_rho,
        n_sensors: n_sensors as u32,
        n_tracks: n_tracks as u32,
        n_angles: problem.cone.n_angles,
        has_weights: problem.lines.weights.is_some(),
        sensor_tile: sensor_tile as u32,
        pair_tile: pair_tile as u32,
    })
}
